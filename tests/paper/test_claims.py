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
    # tracking error 10 exp(-t) deg: 1.35 deg at the disturbance (2 s), within 0.5 deg at 3.0 s
    lagged = synthetic_run(t_end=6.0, qf_deg=qf, lag_deg=10.0)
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
    assert via1.values[0][1] == pytest.approx(math.log(20.0) - 2.0, abs=0.011)
    assert via1.values[1][1] == 0.0  # the prompt run tracks its reference exactly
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


# --------------------------------------------------------------------------------------
# every claim can go either way: one run on which it holds, one on which it fails
# --------------------------------------------------------------------------------------
BRAKES = (("AAA", 0.0), ("brake", 2.5), ("APA_u", 3.5), ("APA_l", 5.0))
UNDER = (("APA_u", 0.0), ("APA_l", 1.5))
NO_BRAKES = (("AAA", 0.0), ("APA_u", 2.5))


def _rejects(df, t0: float, amp_deg: float, decay_s: float):
    """``df`` with a disturbance response ``amp e^{-(t - t0)/decay} sin(4 pi (t - t0))`` deg
    added to every joint from ``t0`` on: its tracking error leaves 0.5 deg until about
    ``t0 + decay ln(amp / 0.5)``."""
    t = df["t"].to_numpy()
    on = t >= t0 - 1e-9
    resp = np.radians(amp_deg) * np.exp(-(t[on] - t0) / decay_s) * np.sin(4 * np.pi * (t[on] - t0))
    for j in (1, 2, 3):
        df.loc[on, f"q{j}"] += resp
    return df


def _ringing(decay: float):
    """A brake-phase run whose joint-1 velocity rings as 30 e^{-decay t} cos(20 t) deg/s
    (the other joints locked at rest): it subsides (10 % of the peak) at ln(10) / decay."""
    df = synthetic_run(phases=BRAKES, tau_level=0.3)
    t = df["t"].to_numpy()
    kb = np.flatnonzero(df["phase"].to_numpy() == "brake")
    tb = t[kb] - t[kb[0]]
    for j in (1, 2, 3):
        df.loc[kb, f"dq{j}"] = 0.0
    df.loc[kb, "dq1"] = np.radians(30.0) * np.exp(-decay * tb) * np.cos(20 * tb)
    return df


def _restart(spike: bool):
    """A brake-phase run with torque 0.3 N m; ``spike``: 0.9 N m in the 0.1 s after release."""
    df = synthetic_run(phases=BRAKES, tau_level=0.3)
    if spike:
        t = df["t"].to_numpy()
        df.loc[(t >= 3.5 - 1e-9) & (t < 3.6), "tau2"] = 0.9
    return df


def _stepped(phases, t_fault: float, step: float, Ts: float = 0.01, **kw):
    """A run whose joint-1 torque steps by ``step`` N m at the fault."""
    df = synthetic_run(Ts=Ts, phases=phases, tau_level=0.05, **kw)
    df.loc[df["t"] >= t_fault - 1e-9, "tau1"] += step
    return df


def _markov(final_offset_deg=0.0, tau_level=0.05, jump=8, start=1, step=0.0):
    df = synthetic_run(Ts=0.02, phases=(("AAA", 0.0), ("APA_u", 4.0), ("APA_l", 6.0)),
                       tau_level=tau_level, final_offset_deg=final_offset_deg,
                       mode=lambda t, ph: np.where(ph == "AAA", start, np.where(
                           ph == "APA_u", start + jump, start + 16)).astype(float))
    df.loc[df["t"] >= 4.0 - 1e-9, "tau1"] += step
    return df


def _via(gt, ql):
    return {"fully_actuated/game_theory": gt, "fully_actuated/quasi_lpv": ql}


def _fa(amp=3.0, decay=0.1):
    return _rejects(synthetic_run(t_end=6.0, qf_deg=(-20, 30, -30), tau_level=0.2), 2.0, amp,
                    decay)


