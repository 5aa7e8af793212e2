"""Tests of replicate.paper.claims: the claim metrics, the verdict rules, claims.csv checks and
the evaluation of claims on synthetic runs."""

from __future__ import annotations

import csv
import json
import math
import shutil

import numpy as np
import pytest

from replicate.paper.claims import (
    METRICS,
    VERDICT_KINDS,
    ClaimResult,
    Context,
    evaluate_claims,
    load_claims,
    verdict,
)
from replicate.paper.reference import load_reference
from tests.conftest import ROOT
from tests.paper.test_metrics import synthetic_run

REF = ROOT / "data" / "reference"


# --------------------------------------------------------------------------------------
# claim metrics on synthetic runs
# --------------------------------------------------------------------------------------
def test_final_error_metric():
    df = synthetic_run(final_offset_deg=3.0)
    val, _ = METRICS["final_error"](df, {"qf_deg": [20.0, 20.0, 20.0]})
    assert val == pytest.approx(3.0, abs=1e-6)
    val2, _ = METRICS["final_error"](synthetic_run(), {"qf_deg": [20, 20, 20]})
    assert val2 < 1e-6
    # only the joints asked for count: an offset set point on joint 2 is ignored
    val3, _ = METRICS["final_error"](synthetic_run(), {"qf_deg": [20, 25, 20], "joints": [1, 3]})
    assert val3 < 1e-6
    with pytest.raises(ValueError, match="joints"):
        METRICS["final_error"](df, {"qf_deg": [20, 20, 20], "joints": [0]})


def test_brake_oscillation_mode_jump_and_torque_rate_metrics():
    df = synthetic_run(phases=(("AAA", 0.0), ("brake", 2.5), ("APA_u", 3.5)), brake_osc=30.0)
    val, note = METRICS["brake_oscillation_time"](df, {"rel_band": 0.1, "floor_deg_s": 1.0,
                                                       "quiet_s": 0.25})
    # envelope exp(-1.5 t) reaches 10 % at 1.54 s > the 1 s brake phase: censored at 1 s
    assert val == pytest.approx(1.0, abs=1e-6) and "lower bound" in note
    val, _ = METRICS["brake_oscillation_time"](df, {"rel_band": 0.5, "floor_deg_s": 1.0})
    assert 0.3 < val < math.log(2) / 1.5 + 0.01
    with pytest.raises(ValueError, match="no 'brake' phase"):
        METRICS["brake_oscillation_time"](synthetic_run(), {"rel_band": 0.1, "floor_deg_s": 1})
    mk = synthetic_run(Ts=0.02, phases=(("AAA", 0.0), ("APA_u", 4.0)),
                       mode=lambda t, ph: np.where(ph == "AAA", 3.0, 11.0))
    assert METRICS["mode_jump"](mk, {})[0] == 8.0  # 3 -> 11 at the fault
    assert METRICS["initial_mode"](mk, {})[0] == 3.0
    with pytest.raises(ValueError, match="'mode' column"):
        METRICS["initial_mode"](synthetic_run(), {})
    step = synthetic_run(phases=(("AAA", 0.0), ("APA_u", 2.5)), tau_level=0.0)
    step.loc[step["t"] >= 2.5 - 1e-9, "tau1"] = 0.4
    rate, _ = METRICS["max_torque_rate"](step, {"window_s": 0.5, "dt_s": 0.02,
                                                "joints": [1, 3]})
    assert rate == pytest.approx(0.4 / 0.02)
    # the step is on joint 1 only: joints 2, 3 see no rate
    rate23, _ = METRICS["max_torque_rate"](step, {"window_s": 0.5, "dt_s": 0.02,
                                                  "joints": [2, 3]})
    assert rate23 == 0.0


