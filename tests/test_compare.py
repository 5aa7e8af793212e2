"""Tests of replicate.compare: reference tables, claim metrics, errata and the report."""

from __future__ import annotations

import csv
import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from replicate import compare, io, model
from replicate.compare import (
    REFERENCE_FILES,
    disturbance_ratio,
    energy,
    hysteresis_crossings,
    load_reference,
    settling_time,
    subsiding_time,
    total_variation,
    verdict,
)
from replicate.controllers.markov import transition_from_blocks

ROOT = Path(__file__).resolve().parents[1]
REF = ROOT / "data" / "reference"
PAPER = Path("/work/shared/paper/siqueira-terra-2004.md")


# --------------------------------------------------------------------------------------
# synthetic runs shaped like the experiments' trajectories
# --------------------------------------------------------------------------------------
def quintic(t, T):
    s = np.clip(t / T, 0.0, 1.0)
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def synthetic_run(t_end=10.0, Ts=0.01, qf_deg=(20.0, 20.0, 20.0), T=4.0, phases=(("AAA", 0.0),),
                  lag_deg=0.0, final_offset_deg=0.0, osc_deg=0.0, osc_window=(0.0, 0.0),
                  tau_level=0.2, tau_osc=0.0, dist=None, mode=None, brake_osc=0.0):
    """A plausible run: quintic reference, a position = reference - lag + offset, torques."""
    t = np.arange(0.0, t_end + Ts / 2, Ts)
    n = t.size
    qd = np.radians(np.asarray(qf_deg))[None, :] * quintic(t, T)[:, None]
    q = qd.copy()
    q -= np.radians(lag_deg) * np.exp(-t)[:, None]
    q += np.radians(final_offset_deg) * quintic(t, t_end)[:, None]
    a, b = osc_window
    win = (t >= a) & (t <= b)
    q[win, 2] += np.radians(osc_deg) * np.sin(2 * np.pi * 3 * (t[win] - a))
    ph = np.empty(n, dtype=object)
    for name, start in phases:
        ph[t >= start - 1e-9] = name
    dq = np.gradient(q, t, axis=0)
    if brake_osc:
        kb = np.nonzero(ph == "brake")[0]
        if kb.size:
            tb = t[kb] - t[kb[0]]
            dq[kb, 0] = np.radians(brake_osc) * np.exp(-1.5 * tb) * np.cos(20 * tb)
    tau = tau_level * np.ones((n, 3)) + tau_osc * np.sin(2 * np.pi * 5 * t)[:, None]
    tau[ph == "brake"] = 0.0
    taud = np.zeros((n, 3))
    if dist is not None:
        start, amp = dist
        on = t >= start - 1e-9
        taud[on] = np.asarray(amp)[None, :] * np.exp(-2 * t[on])[:, None] * np.sin(
            4 * np.pi * t[on])[:, None]
    cols = {"t": t}
    for key, arr in (("q", q), ("dq", dq), ("qd", qd), ("dqd", np.gradient(qd, t, axis=0)),
                     ("tau", tau), ("taud", taud)):
        for j in range(3):
            cols[f"{key}{j + 1}"] = arr[:, j]
    df = pd.DataFrame(cols)
    df["phase"] = pd.Series(list(ph), dtype="string")
    if mode is not None:
        df["mode"] = mode(t, ph)
    return df