def _osc(tau_osc):
    return synthetic_run(t_end=6.0, qf_deg=(-20, 30, -30), tau_osc=tau_osc)


def _under(lag=0.0, osc=0.0):
    return synthetic_run(t_end=8.0, phases=UNDER, lag_deg=lag, osc_deg=osc,
                         osc_window=(0.0, 1.5))


def _gains(ql, gt, phase):
    return {f"quasi_lpv/{phase}": ({"gamma": ql}, {}), f"game_theory/{phase}": ({"gamma": gt}, {})}


def _brk(ql, gt):
    return {"fault_brakes/quasi_lpv": ql, "fault_brakes/game_theory": gt}


def _nob(ql, gt):
    return {"fault_no_brakes/quasi_lpv": ql, "fault_no_brakes/game_theory": gt}


def _energy_runs(levels):
    mk, ql, gt = levels
    return {"markov_fault/markovian": _markov(tau_level=mk),
            **_brk(synthetic_run(phases=BRAKES, tau_level=ql),
                   synthetic_run(phases=BRAKES, tau_level=gt))}


# claim id -> (trajectories, gains) on which it holds, and on which it fails
TWO_SIDED = {
    # game theory rejects the disturbance in ~0.9 s, quasi-LPV in ~0.18 s: both before the
    # reference itself reaches qf (the floor 1.495 s of the old metric), and the reverse
    "C-VIA-1": (lambda: (_via(_fa(decay=0.5), _fa(decay=0.1)), {}),
                lambda: (_via(_fa(decay=0.1), _fa(decay=0.5)), {})),
    "C-VIA-2": (lambda: ({"fully_actuated/quasi_lpv": _osc(0.05),
                          "fully_actuated/game_theory": _osc(0.0)}, {}),
                lambda: ({"fully_actuated/quasi_lpv": _osc(0.0),
                          "fully_actuated/game_theory": _osc(0.05)}, {})),
    "C-VIB-1": (lambda: ({"underactuated/quasi_lpv": _under(lag=1.0),
                          "underactuated/game_theory": _under(lag=3.0)}, {}),
                lambda: ({"underactuated/quasi_lpv": _under(lag=3.0),
                          "underactuated/game_theory": _under(lag=1.0)}, {})),
    "C-VIB-2": (lambda: ({}, _gains(1.3, 1.9, "APA_u")), lambda: ({}, _gains(2.0, 1.9, "APA_u"))),
    "C-VIB-3": (lambda: ({}, _gains(1.3, 1.9, "APA_l")), lambda: ({}, _gains(1.9, 1.9, "APA_l"))),
    "C-VIB-4": (lambda: ({"underactuated/game_theory": _under(osc=1.0),
                          "underactuated/quasi_lpv": _under()}, {}),
                lambda: ({"underactuated/game_theory": _under(),
                          "underactuated/quasi_lpv": _under()}, {})),
    "C-VIC-1": (lambda: (_nob(synthetic_run(phases=NO_BRAKES, final_offset_deg=5.0),
                              synthetic_run(phases=NO_BRAKES, final_offset_deg=-4.0)), {}),
                lambda: (_nob(synthetic_run(phases=NO_BRAKES),
                              synthetic_run(phases=NO_BRAKES, final_offset_deg=-4.0)), {})),
    "C-VIC-2": (lambda: (_brk(_ringing(1.5), _ringing(1.5)), {}),
                lambda: (_brk(_ringing(1.5), _ringing(8.0)), {})),
    "C-VIC-3": (lambda: (_brk(_restart(True), _restart(True)), {}),
                lambda: (_brk(_restart(True), _restart(False)), {})),
    "C-VIIC-1": (lambda: ({"markov_fault/markovian": _markov()}, {}),
                 lambda: ({"markov_fault/markovian": _markov(final_offset_deg=3.0)}, {})),
    "C-VIIC-2": (lambda: ({"markov_fault/markovian": _markov(step=0.4),
                           **_nob(_stepped(NO_BRAKES, 2.5, 0.1), _stepped(NO_BRAKES, 2.5, 0.1))},
                          {}),
                 lambda: ({"markov_fault/markovian": _markov(step=0.1),
                           **_nob(_stepped(NO_BRAKES, 2.5, 0.4), _stepped(NO_BRAKES, 2.5, 0.0))},
                          {})),
    "C-VIIC-3": (lambda: (_energy_runs((0.05, 0.3, 0.35)), {}),
                 lambda: (_energy_runs((0.5, 0.3, 0.35)), {})),
    "C-VIIC-4": (lambda: (_energy_runs((0.05, 0.3, 0.35)), {}),
                 lambda: (_energy_runs((0.05, 0.4, 0.35)), {})),
    "C-VIIC-5": (lambda: ({"markov_fault/markovian": _markov()}, {}),
                 lambda: ({"markov_fault/markovian": _markov(jump=9)}, {})),
    "C-VIIC-6": (lambda: ({"markov_fault/markovian": _markov()}, {}),
                 lambda: ({"markov_fault/markovian": _markov(start=2)}, {})),
}