def test_energy_restart_and_gamma_metrics():
    # constant torque 0.3 N m on 3 joints, zero in the 1 s brake phase of a 10 s run
    df = synthetic_run(phases=(("AAA", 0.0), ("brake", 2.5), ("APA_u", 3.5)), tau_level=0.3)
    val, _ = METRICS["energy"](df, {})
    assert val == pytest.approx(3 * 0.3 * 9.0, rel=1e-9)
    # a torque 0.9 right after the brakes release against 0.3 before the fault
    t = df["t"].to_numpy()
    df.loc[(t >= 3.5 - 1e-9) & (t < 3.6), "tau2"] = 0.9
    ratio, _ = METRICS["restart_torque_ratio"](df, {"window_s": 0.5})
    assert ratio == pytest.approx(3.0)
    gains = ({"gamma": np.array([[1.35]]), "K": np.eye(2)}, {})
    assert METRICS["gamma"](gains, {})[0] == pytest.approx(1.35)
    with pytest.raises(ValueError, match="no 'gamma'"):
        METRICS["gamma"](({"K": np.eye(2)}, {}), {})


def test_verdict_rules():
    assert verdict([2.0, 1.0], {"kind": "greater_first"})
    assert not verdict([2.0, 1.0], {"kind": "greater_first", "min_first": 3})
    assert not verdict([2.0, 2.0], {"kind": "greater_first"})  # a tie is not "greater"
    assert verdict([1.0, 2.0, 3.0], {"kind": "less_first"})
    assert not verdict([2.0, 1.0, 3.0], {"kind": "less_first"})
    assert verdict([0.39, 0.78, 0.94], {"kind": "increasing"})
    assert not verdict([0.78, 0.39, 0.94], {"kind": "increasing"})
    assert verdict([5.0, 4.0], {"kind": "all_above", "value": 1.0})
    assert not verdict([0.5], {"kind": "all_below", "value": 0.5})
    assert verdict([1.0, 1.2], {"kind": "all_at_least", "value": 1.0})
    assert not verdict([0.99, 1.2], {"kind": "all_at_least", "value": 1.0})
    assert verdict([8.0], {"kind": "all_equal", "value": 8})
    assert not verdict([7.0], {"kind": "all_equal", "value": 8})
    with pytest.raises(ValueError, match="verdict kind"):
        verdict([1.0], {"kind": "bigger"})


# --------------------------------------------------------------------------------------
# claims.csv
# --------------------------------------------------------------------------------------
def test_load_claims_reads_every_claim_of_the_file():
    with open(REF / "claims.csv", newline="", encoding="utf-8") as fh:
        raw = list(csv.DictReader(fh))
    df = load_claims(REF)
    assert list(df["id"]) == [r["id"] for r in raw]
    assert set(df["metric"]) <= set(METRICS)
    for p in df["params"]:
        assert p["verdict"]["kind"] in VERDICT_KINDS


def _mutate_claim(tmp_path, cid: str, mutate):
    """Copy data/reference to tmp_path/ref and apply ``mutate(row)`` to claim ``cid``."""
    shutil.copytree(REF, tmp_path / "ref")
    path = tmp_path / "ref" / "claims.csv"
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        fields, rows = reader.fieldnames, list(reader)
    hit = [r for r in rows if r["id"] == cid]
    assert len(hit) == 1
    mutate(hit[0])
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
    return path


def _params(edit):
    def mutate(row):
        p = json.loads(row["params"])
        edit(p)
        row["params"] = json.dumps(p)
    return mutate


@pytest.mark.parametrize("cid, mutate, message", [
    ("C-VIA-1", lambda r: r.update(metric="vibes"), r"metric 'vibes' is not implemented"),
    ("C-VIB-1", _params(lambda p: p.pop("verdict")), r"'verdict' entry"),
    ("C-VIC-1", lambda r: r.update(params="[1, 2]"), r"'verdict' entry"),
    ("C-VIIC-4", _params(lambda p: p["verdict"].update(kind="bigger")), r"kind must be one of"),
    ("C-VIC-2", _params(lambda p: p["verdict"].pop("value")), r"'all_at_least' needs a 'value'"),
    ("C-VIIC-6", lambda r: r.update(inputs=" ; "), r"no inputs"),
])
def test_malformed_claim_raises_naming_file_and_claim(tmp_path, cid, mutate, message):
    path = _mutate_claim(tmp_path, cid, mutate)
    with pytest.raises(ValueError, match=message) as exc:
        load_claims(tmp_path / "ref")
    assert str(path) in str(exc.value)
    assert f"claim {cid!r}" in str(exc.value)


