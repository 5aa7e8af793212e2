"""Commands of the quasi-LPV readings (issue 23, A-QLPV-16..18): ``quasi-lpv-reading-friction``
and ``quasi-lpv-readings-table``.

Each reading's designs are written by ``synth-quasi-lpv`` (its resolved phase settings as
``--params``) and its runs by ``simulate``; these commands run VI-A on the friction-only
plants of the robustness study and set the readings side by side.
"""

from __future__ import annotations

from pathlib import Path

from replicate.commands.common import existing_file, json_arg, key_files, parser, read_arm

__all__ = ["quasi_lpv_reading_friction", "quasi_lpv_readings_table"]


def quasi_lpv_reading_friction(argv: list[str]) -> int:
    """``quasi-lpv-reading-friction --controller C --gains PHASE=FILE... --plants PARQUET
    --params JSON --arm CSV --out PARQUET``: the VI-A run of one reading's designs (or of the
    game-theory designs, ``--controller game_theory``) on the friction-only plants.

    ``--params`` holds ``experiments`` (fully_actuated), ``simulation``, ``plant``, ``brakes``
    and ``robustness`` (the item study's section: only Coulomb friction on); ``--plants`` is
    the item study's plant table. Writes the per-plant metrics of
    :func:`replicate.studies.robustness.runs.run_batch`.
    """
    import pandas as pd

    from replicate.core import io
    from replicate.core.vocabulary import PHASE_GAINS
    from replicate.studies.quasi_lpv_readings.readings import FRICTION_EXPERIMENT
    from replicate.studies.robustness.runs import run_batch

    ap = parser("quasi-lpv-reading-friction", quasi_lpv_reading_friction.__doc__)
    ap.add_argument("--controller", required=True, choices=list(PHASE_GAINS))
    ap.add_argument("--gains", nargs="+", required=True, metavar="PHASE=FILE")
    ap.add_argument("--plants", required=True)
    ap.add_argument("--params", required=True)
    ap.add_argument("--arm", required=True, help="Table I (config model.parameters)")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    cfg = json_arg(args.params, "--params")
    gains = key_files(args.gains, "--gains", "PHASE")
    plants = pd.read_parquet(existing_file(args.plants, "plant table"))
    metrics, _ = run_batch(FRICTION_EXPERIMENT, args.controller, cfg, gains,
                           read_arm(args.arm), plants, engine="numpy")
    with io.atomic_write(args.out) as tmp:
        metrics.to_parquet(tmp, index=False)
    print(f"{FRICTION_EXPERIMENT}/{args.controller} on {len(plants)} friction-only plants: "
          f"median final error {metrics['final_error_deg'].median():.3f} deg")
    return 0


def quasi_lpv_readings_table(argv: list[str]) -> int:
    """``quasi-lpv-readings-table --params JSON --gains NAME/PHASE=FILE... --runs
    NAME/EXPERIMENT=FILE... --others RUN=FILE... --friction NAME=FILE... --reference CSV...
    --csv FILE --md FILE --section FILE``: the readings side by side, scored by the rule of
    A-QLPV-16.

    ``--params`` holds ``quasi_lpv`` (reading, readings), ``Ts`` (simulation.Ts),
    ``settling_band_deg`` (robustness) and ``compare`` (claim_params, energy_method);
    ``--others`` are the game-theory runs and designs (``gains:game_theory/<phase>``) the
    claims compare with; ``--friction`` holds one file per reading and ``game_theory``.
    """
    from replicate.studies.quasi_lpv_readings.table import write_table

    ap = parser("quasi-lpv-readings-table", quasi_lpv_readings_table.__doc__)
    ap.add_argument("--params", required=True)
    for name in ("--gains", "--runs", "--others", "--friction", "--reference"):
        ap.add_argument(name, nargs="+", required=True)
    for name in ("--csv", "--md", "--section"):
        ap.add_argument(name, required=True, type=Path)
    args = ap.parse_args(argv)
    files = {k: key_files(getattr(args, k), f"--{k}") for k in ("gains", "runs", "others",
                                                                "friction")}
    rows = write_table(json_arg(args.params, "--params"), files, args.reference, args.csv,
                       args.md, args.section)
    for r in rows:
        print(f"{r['reading']}: gamma {r['gamma_AAA']:.4g}/{r['gamma_APA_u']:.4g}/"
              f"{r['gamma_APA_l']:.4g}, slowest pole {r['slowest_pole_AAA_1_s']:.3g} 1/s, "
              f"score {r['score']}")
    return 0
