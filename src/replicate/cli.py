"""Command-line entry points: ``python -m replicate <command> [options]``.

Every Snakemake rule calls one of these commands; the logic lives in the modules named
below, which are imported only when their command runs (so ``--help`` is instant).

Each command accepts ``--params JSON`` (the rule's slice of the validated configuration)
plus its own input and output paths; see ``python -m replicate <command> --help``.
A command that fails prints ``error: <message>`` on stderr, writes no output file and
exits with status 1.
"""

from __future__ import annotations

import importlib
import sys

COMMANDS = {
    "table1": ("replicate.tables", "cli_table1", "write Table I from data/uarm2_parameters.csv"),
    "synth-game-theory": ("replicate.controllers.game_theory", "cli",
                          "game-theory H-infinity design of one phase (Section V)"),
    "synth-quasi-lpv": ("replicate.controllers.quasi_lpv", "cli",
                        "quasi-LPV H-infinity synthesis of one phase (Section IV)"),
    "synth-markov": ("replicate.controllers.markov", "cli",
                     "Markov-jump H-infinity synthesis (Section VII)"),
    "simulate": ("replicate.experiments", "cli", "simulate one experiment with one controller"),
    "disturbance-ratio": ("replicate.experiments", "cli_disturbance_ratio",
                          "tabulate the disturbance-to-torque ratio for both time bases"),
    "figure": ("replicate.figures", "cli", "draw one figure from parquet inputs"),
    "tables": ("replicate.tables", "cli", "write Tables II-IV"),
    "compare": ("replicate.compare", "cli", "write the comparison report"),
    "readme": ("replicate.readme", "cli", "splice the generated headline rows into README.md"),
}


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
