"""Command of the quasi-LPV envelope accounting: ``quasi-lpv-envelope`` (A-QLPV-14)."""

from __future__ import annotations

from replicate.commands.common import existing_file, key_files, parser, read_arm

__all__ = ["quasi_lpv_envelope"]


def _read_gains(items: list[str], what: str) -> dict:
    from replicate.core.io import read_gains

    return {k: read_gains(f) for k, f in key_files(items, what, "PHASE").items()}


def quasi_lpv_envelope(argv: list[str]) -> int:
    """``quasi-lpv-envelope --gains PHASE=FILE... --variant-gains PHASE=FILE...
    --trajectories FILE... --arm CSV --table CSV --section MD``.

    For every quasi-LPV trajectory (``--trajectories``): per sample, rho outside the box, a
    velocity outside the range the design's A covered, the rate of rho beyond its bound,
    and LMI (12) at the measured state (the stored designs of ``--gains``); per run and
    phase, the fractions (``--table``). The section (``--section``) adds the designs of both
    variants (``--variant-gains``: the zero-velocity designs) and the largest joint velocity
    of every run.
    """
    import pandas as pd

    from replicate.controllers import quasi_lpv_envelope as env
    from replicate.core import io
    from replicate.core.vocabulary import PHASES, QUASI_LPV_RUNS, QUASI_LPV_VARIANTS

    ap = parser("quasi-lpv-envelope", quasi_lpv_envelope.__doc__)
    ap.add_argument("--gains", nargs="+", required=True, metavar="PHASE=FILE")
    ap.add_argument("--variant-gains", nargs="+", required=True, metavar="PHASE=FILE")
    ap.add_argument("--trajectories", nargs="+", required=True)
    ap.add_argument("--arm", required=True, help="Table I (config model.parameters)")
    ap.add_argument("--table", required=True)
    ap.add_argument("--section", required=True)
    args = ap.parse_args(argv)
    arm = read_arm(args.arm)
    designs = _read_gains(args.gains, "--gains")
    variants = _read_gains(args.variant_gains, "--variant-gains")
    runs, velocities = [], []
    for path in args.trajectories:
        frame, meta = io.read_trajectory(existing_file(path, "trajectory"))
        run = (meta["experiment"], meta["controller"])
        if run not in QUASI_LPV_RUNS:
            raise ValueError(f"{path}: run {run[0]}/{run[1]} is not a quasi-LPV run")
        velocities.append(env.max_velocity_row(frame, *run))
        runs += env.run_rows(env.sample_checks(frame, designs, arm), *run,
                             QUASI_LPV_VARIANTS[0])
    rows = [env.design_row(m) for _, m in (*designs.values(), *variants.values())]
    rows.sort(key=lambda r: (PHASES.index(r["phase"]), QUASI_LPV_VARIANTS.index(r["variant"])))
    table = pd.DataFrame(runs)
    with io.atomic_write(args.table) as tmp:
        table.to_csv(tmp, index=False, float_format="%.6g")
    with io.atomic_write(args.section) as tmp:
        tmp.write_text(env.section(rows, runs, velocities), encoding="utf-8")
    print(table.to_string(index=False))
    return 0
