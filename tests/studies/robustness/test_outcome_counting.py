"""The robustness study and the claims count failed runs, never average them in (A-LOCK-8).

Oracles: hand-made tables with failed runs, whose counts are known by construction.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from replicate.core.vocabulary import ROBUSTNESS_METRICS, RUNS
from replicate.paper.claims import Context
from replicate.paper.report import _outcomes, completed_context
from replicate.studies.robustness.report import _divergence, _metrics, completed, fmt_range
from replicate.studies.robustness.shard import number_rows
from replicate.studies.robustness.stats import claim_fractions, number_ranges, summarize
from replicate.studies.robustness.study import MAIN_STUDY


def _claims_table():
    # 6 plants: 2 hold, 1 fails, 1 diverged, 1 never locked, 1 off target
    verdicts = ["supported", "supported", "not supported", "not evaluated", "not evaluated",
                "not evaluated"]
    problems = ["", "", "", "underactuated/game_theory diverged",
                "underactuated/game_theory never_locked", "fault_brakes/quasi_lpv off_target"]
    return pd.DataFrame({"study": MAIN_STUDY, "plant": range(6), "claim": "C-VIB-1",
                         "verdict": verdicts, "problem": problems})


def test_claim_fractions_count_failed_runs_apart():
    fr = claim_fractions(_claims_table(), {"C-VIB-1": "supported"}, 0.95, 0.9)
    row = fr.iloc[0]
    assert (row["plants"], row["evaluated"], row["holds"]) == (6, 3, 2)
    assert row["fraction"] == 2 / 3  # over the evaluated plants only
    assert row["diverged"] == 1 and row["not_completed"] == 3


def test_numbers_of_failed_runs_are_nan_and_counted():
    t = np.linspace(0.0, 1.0, 11)
    df = pd.DataFrame({"t": t, **{f"tau{j}": np.ones(11) for j in (1, 2, 3)}})
    ctx = Context(trajectories={"fault_brakes/game_theory": df})
    specs = [("T4-x", "T4", ["fault_brakes/game_theory", "fault_brakes/quasi_lpv"], None)]
    failed = {"fault_brakes/quasi_lpv": "never_locked"}
    rows = number_rows(specs, ctx, failed, "left", MAIN_STUDY, 0)
    assert rows[0][4] > 0 and math.isnan(rows[1][4])
    numbers = pd.DataFrame(rows + [(MAIN_STUDY, 1, "T4-x", "fault_brakes/quasi_lpv", 2.0)],
                           columns=["study", "plant", "id", "run", "value"])
    nr = number_ranges(numbers, {"T4-x": 1.0}, {}, (5, 95))
    q = nr[nr["run"] == "fault_brakes/quasi_lpv"].iloc[0]
    assert (q["n"], q["n_finite"], q["n_nan"]) == (2, 1, 1)
    assert fmt_range(q).endswith("(1 not completed of 2)")


def _metrics_table():
    rows = []
    outcomes = ["completed", "completed", "never_locked", "off_target", "diverged"]
    for e, c in RUNS:
        for i, o in enumerate(outcomes):
            r = {"study": MAIN_STUDY, "plant": i, "experiment": e, "controller": c,
                 "diverged": o == "diverged", "outcome": o, "diverged_reason": "",
                 "diverged_joint": 0, "diverged_time_s": math.nan, "last_phase": "APA_u"}
            for m in ROBUSTNESS_METRICS[1:]:
                r[m] = math.nan if o == "diverged" else (1.0 if o == "completed" else 100.0)
            if o == "diverged":
                r.update(diverged_reason="uncontrolled", diverged_joint=1, diverged_time_s=2.0)
            rows.append(r)
    return pd.DataFrame(rows)


def test_metric_distributions_are_over_completed_runs_with_the_failed_fraction():
    sm = _metrics_table()
    assert len(completed(sm[sm["experiment"] == "underactuated"])) == 2 * 2
    text = "\n".join(_metrics(sm, (5, 95), [MAIN_STUDY]))
    line = next(ln for ln in text.splitlines() if ln.startswith("| underactuated/game_theory"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[2:5] == ["1/5", "2/5", "0.6"]  # diverged, completed, failed fraction
    assert cells[5] == fmt_range(summarize([1.0, 1.0]))  # energy etc. of completed runs only
    assert "100" not in line  # the never-locked and off-target runs are not averaged in


def test_divergence_table_lists_every_outcome():
    table, _ = _divergence(_metrics_table(), [MAIN_STUDY])
    line = next(ln for ln in table if ln.startswith("| fault_brakes/quasi_lpv"))
    for part in ("completed 2", "never_locked 1", "off_target 1", "diverged 1"):
        assert part in line


def test_nominal_claims_skip_runs_that_did_not_complete():
    df = pd.DataFrame({"t": [0.0]})
    ctx = Context(trajectories={"a/x": df, "b/y": df, "c/z": df},
                  outcomes={"a/x": {"outcome": "completed", "lock_time_s": 1.1,
                                    "lock_cycles": 1, "lock_rule": "tolerance"},
                            "b/y": {"outcome": "never_locked", "lock_time_s": math.nan,
                                    "lock_cycles": 0, "lock_rule": "tolerance"}})
    assert set(completed_context(ctx).trajectories) == {"a/x", "c/z"}  # c/z: no record
    text = "\n".join(_outcomes(ctx.outcomes))
    assert "1 of 2 completed" in text and "never_locked" in text