def write_inputs(tmp: Path, *, markov_gamma=10.0, with_q_lin=True) -> dict:
    """All inputs of the compare rule, synthetic, under ``tmp``; returns the path lists."""
    runs = {
        ("fully_actuated", "quasi_lpv"): synthetic_run(
            t_end=6.0, qf_deg=(-20, 30, -30), dist=(2.0, (3, -2, 2)), tau_osc=0.05),
        ("fully_actuated", "game_theory"): synthetic_run(
            t_end=6.0, qf_deg=(-20, 30, -30), dist=(2.0, (3, -2, 2)), lag_deg=3.0),
        ("underactuated", "quasi_lpv"): synthetic_run(
            t_end=8.0, phases=(("APA_u", 0.0), ("APA_l", 1.5)), dist=(0.3, (0.5, 0, -0.05))),
        ("underactuated", "game_theory"): synthetic_run(
            t_end=8.0, phases=(("APA_u", 0.0), ("APA_l", 1.5)), dist=(0.3, (0.5, 0, -0.05)),
            osc_deg=1.0, osc_window=(0.3, 1.5)),
        ("fault_no_brakes", "quasi_lpv"): synthetic_run(
            phases=(("AAA", 0.0), ("APA_u", 2.5)), final_offset_deg=5.0),
        ("fault_no_brakes", "game_theory"): synthetic_run(
            phases=(("AAA", 0.0), ("APA_u", 2.5)), final_offset_deg=-4.0),
        ("fault_brakes", "quasi_lpv"): synthetic_run(
            phases=(("AAA", 0.0), ("brake", 2.5), ("APA_u", 3.5), ("APA_l", 5.0)),
            brake_osc=30.0, tau_level=0.3),
        ("fault_brakes", "game_theory"): synthetic_run(
            phases=(("AAA", 0.0), ("brake", 2.5), ("APA_u", 3.5), ("APA_l", 5.0)),
            brake_osc=30.0, tau_level=0.35),
        ("markov_fault", "markovian"): synthetic_run(
            Ts=0.02, phases=(("AAA", 0.0), ("APA_u", 4.0), ("APA_l", 6.0)), tau_level=0.05,
            mode=lambda t, ph: np.where(ph == "AAA", 1 + (t > 2.0) * 7,
                                        np.where(ph == "APA_u", 16, 24)).astype(float)),
    }
    traj = []
    for (e, c), df in runs.items():
        p = tmp / "results" / "trajectories" / e / f"{c}.parquet"
        io.write_trajectory(p, df, metadata={"experiment": e, "controller": c})
        traj.append(str(p))
    gains = []
    gam = {"quasi_lpv": {"AAA": 1.0, "APA_u": 1.3, "APA_l": 1.7}, "game_theory": dict.fromkeys(
        ("AAA", "APA_u", "APA_l"), 1.9)}
    for c, by in gam.items():
        for ph, g in by.items():
            p = tmp / "results" / "gains" / c / f"{ph}.parquet"
            entries = {"K": np.eye(2), "gamma": g}
            if c == "game_theory":
                entries["gamma_infimum"] = math.sqrt(3.5)
            io.write_gains(p, entries)
            gains.append(str(p))
    pts = np.array([[5 + 10 * (i % 2), 5 + 10 * ((i // 2) % 2), 5 + 10 * (i // 4)]
                    for i in range(8)], dtype=float)
    entries = {"P": transition_from_blocks(), "gamma": markov_gamma}
    if with_q_lin:
        entries["q_lin"] = np.radians(np.vstack([pts, pts, pts]))
    p = tmp / "results" / "gains" / "markov" / "uarm2.parquet"
    io.write_gains(p, entries)
    gains.append(str(p))
    tables = []
    from replicate import tables as tb

    out = tmp / "results" / "tables"
    tb.write_table(tb.table1(ROOT / "data" / "uarm2_parameters.csv"), out / "table1.csv",
                   out / "table1.md", "Table I")
    t2, _ = tb.table2(gains[:6], REF)
    tb.write_table(t2, out / "table2.csv", out / "table2.md", "Table II")
    tb.write_table(tb.table3(gains[6], REF), out / "table3.csv", out / "table3.md", "III")
    t4, _ = tb.table4([t for t in traj if "fault_brakes" in t or "markov" in t], REF)
    tb.write_table(t4, out / "table4.csv", out / "table4.md", "Table IV")
    tables = [str(out / f"table{n}.csv") for n in (1, 2, 3, 4)]
    return {"trajectories": traj, "gains": gains, "tables": tables}


# --------------------------------------------------------------------------------------
# metrics on synthetic signals
# --------------------------------------------------------------------------------------
def test_energy_constant_torque_is_analytic():
    t = np.arange(0.0, 2.5 + 1e-12, 0.005)
    tau = np.column_stack([np.full(t.size, 0.3), np.full(t.size, -0.2), np.full(t.size, 0.1)])
    expected = (0.3 + 0.2 + 0.1) * 2.5
    assert energy(t, tau) == pytest.approx(expected, rel=1e-12)
    assert energy(t, tau, method="trapezoid") == pytest.approx(expected, rel=1e-12)


def test_energy_left_riemann_is_exact_for_zoh_torque():
    # torque held constant on each sample interval: sum |tau_k| Ts exactly
    t = np.arange(0, 11) * 0.1
    tau = np.array([1, -2, 3, -4, 5, -6, 7, -8, 9, -10, 99], dtype=float)
    assert energy(t, tau) == pytest.approx(0.1 * sum(range(1, 11)), rel=1e-12)
    with pytest.raises(ValueError, match="method"):
        energy(t, tau, method="simpson")
    with pytest.raises(ValueError, match="increasing"):
        energy(t[::-1], tau)


def test_total_variation_of_a_sine():
    t = np.linspace(0, 3, 30001)  # three full cycles of amplitude 2
    assert total_variation(2 * np.sin(2 * np.pi * t)) == pytest.approx(3 * 4 * 2, rel=1e-4)
    assert total_variation(np.linspace(0, 5, 11)) == pytest.approx(5.0)


def test_settling_time_of_exponential_decay():
    t = np.arange(0, 10, 0.001)
    err = np.where(t < 2.0, 0.0, 5.0 * np.exp(-(t - 2.0)))
    ts = settling_time(t, err, t0=2.0, band=0.5)
    assert ts == pytest.approx(math.log(10.0), abs=2e-3)
    assert settling_time(t, np.zeros_like(t), 2.0, 0.5) == 0.0
    assert math.isinf(settling_time(t, np.ones_like(t), 2.0, 0.5))
    # several columns: the worst joint counts
    two = np.column_stack([err, 2 * err])
    assert settling_time(t, two, 2.0, 0.5) == pytest.approx(math.log(20.0), abs=2e-3)


def test_subsiding_time_of_a_damped_oscillation():
    t = np.arange(0, 3, 0.0005)
    zeta_w, w = 1.6, 20.0
    v = np.exp(-zeta_w * t) * np.cos(w * t)
    s, censored = subsiding_time(t, v, 0.0, 3.0, rel_band=0.1, floor=0.0)
    assert not censored
    # the envelope reaches 10 % at ln(10)/1.6 = 1.44 s; the last peak above it is within
    # half a period (pi/20 s) before that
    assert math.log(10) / zeta_w - math.pi / w <= s <= math.log(10) / zeta_w + 1e-3
    s2, censored2 = subsiding_time(t, v, 0.0, 1.0, rel_band=0.1, floor=0.0, quiet=0.2)
    assert censored2 and s2 == pytest.approx(1.0)
    assert subsiding_time(t, 1e-3 * v, 0.0, 3.0, 0.1, floor=0.01) == (0.0, False)


def test_hysteresis_crossings_counts_half_cycles_not_noise():
    t = np.linspace(0, 1.5, 1501)
    osc = np.sin(2 * np.pi * 2 * t)  # 3 cycles -> 5 sign changes
    assert hysteresis_crossings(osc, 0.1) == 5
    rng = np.random.default_rng(0)
    assert hysteresis_crossings(0.05 * rng.standard_normal(1000), 0.2) == 0


def test_final_error_metric():
    df = synthetic_run(final_offset_deg=3.0)
    val, _ = compare.METRICS["final_error"](df, {"qf_deg": [20.0, 20.0, 20.0]})
    assert val == pytest.approx(3.0, abs=1e-6)
    val2, _ = compare.METRICS["final_error"](synthetic_run(), {"qf_deg": [20, 20, 20]})
    assert val2 < 1e-6


def test_disturbance_ratio_from_trajectory():
    df = synthetic_run(t_end=6.0, dist=(2.0, (3.0, -2.0, 0.0)), tau_level=0.5)
    r = disturbance_ratio(df, 2.0)
    t = np.linspace(2.0, 6.0, 400001)
    peak1 = np.max(3 * np.exp(-2 * t) * np.abs(np.sin(4 * np.pi * t)))
    assert r["per_joint"][0] == pytest.approx(peak1 / 0.5, rel=1e-3)
    assert r["per_joint"][1] == pytest.approx(2 / 3 * peak1 / 0.5, rel=1e-3)
    assert math.isnan(r["per_joint"][2])
    assert r["ratio"] == pytest.approx(r["per_joint"][0])
    assert r["start_sample_s"] == pytest.approx(2.0)


def test_brake_oscillation_mode_jump_and_torque_rate_metrics():
    df = synthetic_run(phases=(("AAA", 0.0), ("brake", 2.5), ("APA_u", 3.5)), brake_osc=30.0)
    val, note = compare.METRICS["brake_oscillation_time"](df, {"rel_band": 0.1,
                                                               "floor_deg_s": 1.0,
                                                               "quiet_s": 0.25})
    # envelope exp(-1.5 t) reaches 10 % at 1.54 s > the 1 s brake phase: censored at 1 s
    assert val == pytest.approx(1.0, abs=1e-6) and "lower bound" in note
    val, _ = compare.METRICS["brake_oscillation_time"](df, {"rel_band": 0.5,
                                                            "floor_deg_s": 1.0})
    assert 0.3 < val < math.log(2) / 1.5 + 0.01
    mk = synthetic_run(Ts=0.02, phases=(("AAA", 0.0), ("APA_u", 4.0)),
                       mode=lambda t, ph: np.where(ph == "AAA", 3.0, 11.0))
    assert compare.METRICS["mode_jump"](mk, {})[0] == 8.0
    assert compare.METRICS["initial_mode"](mk, {})[0] == 3.0
    step = synthetic_run(phases=(("AAA", 0.0), ("APA_u", 2.5)), tau_level=0.0)
    step.loc[step["t"] >= 2.5 - 1e-9, "tau1"] = 0.4
    rate, _ = compare.METRICS["max_torque_rate"](step, {"window_s": 0.5, "dt_s": 0.02,
                                                        "joints": [1, 3]})
    assert rate == pytest.approx(0.4 / 0.02)


def test_verdict_rules():
    assert verdict([2.0, 1.0], {"kind": "greater_first"})
    assert not verdict([2.0, 1.0], {"kind": "greater_first", "min_first": 3})
    assert verdict([1.0, 2.0, 3.0], {"kind": "less_first"})
    assert verdict([0.39, 0.78, 0.94], {"kind": "increasing"})
    assert not verdict([0.78, 0.39, 0.94], {"kind": "increasing"})
    assert verdict([5.0, 4.0], {"kind": "all_above", "value": 1.0})
    assert not verdict([0.5], {"kind": "all_below", "value": 0.5})
    assert verdict([8.0], {"kind": "all_equal", "value": 8})


# --------------------------------------------------------------------------------------
# reference tables
# --------------------------------------------------------------------------------------
def test_every_reference_table_loads_with_provenance():
    for name, spec in REFERENCE_FILES.items():
        df = load_reference(name, REF)
        assert len(df) > 0
        assert list(df.columns) == list(spec.columns)


def test_reference_values_appear_in_their_quotes():
    g = load_reference("gamma.csv", REF)
    raw = {r["id"]: r["gamma"] for r in csv.DictReader(open(REF / "gamma.csv"))}
    for _, r in g.iterrows():
        assert raw[r["id"]] in r["quote"], r["id"]
    dr = load_reference("disturbance_ratio.csv", REF)
    for _, r in dr.iterrows():
        assert f"{r['ratio'] * 100:g}%" in r["quote"]
    for _, r in load_reference("table4_energy.csv", REF).iterrows():
        assert f"{r['energy_Nms']:.2f}" in r["quote"]
    for _, r in load_reference("positions_at_fault.csv", REF).iterrows():
        assert f"{r['q_deg']:g}°" in r["quote"] and f"t = {r['t_s']:g}" in r["quote"]


def test_reference_numbers_match_the_paper_text_when_available():
    """Each transcribed number is on the cited line of the extracted paper (if present)."""
    t1 = load_reference("table1_parameters.csv", REF)
    params = model.load_parameters(ROOT / "data" / "uarm2_parameters.csv")
    assert np.allclose(t1["m_kg"], params.m) and np.allclose(t1["I_kgm2"], params.I)
    assert np.allclose(t1["F_kgm2_per_s"], params.F) and np.allclose(t1["lc_m"], params.lc)
    t3 = load_reference("table3_linearization.csv", REF)
    assert sorted(map(tuple, t3[["q1_deg", "q2_deg", "q3_deg"]].to_numpy())) == sorted(
        (a, b, c) for a in (5, 15) for b in (5, 15) for c in (5, 15))
    if not PAPER.is_file():  # the checks above still ran
        return
    lines = PAPER.read_text(encoding="utf-8").splitlines()
    for name in ("gamma.csv", "table2_gamma.csv", "table4_energy.csv",
                 "disturbance_ratio.csv", "positions_at_fault.csv"):
        with open(REF / name, newline="", encoding="utf-8") as fh:
            for row in csv.DictReader(fh):
                value = row.get("gamma") or row.get("energy_Nms") or row.get("q_deg") or ""
                if name == "disturbance_ratio.csv":
                    value = f"{float(row['ratio']) * 100:g}%"
                assert value in lines[int(row["text_line"]) - 1], (name, row)
    for _, r in load_reference("claims.csv", REF).iterrows():
        line = lines[int(r["text_line"]) - 1]
        words = re.findall(r"[a-z]{5,}", r["quote"].lower())
        hits = sum(w in line.lower() for w in words)
        assert hits >= 0.7 * len(words), (r["id"], hits, len(words))


@pytest.mark.parametrize("mutate, message", [
    (lambda p: p.unlink(), "reference table missing"),
    (lambda p: p.write_text("controller,energy_Nms\nmarkovian,0.39\n"), "missing columns"),
    (lambda p: p.write_text(p.read_text().replace("0.39", "zero point four")),
     "is not a number"),
    (lambda p: p.write_text(p.read_text().replace("quasi_lpv", "game_theory")),
     "duplicated key"),
    (lambda p: p.write_text(p.read_text().replace("markovian", "markov")), "expected one of"),
    (lambda p: p.write_text(p.read_text().splitlines()[0] + "\n"), "no rows"),
])
def test_malformed_reference_table_raises_naming_file(tmp_path, mutate, message):
    shutil.copytree(REF, tmp_path / "ref")
    path = tmp_path / "ref" / "table4_energy.csv"
    mutate(path)
    with pytest.raises(ValueError, match=message) as exc:
        load_reference("table4_energy.csv", tmp_path / "ref")
    assert "table4_energy.csv" in str(exc.value)


def test_malformed_claims_raise(tmp_path):
    shutil.copytree(REF, tmp_path / "ref")
    path = tmp_path / "ref" / "claims.csv"
    text = path.read_text()
    path.write_text(text.replace("settling_time", "vibes", 1))
    with pytest.raises(ValueError, match="claims.csv.*not implemented"):
        load_reference("claims.csv", tmp_path / "ref")
    path.write_text(text.replace('{""t0"": 2.0, ""band_deg""', '{""t0"" 2.0, ""band_deg""', 1))
    with pytest.raises(ValueError, match="claims.csv.*not valid JSON"):
        load_reference("claims.csv", tmp_path / "ref")
    path.write_text(text.replace("A-CMP-3", "CMP3", 1))
    with pytest.raises(ValueError, match="claims.csv.*malformed"):
        load_reference("claims.csv", tmp_path / "ref")


def test_errata_table_is_complete():
    e = compare.load_errata(ROOT / "data" / "errata.csv")
    locs = " ".join(e["location"])
    for needle in ("M12", "C13", "C12", "C31", "eq. (13)", "Section VII"):
        assert needle in locs
    assert all(e[c].str.len().gt(0).all() for c in compare.ERRATA_COLUMNS)


# --------------------------------------------------------------------------------------
# errata evidence: the printed Appendix against the Lagrangian (skew-symmetry)
# --------------------------------------------------------------------------------------
def _mdot(q, dq, printed=False, h=1e-6):
    f = model.printed_inertia if printed else model.inertia
    return (f(q + h * dq) - f(q - h * dq)) / (2 * h)


def _skew_defect(q, dq, C, printed=False):
    N = _mdot(q, dq, printed) - 2 * C
    return float(np.abs(N + N.T).max())


def _printed_c(q, dq):
    """C of the Appendix as printed (C12 without the duplicated line; theta3 -> q3)."""
    C = model.coriolis(q, dq)
    p = model.nominal_parameters()
    c = p.m[2] * p.L[1] * p.lc[2] * math.sin(q[2])
    C[2, 0] += c * (dq[2] - dq[1])  # printed C31 multiplies by dq3
    return C


def test_errata_m12_breaks_skew_symmetry():
    rng = np.random.default_rng(1)
    q, dq = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
    assert _skew_defect(q, dq, model.coriolis(q, dq)) < 1e-8
    assert _skew_defect(q, dq, model.coriolis(q, dq), printed=True) > 1e-4


def test_errata_c31_printed_breaks_skew_symmetry():
    rng = np.random.default_rng(2)
    q, dq = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
    assert _skew_defect(q, dq, _printed_c(q, dq)) > 1e-4


def test_errata_c12_without_duplicate_matches():
    rng = np.random.default_rng(3)
    q, dq = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
    p = model.nominal_parameters()
    m2, m3, l1, l2, c2, c3 = p.m[1], p.m[2], p.L[0], p.L[1], p.lc[1], p.lc[2]
    s2, s3, s23 = math.sin(q[1]), math.sin(q[2]), math.sin(q[1] + q[2])
    first = (m2 * l1 * c2 * s2 + m3 * l1 * l2 * s2 + m3 * l1 * c3 * s23) * (dq[0] + dq[1])
    dup = (m3 * l1 * c3 * s23) * (dq[0] + dq[1])
    last = (m3 * l1 * c3 * s23 + m3 * l2 * c3 * s3) * dq[2]
    C12 = model.coriolis(q, dq)[0, 1]
    assert C12 == pytest.approx(-(first + last), rel=1e-12)
    assert abs(C12 + first + dup + last) > 1e-6


# --------------------------------------------------------------------------------------
# assumptions register
# --------------------------------------------------------------------------------------
def test_cited_assumption_ids_exist_in_the_register():
    """Every id cited by explanations.csv / claims.csv is defined once its topic exists.

    Tolerant while the register is being written: an id whose topic has no entry yet is
    *pending*; it becomes an error as soon as the topic has entries or the merged
    docs/assumptions.md exists.
    """
    texts, merged = [], (ROOT / "docs" / "assumptions.md").is_file()
    if merged:
        texts.append((ROOT / "docs" / "assumptions.md").read_text(encoding="utf-8"))
    for f in sorted((ROOT / "docs" / "assumptions.d").glob("*.md")):
        texts.append(f.read_text(encoding="utf-8"))
    defined = compare.register_entries(texts)
    cited = []
    for _, r in load_reference("explanations.csv", REF).iterrows():
        cited += compare._split_ids(r["assumption_ids"])
    for _, r in load_reference("claims.csv", REF).iterrows():
        cited += compare._split_ids(r["assumptions"])
    assert cited, "the reference tables cite no assumption at all"
    missing, pending = compare.check_assumption_ids(cited, defined, merged)
    assert not missing, f"cited but not defined in docs/assumptions*: {missing}"
    # this helper's own entries (figures.md) must always be there
    assert not [a for a in pending if a.startswith("A-CMP-")]


def test_check_assumption_ids_semantics():
    defined = compare.register_entries(["### A-GT-1: x\n", "## A-CMP-2 - y\n"])
    assert set(defined) == {"A-GT-1", "A-CMP-2"}
    assert compare.check_assumption_ids(["A-GT-*", "A-CMP-2"], defined, False) == ([], [])
    assert compare.check_assumption_ids(["A-MJ-*"], defined, True) == (["A-MJ-*"], [])


# --------------------------------------------------------------------------------------
# the report
# --------------------------------------------------------------------------------------
def _run_cli(tmp_path, paths, **kw):
    out, head = tmp_path / "results" / "comparison.md", tmp_path / "results" / "headline.md"
    argv = ["--params", json.dumps({"reference_dir": str(REF), "rel_tol": 0.1}),
            "--tables", *paths["tables"], "--trajectories", *paths["trajectories"],
            "--gains", *paths["gains"], "--errata", str(ROOT / "data" / "errata.csv"),
            "--assumptions", str(ROOT / "docs" / "assumptions.md"),
            "--out", str(out), "--headline", str(head)]
    if kw.get("reference_files"):  # as the rule calls it: the folder of the listed files
        argv += ["--reference", *(str(REF / n) for n in REFERENCE_FILES)]
    assert compare.cli(argv) == 0
    return out.read_text(), head.read_text()


def _rows(report: str) -> dict:
    """First table line of each id (the 'not reproduced' list repeats some ids)."""
    rows: dict = {}
    for line in report.splitlines():
        if line.startswith("| "):
            rows.setdefault(line.split("|")[1].strip(), line)
    return rows


def test_report_lists_every_reference_number_and_claim(tmp_path):
    paths = write_inputs(tmp_path)
    report, headline = _run_cli(tmp_path, paths)
    for ref in compare.reference_numbers(REF):
        assert f"| {ref.id} |" in report, ref.id
    claims = load_reference("claims.csv", REF)
    for cid in claims["id"]:
        assert f"| {cid} |" in report, cid
    # every claim could be evaluated on the complete synthetic inputs
    assert "not evaluated" not in report.split("## 2. Claims")[1].split("## 3.")[0]
    for e in compare.load_errata(ROOT / "data" / "errata.csv")["id"]:
        assert f"| {e} |" in report
    assert "Fig. 1" in report and "## 4. Not reproduced" in report
    assert "| quantity | paper | reproduced | verdict |" in headline
    assert "T4" not in headline or "energy" in headline


def test_report_verdicts_follow_the_numbers(tmp_path):
    paths = write_inputs(tmp_path, markov_gamma=10.5)
    report, _ = _run_cli(tmp_path, paths, reference_files=True)
    rows = _rows(report)
    assert "| match |" in rows["G-VII-markovian"]          # 5 % off, within 10 %
    assert "| match |" in rows["T1-m_kg-1"]
    assert "| differs |" in rows["G-VI-A-quasi_lpv"]       # 1.0 vs 1.2: 17 %
    # a difference carries its explanation and the register link of its topic
    assert "implementable controller" in rows["G-VI-A-quasi_lpv"]
    assert "A-QLPV-6" in rows["G-VI-A-quasi_lpv"]
    # the synthetic game-theory run lags: it settles later (claim C-VIA-1 supported)
    assert "| supported |" in rows["C-VIA-1"]
    assert "| supported |" in rows["C-VIB-4"]
    assert "| supported |" in rows["C-VIC-1"]
    assert "| supported |" in rows["C-VIIC-5"]


def test_report_handles_missing_inputs(tmp_path):
    paths = write_inputs(tmp_path, with_q_lin=False)
    paths["trajectories"] = [p for p in paths["trajectories"] if "markov" not in p]
    report, _ = _run_cli(tmp_path, paths)
    rows = _rows(report)
    assert "not available" in rows["T3-1"]
    assert "| not evaluated |" in rows["C-VIIC-1"]
    assert "C-VIIC-1" in report.split("## 4. Not reproduced")[1]