def test_every_claim_of_the_register_has_a_two_sided_test():
    assert list(TWO_SIDED) == list(load_claims(REF)["id"])


@pytest.mark.parametrize("cid", list(TWO_SIDED))
def test_claim_metric_reaches_both_verdicts(cid):
    """The claim, with its parameters of claims.csv, is supported on one plausible run and
    not supported on another: no metric is stuck at one verdict (issue 23)."""
    verdicts = []
    for build in TWO_SIDED[cid]:
        traj, gains = build()
        (res,) = evaluate_claims(_claims(cid), Context(trajectories=traj, gains=gains))
        assert not res.problem, res.problem
        verdicts.append(res.verdict)
    assert verdicts == ["supported", "not supported"]


def test_via1_measures_disturbance_rejection_not_the_reference_reaching_qf():
    """C-VIA-1 (A-CMP-3): the settling of |q - q^d| after 2 s. On two runs that both reject
    the disturbance before the reference reaches qf, the old target (|q - qf|) gives both
    runs the reference's own time to enter the band -- a tie, whatever the controllers do."""
    slow, fast = _fa(decay=0.5), _fa(decay=0.1)
    (cl,) = _claims("C-VIA-1")["params"]
    assert cl["target"] == "qd"
    p = {k: v for k, v in cl.items() if k != "verdict"}
    t_slow, note = METRICS["settling_time"](slow, p)
    t_fast, _ = METRICS["settling_time"](fast, p)
    # 3 e^{-t/tau} <= 0.5 at tau ln 6 (the sine's zeros make it a little earlier)
    assert 0.5 * math.log(6) - 0.25 < t_slow <= 0.5 * math.log(6) + 0.01
    assert 0.1 * math.log(6) - 0.25 < t_fast <= 0.1 * math.log(6) + 0.01
    assert "|q - qd|" in note
    # the reference alone: a perfect tracker scores 0 on the new metric ...
    perfect = synthetic_run(t_end=6.0, qf_deg=(-20, 30, -30))
    assert METRICS["settling_time"](perfect, p)[0] == 0.0
    # ... and the reference's own time on the old one, which both runs then share
    old = {**p, "target": "qf", "qf_deg": [-20.0, 30.0, -30.0]}
    floor = METRICS["settling_time"](perfect, old)[0]
    assert floor > 1.0 and floor > t_slow
    assert METRICS["settling_time"](slow, old)[0] == METRICS["settling_time"](fast, old)[0] \
        == floor
    with pytest.raises(ValueError, match="settling_time.target"):
        METRICS["settling_time"](slow, {**p, "target": "q_final"})
