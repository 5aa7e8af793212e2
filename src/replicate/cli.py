"""Command-line entry points: ``python -m replicate <command> [options]``.

Every Snakemake rule calls one of these commands. Each is a thin function of
:mod:`replicate.commands` (argument parsing and file I/O); its module is imported only when
the command runs, so ``--help`` is instant. The workflow also reads :data:`COMMANDS` to
declare each rule's source files as its inputs (:mod:`replicate.sources`).

Each command takes its configuration slice as ``--params JSON`` (validated, with the
schema's defaults) plus explicit input and output paths; see ``python -m replicate
<command> --help``. A command that fails prints ``error: <message>`` on stderr, writes no
output file and exits with status 1.

Examples
--------
>>> sorted(COMMANDS)[:3]
['compare', 'disturbance-ratio', 'figure']
"""

from __future__ import annotations

import importlib
import sys

__all__ = ["COMMANDS", "command_function", "main"]

COMMANDS = {
    "table1": ("replicate.commands.outputs", "table1",
               "write Table I from data/uarm2_parameters.csv"),
    "synth-game-theory": ("replicate.commands.synthesis", "synth_game_theory",
                          "game-theory H-infinity design of one phase (Section V)"),
    "synth-quasi-lpv": ("replicate.commands.synthesis", "synth_quasi_lpv",
                        "quasi-LPV H-infinity synthesis of one phase (Section IV)"),
    "synth-markov": ("replicate.commands.synthesis", "synth_markov",
                     "Markov-jump H-infinity synthesis (Section VII)"),
    "quasi-lpv-envelope": ("replicate.commands.quasi_lpv", "quasi_lpv_envelope",
                           "quasi-LPV runs against their certified envelope (A-QLPV-14)"),
    "markov-reading-lmi": ("replicate.commands.markov_readings", "markov_reading_lmi",
                           "LMI check of one reading of the Markov design (A-MJ-12)"),
    "simulate-markov-reading": ("replicate.commands.markov_readings",
                                "simulate_markov_reading",
                                "the VII-C run with one reading's Markov controller"),
    "markov-readings-table": ("replicate.commands.markov_readings", "markov_readings_table",
                              "the Markov readings side by side and the account of gamma"),
    "quasi-lpv-reading-friction": ("replicate.commands.quasi_lpv_readings",
                                   "quasi_lpv_reading_friction",
                                   "VI-A of one quasi-LPV reading on the friction-only plants"),
    "quasi-lpv-readings-table": ("replicate.commands.quasi_lpv_readings",
                                 "quasi_lpv_readings_table",
                                 "the quasi-LPV readings side by side (A-QLPV-16..18)"),
    "simulate": ("replicate.commands.simulation", "simulate",
                 "simulate one experiment with one controller"),
    "disturbance-ratio": ("replicate.commands.simulation", "disturbance_ratio",
                          "tabulate the disturbance-to-torque ratio for both time bases"),
    "l2gain-design": ("replicate.commands.l2gain", "l2gain_design",
                      "empirical L2 gain of one design on the simulated arm"),
    "l2gain-mjls": ("replicate.commands.l2gain", "l2gain_mjls",
                    "empirical and exact L2 gains of the Markov design on its MJLS"),
    "l2gain-table": ("replicate.commands.l2gain", "l2gain_table",
                     "table and report section: empirical vs certified gamma"),
    "l2gain-figure": ("replicate.commands.l2gain", "l2gain_figure",
                      "figure: empirical vs certified gamma per design"),
    "figure": ("replicate.commands.outputs", "figure", "draw one figure from parquet inputs"),
    "tables": ("replicate.commands.outputs", "tables", "write Tables II-IV"),
    "compare": ("replicate.commands.outputs", "compare", "write the comparison report"),
    "readme": ("replicate.commands.outputs", "readme",
               "splice the generated headline rows into README.md"),
    "sensitivity-evaluate": ("replicate.commands.sensitivity", "evaluate",
                             "numbers and claims of one sensitivity variant"),
    "sensitivity-gather": ("replicate.commands.sensitivity", "gather",
                           "gather every variant into results/sensitivity/table.parquet"),
    "sensitivity-plot": ("replicate.commands.sensitivity", "plot",
                         "tornado figures of the headline numbers"),
    "sensitivity-report": ("replicate.commands.sensitivity", "report",
                           "the sensitivity section of the comparison report"),
    "robustness-plants": ("replicate.commands.robustness", "plants",
                          "sample the plants of the Monte Carlo study (issue 11)"),
    "robustness-shard": ("replicate.commands.robustness", "shard",
                         "every run on the plants of one shard of the study"),
    "robustness-gather": ("replicate.commands.robustness", "gather",
                          "gather the shards into results/robustness/*.parquet"),
    "robustness-plot": ("replicate.commands.robustness", "plot",
                        "distribution and band figures of the study"),
    "robustness-report": ("replicate.commands.robustness", "report",
                          "the robustness section of the comparison report"),
    "verdicts-plants": ("replicate.commands.verdicts", "plants",
                        "the plants of the verdicts study (issue 21)"),
    "verdicts-runs": ("replicate.commands.verdicts", "runs",
                      "one run set of the verdicts grid on every plant"),
    "verdicts-evaluate": ("replicate.commands.verdicts", "evaluate",
                          "every claim and number on every plant of a reading's cells"),
    "verdicts-summary": ("replicate.commands.verdicts", "summary",
                         "the verdicts table, robust verdicts and report section"),
    "verdicts-plot": ("replicate.commands.verdicts", "plot",
                      "heat map of claim x combination with the robust verdicts"),
    "synth-markov-general": ("replicate.commands.synthesis", "synth_markov_general",
                             "56-mode Markov-jump design, a fault in any joint (issue 15)"),
    "markov-general-check": ("replicate.commands.general_faults", "markov_general_check",
                             "LMI check of the 56-mode design; 24- vs 56-mode times"),
    "synth-game-theory-general": ("replicate.commands.synthesis", "synth_game_theory",
                                  "game-theory design of a fault phase of joint 1 or 3 "
                                  "(= synth-game-theory)"),
    "synth-quasi-lpv-general": ("replicate.commands.synthesis", "synth_quasi_lpv",
                                "quasi-LPV design of a fault phase of joint 1 or 3 "
                                "(= synth-quasi-lpv)"),
    "simulate-fault": ("replicate.commands.general_faults", "simulate_fault",
                       "one run of the general-fault study (fault in joint 1, 2 or 3)"),
    "general-faults-report": ("replicate.commands.general_faults", "general_faults_report",
                              "result matrix and report section of the general-fault study"),
    "general-faults-figure": ("replicate.commands.general_faults", "general_faults_figure",
                              "joint positions of the runs of one fault, overlaid"),
}
"""Command name -> (module, function, one-line description)."""

def command_function(name: str) -> tuple[str, str]:
    """``(module, function)`` of command ``name``."""
    if name not in COMMANDS:
        raise ValueError(f"unknown command {name!r}; expected one of {', '.join(COMMANDS)}")
    return COMMANDS[name][:2]


def main(argv: list[str] | None = None) -> int:
    """Dispatch to the command's module; return the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print("usage: python -m replicate <command> [options]\n\ncommands:")
        for name, (_, _, doc) in COMMANDS.items():
            print(f"  {name:18s} {doc}")
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"error: unknown command {name!r}; expected one of {', '.join(COMMANDS)}",
              file=sys.stderr)
        return 2
    module_name, func_name, _ = COMMANDS[name]
    func = getattr(importlib.import_module(module_name), func_name)
    try:
        return int(func(rest) or 0)
    except (ValueError, FileNotFoundError, RuntimeError, FloatingPointError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
