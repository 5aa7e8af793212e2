"""Commands of the Markov readings (A-MJ-12): ``markov-reading-lmi``,
``simulate-markov-reading`` and ``markov-readings-table``.

The gains of every reading are written by ``synth-markov`` (one reading's resolved
settings as ``--params``); these commands check each design with the LMI oracle, run the
VII-C experiment with a non-default reading's controller, and put the readings side by
side with the account of the paper's gamma = 10.
"""

from __future__ import annotations

import json
from pathlib import Path

from replicate.commands.common import existing_file, json_arg, key_files, parser, read_arm

__all__ = ["markov_reading_lmi", "simulate_markov_reading", "markov_readings_table"]


def _pairs(items: list[str], what: str) -> dict[str, str]:
    """``NAME=FILE`` arguments as ``{name: file}`` (every file must exist)."""
    return key_files(items, what)


def _paper_gamma(reference: list[str]) -> float:
    from replicate.paper.reference import paper_value, reference_folder

    return paper_value("gamma.csv", reference_folder(reference), "gamma",
                       controller="markovian")


def markov_reading_lmi(argv: list[str]) -> int:
    """``markov-reading-lmi --gains FILE --reference CSV... --out JSON``: the LMI optimum of
    one reading's design, the Riccati conditions at the paper's gamma and gamma_min with
    W scaled to the paper's value (:func:`replicate.studies.markov_readings.account.lmi_check`)."""
    from replicate.core.io import atomic_write, load_gains
    from replicate.studies.markov_readings.account import lmi_check

    ap = parser("markov-reading-lmi", markov_reading_lmi.__doc__)
    ap.add_argument("--gains", required=True, help="the reading's Markov gains parquet")
    ap.add_argument("--reference", nargs="+", required=True,
                    help="reference tables (data/reference/gamma.csv)")
    ap.add_argument("--out", required=True, type=Path, help="JSON to write")
    args = ap.parse_args(argv)
    out = lmi_check(load_gains(existing_file(args.gains, "gains file")),
                    _paper_gamma(args.reference))
    print(f"reading {out['reading']}: gamma_min = {out['gamma_min']:.6g}, LMI "
          f"{out['gamma_lmi']:.6g} ({out['lmi_status']}, {out['lmi_time_s']:.2f} s); gamma = "
          f"{out['paper_gamma']:g} {'feasible' if out['paper_gamma_feasible'] else 'infeasible'}"
          f"; W x {out['w_scale']:.4g} gives gamma_min {out['gamma_at_scaled_w']:.6g}")
    with atomic_write(args.out) as tmp:
        tmp.write_text(json.dumps(out, indent=1, sort_keys=True) + "\n")
    return 0


def simulate_markov_reading(argv: list[str]) -> int:
    """``simulate-markov-reading --reading NAME --gains FILE --params JSON --arm CSV --out
    FILE``: the VII-C run with one reading's Markov controller, on the same plant as the
    workflow's run (``--params`` as for ``simulate``: experiments, simulation, plant,
    brakes)."""
    from replicate.core import io
    from replicate.core.vocabulary import MARKOV_READINGS_EXPERIMENT
    from replicate.paper.experiments import run_experiment

    ap = parser("simulate-markov-reading", simulate_markov_reading.__doc__)
    ap.add_argument("--reading", required=True)
    ap.add_argument("--gains", required=True, help="the reading's Markov gains parquet")
    ap.add_argument("--params", required=True,
                    help="JSON with the keys experiments, simulation, plant, brakes")
    ap.add_argument("--arm", required=True, help="Table I (config model.parameters)")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    gains = str(existing_file(args.gains, f"gains file of reading {args.reading}"))
    gmeta = io.load_gains(gains).metadata
    if gmeta.get("reading") != args.reading:
        raise ValueError(f"--gains {gains}: holds reading {gmeta.get('reading')!r}, not "
                         f"{args.reading!r}")
    frame, meta = run_experiment(MARKOV_READINGS_EXPERIMENT, "markovian",
                                 json_arg(args.params, "--params"), {"markov": gains},
                                 read_arm(args.arm))
    meta.update(markov_reading=args.reading, gains=gains)
    io.write_trajectory(args.out, frame, metadata=meta)
    print(f"{MARKOV_READINGS_EXPERIMENT}, reading {args.reading}: {len(frame)} samples in "
          f"{meta['simulate_time_s']:.2f} s")
    return 0


def markov_readings_table(argv: list[str]) -> int:
    """``markov-readings-table --params JSON --gains NAME=FILE... --lmi NAME=FILE...
    --trajectories NAME=FILE... --runs RUN=FILE... --reference CSV... --csv FILE --md FILE
    --section FILE``: the readings side by side and the report section on gamma = 10.

    ``--params`` holds ``markov`` (Ts, reading, readings, gamma_account), ``experiment``
    (config experiments.markov_fault) and ``compare`` (claim_params, energy_method);
    ``--runs`` are the other controllers' runs the VII-C claims compare with.
    """
    from replicate.studies.markov_readings.report import write_readings

    ap = parser("markov-readings-table", markov_readings_table.__doc__)
    ap.add_argument("--params", required=True)
    for name in ("--gains", "--lmi", "--trajectories", "--runs", "--reference"):
        ap.add_argument(name, nargs="+", required=True)
    for name in ("--csv", "--md", "--section"):
        ap.add_argument(name, required=True, type=Path)
    args = ap.parse_args(argv)
    params = json_arg(args.params, "--params")
    files = {k: _pairs(getattr(args, k), f"--{k}") for k in ("gains", "lmi", "trajectories",
                                                             "runs")}
    rows = write_readings(params, files, args.reference, args.csv, args.md, args.section)
    for r in rows:
        print(f"{r['reading']}: gamma_min {r['gamma_min']:.4g} (LMI {r['gamma_lmi']:.4g}), "
              f"W x {r['w_scale_for_paper_gamma']:.3g} for the paper's gamma, energy "
              f"{r['energy_Nms']:.3f} N m s")
    return 0
