"""Commands of the experiments: ``simulate`` (one run) and ``disturbance-ratio``."""

from __future__ import annotations

import math

import numpy as np

from replicate.commands.common import json_arg, key_files, parser, read_arm
from replicate.core.vocabulary import CONTROLLERS, EXPERIMENTS

__all__ = ["simulate", "disturbance_ratio"]


def simulate(argv: list[str]) -> int:
    """``simulate --experiment E --controller C --gains KEY=FILE ... --params JSON --arm CSV
    --out FILE``: one run of Sections VI-VII.

    ``--params`` holds the configuration slices ``experiments`` (this experiment),
    ``simulation``, ``plant`` and ``brakes``; ``--arm`` is Table I, the controllers' model
    and the base of the simulated plant.
    """
    from replicate.core import io
    from replicate.paper.experiments import run_experiment

    ap = parser("simulate", simulate.__doc__)
    ap.add_argument("--experiment", required=True, choices=list(EXPERIMENTS))
    ap.add_argument("--controller", required=True, choices=list(CONTROLLERS))
    ap.add_argument("--gains", nargs="+", required=True, metavar="KEY=FILE")
    ap.add_argument("--params", required=True,
                    help="JSON with the keys experiments, simulation, plant, brakes")
    ap.add_argument("--arm", required=True, help="Table I (config model.parameters)")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    cfg = json_arg(args.params, "--params")
    gains = key_files(args.gains, "--gains", "PHASE")
    frame, meta = run_experiment(args.experiment, args.controller, cfg, gains,
                                 read_arm(args.arm))
    io.write_trajectory(args.out, frame, metadata=meta)
    last = frame.iloc[-1]
    err = np.degrees([last[f"q{j}"] - last[f"qd{j}"] for j in (1, 2, 3)])
    print(f"{args.experiment}/{args.controller}: {len(frame)} samples in "
          f"{meta['simulate_time_s']:.2f} s; final error {np.round(err, 3).tolist()} deg; "
          f"phases {[(round(e['t'], 3), e['phase']) for e in meta['events']]}")
    return 0


def disturbance_ratio(argv: list[str]) -> int:
    """``disturbance-ratio --trajectories FILE... --reference CSV --out CSV``.

    Tabulates, for both readings of the disturbance's time base (A-EXP-1), the ratio of
    the peak disturbance to the torque at the disturbance start, beside the paper's (from
    the reference table ``disturbance_ratio.csv``).
    """
    import pandas as pd

    from replicate.core import io
    from replicate.paper.experiments import TIME_BASES
    from replicate.paper.reference import load_reference, reference_folder

    ap = parser("disturbance-ratio", disturbance_ratio.__doc__)
    ap.add_argument("--trajectories", nargs="+", required=True)
    ap.add_argument("--reference", required=True,
                    help="the reference table data/reference/disturbance_ratio.csv")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    ref = load_reference("disturbance_ratio.csv", reference_folder([args.reference]))
    paper = dict(zip(ref["experiment"], ref["ratio"].astype(float), strict=True))
    rows = []
    for path in args.trajectories:
        _, meta = io.read_trajectory(path)
        if "disturbance_ratio" not in meta:
            raise ValueError(f"{path}: trajectory metadata has no disturbance_ratio")
        if meta["experiment"] not in paper:
            raise ValueError(f"{path}: {args.reference} has no ratio for experiment "
                             f"{meta['experiment']!r}")
        dr, p = meta["disturbance_ratio"], paper[meta["experiment"]]
        for base in TIME_BASES:
            rows.append({
                "experiment": meta["experiment"], "controller": meta["controller"],
                "time_base": base, "used_in_simulation": base == meta["disturbance"]["time_base"],
                "ratio": dr[base]["ratio"], "paper_ratio": p,
                "log10_distance": abs(math.log10(dr[base]["ratio"] / p)),
            })
    frame = pd.DataFrame(rows)
    with io.atomic_write(args.out) as tmp:
        frame.to_csv(tmp, index=False, float_format="%.6g")
    print(frame.to_string(index=False))
    return 0