def test_load_reference_leaves_the_claim_checks_to_load_claims(tmp_path):
    _mutate_claim(tmp_path, "C-VIA-1", lambda r: r.update(metric="vibes"))
    df = load_reference("claims.csv", tmp_path / "ref")  # the table itself is well formed
    assert df.loc[df["id"] == "C-VIA-1", "metric"].item() == "vibes"
    with pytest.raises(ValueError, match="not implemented"):
        load_claims(tmp_path / "ref")


# --------------------------------------------------------------------------------------
# evaluating claims
# --------------------------------------------------------------------------------------
def _claims(*ids):
    df = load_claims(REF)
    return df[df["id"].isin(ids)].reset_index(drop=True)


def _markov_run():
    return synthetic_run(Ts=0.02, phases=(("AAA", 0.0), ("APA_u", 4.0), ("APA_l", 6.0)),
                         tau_level=0.05,
                         mode=lambda t, ph: np.where(ph == "AAA", 1 + (t > 2.0) * 7,
                                                     np.where(ph == "APA_u", 16, 24)).astype(float))


def test_evaluate_claims_on_synthetic_runs():
    qf = (-20, 30, -30)
    lagged = synthetic_run(t_end=6.0, qf_deg=qf, lag_deg=3.0)
    prompt = synthetic_run(t_end=6.0, qf_deg=qf)
    ctx = Context(trajectories={"fully_actuated/game_theory": lagged,
                                "fully_actuated/quasi_lpv": prompt,
                                "markov_fault/markovian": _markov_run()},
                  gains={"quasi_lpv/APA_u": ({"gamma": 1.3}, {}),
                         "game_theory/APA_u": ({"gamma": 1.9}, {})})
    res = {r.id: r for r in evaluate_claims(_claims("C-VIA-1", "C-VIB-2", "C-VIIC-5",
                                                    "C-VIIC-6"), ctx)}
    assert all(isinstance(r, ClaimResult) for r in res.values())
    # the lagging run settles later: game theory "takes more time"
    via1 = res["C-VIA-1"]
    assert via1.verdict == "supported" and not via1.problem
    assert [inp for inp, _, _ in via1.values] == ["fully_actuated/game_theory",
                                                  "fully_actuated/quasi_lpv"]
    assert via1.values[0][1] > via1.values[1][1]
    assert via1.assumptions == ["A-CMP-3"]
    assert res["C-VIB-2"].verdict == "supported"  # 1.3 < 1.9
    assert [v for _, v, _ in res["C-VIB-2"].values] == pytest.approx([1.3, 1.9])
    # the chain jumps from mode 8 to 16 at the fault (8 = one set of operation points)
    assert res["C-VIIC-5"].values[0][1] == 8.0 and res["C-VIIC-5"].verdict == "supported"
    assert res["C-VIIC-6"].values[0][1] == 1.0 and res["C-VIIC-6"].verdict == "supported"
    # swap the runs: the claim is not supported any more
    swapped = Context(trajectories={"fully_actuated/game_theory": prompt,
                                    "fully_actuated/quasi_lpv": lagged})
    assert evaluate_claims(_claims("C-VIA-1"), swapped)[0].verdict == "not supported"


def test_evaluate_claims_not_evaluated_names_the_input():
    ctx = Context(trajectories={"fault_brakes/quasi_lpv": synthetic_run(),  # no brake phase
                                "fault_brakes/game_theory": synthetic_run()})
    res = {r.id: r for r in evaluate_claims(_claims("C-VIIC-1", "C-VIC-2"), ctx)}
    assert res["C-VIIC-1"].verdict == "not evaluated"
    assert res["C-VIIC-1"].problem == "input markov_fault/markovian not available"
    assert res["C-VIC-2"].verdict == "not evaluated"
    assert res["C-VIC-2"].problem.startswith("fault_brakes/quasi_lpv: ")
    assert "brake" in res["C-VIC-2"].problem
