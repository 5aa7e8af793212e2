"""Cost of the L2-gain check per design (issue 12), and of the study in the default run.

For each row of the L2-gain table (``replicate.core.vocabulary.l2gain_designs``) whose gains file
exists (run the workflow first, or pass ``--gains-root`` to a folder holding
``results/gains``), the check is run in-process exactly as its rule runs it
(``replicate.studies.l2gain.study.measure_design`` /
``replicate.studies.l2gain.markov.measure_mjls`` with the configuration's ``l2gain`` section),
and timed: wall and CPU seconds, forward runs of the
simulator, linearizations, the empirical and certified gamma. Python start-up and imports
(about 0.6 s per job in the workflow) are not included; ``--horizons`` repeats the game-theory
AAA check at other horizons to show the cost/accuracy trade-off of the budget.

Run ``python benchmarks/l2gain.py [--no-write] [--horizons 1 2 4]``; it prints a table and
writes the "l2gain" section of benchmarks/results.md.
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from simulator import machine, md_table, update_results  # noqa: E402


def run(gains_root: Path, horizons: list[float]) -> str:
    from replicate.arm.model import load_parameters
    from replicate.config import load_config
    from replicate.core import vocabulary as V
    from replicate.studies.l2gain.markov import measure_mjls
    from replicate.studies.l2gain.study import check_params, load_design, measure_design

    cfg = load_config(ROOT)
    arm = load_parameters(ROOT / cfg["model"]["parameters"])
    p = check_params(cfg["l2gain"])
    rows, total_wall, total_cpu = [], 0.0, 0.0
    for controller, phase, variant, gains in V.l2gain_designs():
        path = gains_root / gains
        if not path.is_file():
            print(f"skip {controller} {phase} {variant}: {path} missing")
            continue
        t0, c0 = time.perf_counter(), time.process_time()
        if variant == V.L2GAIN_MJLS:
            rec, _ = measure_mjls(str(path), p, cfg["seed"])
        else:
            design = load_design(controller, phase, variant, str(path), arm)
            rec, _ = measure_design(design, cfg, arm, p, cfg["seed"])
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        total_wall += wall
        total_cpu += cpu
        rows.append([controller, phase, variant, f"{wall:.2f}", f"{cpu:.2f}",
                     rec["forward_runs"], rec.get("linearizations", "-"),
                     f"{rec['gamma_empirical']:.6g}", f"{rec['gamma_certified']:.6g}",
                     "yes" if rec["violated"] else "no"])
        print(" | ".join(str(c) for c in rows[-1]), flush=True)
    text = [f"#### L2-gain check per design (benchmarks/l2gain.py)\n\nMachine: {machine()}.\n",
            f"Budget: horizon {cfg['l2gain']['arm']['horizon_s']} s + "
            f"{cfg['l2gain']['arm']['tail_s']} s, levels {cfg['l2gain']['arm']['amplitudes_Nm']}"
            f" N m, {cfg['l2gain']['estimator']['iterations']} power step(s) per level.\n",
            md_table(["controller", "phase", "variant", "wall s", "CPU s", "forward runs",
                      "linearizations", "gamma empirical", "gamma certified", "violated"], rows),
            f"\nTotal: {total_wall:.1f} s wall, {total_cpu:.1f} s CPU for {len(rows)} designs "
            f"(in the workflow: one job per design, 2 cores).\n"]
    if horizons:
        text.append(horizon_table(cfg, arm, p, gains_root, horizons))
    return "\n".join(text)


def horizon_table(cfg, arm, p, gains_root: Path, horizons) -> str:
    """The game-theory AAA check at several horizons: cost and the estimate."""
    from replicate.core import vocabulary as V
    from replicate.studies.l2gain.study import load_design, measure_design

    path = gains_root / V.gains_path("game_theory", "AAA")
    rows = []
    for H in horizons:
        q = copy.deepcopy(p)
        q["arm"]["horizon_s"] = float(H)
        design = load_design("game_theory", "AAA", V.L2GAIN_STORED, str(path), arm)
        c0 = time.process_time()
        rec, _ = measure_design(design, cfg, arm, q, cfg["seed"])
        rows.append([f"{H:g}", f"{time.process_time() - c0:.2f}",
                     f"{rec['gamma_empirical']:.6g}", f"{rec['gamma_small_signal']:.6g}"])
        print(" | ".join(rows[-1]), flush=True)
    return ("\nGame theory AAA at other horizons (the frozen sampled loop at rest has H-inf "
            "norm 1.90097):\n\n" + md_table(["horizon s", "CPU s", "gamma empirical",
                                              "small-signal"], rows) + "\n")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gains-root", type=Path, default=ROOT,
                    help="folder holding results/gains (default: the repository)")
    ap.add_argument("--horizons", type=float, nargs="*", default=[],
                    help="also time the game-theory AAA check at these horizons (s)")
    ap.add_argument("--no-write", action="store_true", help="do not update results.md")
    args = ap.parse_args()
    text = run(args.gains_root, args.horizons)
    print(text)
    if not args.no_write:
        update_results("l2gain", text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
