"""The lock rules over the robustness family and on the nominal runs (issue 20, A-LOCK-7).

For each rule of :data:`replicate.simulation.lock.LOCK_RULES` (config
``experiments.<exp>.lock_rule``, everything else as configured):

1. the robustness study's main plants (``robustness.study.plants`` plants drawn with its
   seed, every item of the ``robustness`` section on) x the 9 runs, batched
   (:func:`replicate.studies.robustness.runs.run_batch`): how many plant-runs end in each
   task outcome;
2. the 9 nominal runs (:func:`replicate.paper.experiments.run_experiment`): their outcome and
   every phase switch, against the ``tolerance`` rule's (the largest shift in samples).

The default rule is chosen by A-LOCK-7's rule, stated before this was run: the rule with
the most ``completed`` plant-runs among those whose nominal phase switches all lie within
one control sample of the ``tolerance`` rule's (ties: the earlier rule in LOCK_RULES).

Run ``python benchmarks/lock_rules.py [--plants 64]`` (needs ``results/gains``); prints a
Markdown table and the chosen rule. It writes nothing.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plants", type=int, default=None)
    args = ap.parse_args(argv)
    from replicate.arm.model import nominal_parameters
    from replicate.arm.plant import sample_plants
    from replicate.config import load_config, merge
    from replicate.core.vocabulary import RUNS, run_gains
    from replicate.paper.experiments import run_experiment
    from replicate.simulation.lock import LOCK_RULES, OUTCOMES
    from replicate.studies.robustness.runs import run_batch

    base, arm = load_config(ROOT), nominal_parameters()
    st = base["robustness"]["study"]
    n = args.plants or st["plants"]
    plants = sample_plants(base["robustness"], arm, n, st["seed"])
    lock_exps = [e for e, v in base["experiments"].items() if "settle_tol_deg" in v]
    rows, nominal = {}, {}
    for rule in LOCK_RULES:
        cfg = merge(base, {"experiments": {e: {"lock_rule": rule} for e in lock_exps}})
        counts = Counter()
        for e, c in RUNS:
            gains = {k: str(ROOT / v) for k, v in run_gains(e, c).items()}
            m, _ = run_batch(e, c, cfg, gains, arm, plants)
            counts.update(m["outcome"])
            _, meta = run_experiment(e, c, cfg, gains, arm)
            nominal[(rule, e, c)] = meta
        rows[rule] = counts
        print(rule, dict(counts), file=sys.stderr, flush=True)
    ok = {}
    print(f"| rule | {' | '.join(OUTCOMES)} | nominal outcomes | max nominal switch shift "
          "[samples] |")
    print("|---|" + "---|" * (len(OUTCOMES) + 2))
    for rule in LOCK_RULES:
        shift, outs = 0.0, Counter()
        for e, c in RUNS:
            a, b = nominal[(rule, e, c)], nominal[("tolerance", e, c)]
            ta, tb = [x["t"] for x in a["events"]], [x["t"] for x in b["events"]]
            outs[a["outcome"]] += 1
            if len(ta) != len(tb):
                shift = float("inf")
            else:
                shift = max([shift] + [abs(x - y) / a["Ts"] for x, y in zip(ta, tb, strict=True)])
        ok[rule] = shift <= 1.0 + 1e-9
        print(f"| {rule} | " + " | ".join(str(rows[rule][o]) for o in OUTCOMES)
              + f" | {dict(outs)} | {shift:.3g} |")
    eligible = [r for r in LOCK_RULES if ok[r]]
    best = max(eligible, key=lambda r: (rows[r]["completed"], -LOCK_RULES.index(r)))
    print(f"\nchosen (A-LOCK-7): {best}; {n} plants x {len(RUNS)} runs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
