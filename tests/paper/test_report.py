"""Tests of replicate.paper.report and of the ``compare`` command on synthetic inputs.

The inputs of the compare rule are written under a tmp dir from synthetic runs
(:func:`tests.paper.test_metrics.synthetic_run`) whose energies, gammas and disturbance ratios
are known analytically; the expected verdicts follow from those numbers and the paper's
(read from the reference CSV files directly).
"""

from __future__ import annotations

import csv
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from replicate import cli
from replicate.arm.fault_transition import transition_from_blocks
from replicate.core import io
from replicate.paper import tables as tb
from replicate.paper.claims import Context, evaluate_claims, load_claims
from replicate.paper.reference import REFERENCE_FILES, load_errata, load_reference
from replicate.paper.register import register_entries, register_texts
from replicate.paper.report import (
    NOT_REPRODUCED,
    build_report,
    compare_numbers,
    load_context,
    reference_numbers,
)
from tests.conftest import ROOT
from tests.paper.test_metrics import peak_of_decaying_sine, quintic, synthetic_run

COMPARE_PARAMS = {"rel_tol": 0.1, "energy_method": "left", "claim_params": {}}

REF = ROOT / "data" / "reference"
ERRATA = ROOT / "data" / "errata.csv"
ASSUMPTIONS = ROOT / "docs" / "assumptions.md"
REL_TOL = 0.1

# synthetic gamma of each gains file: (controller, phase) -> gamma
GAMMA = {**{("quasi_lpv", p): g for p, g in (("AAA", 1.0), ("APA_u", 1.3), ("APA_l", 1.7))},
         **{("game_theory", p): 1.9 for p in ("AAA", "APA_u", "APA_l")}}
# synthetic disturbances: experiment -> (start, amplitudes); torque 0.2 N m at the start
DIST = {"fully_actuated": (2.0, (3, -2, 2)), "underactuated": (0.3, (0.5, 0, -0.05))}
TAU_AT_START = 0.2
# Table IV runs: controller -> (torque level, run length, brake seconds)
ENERGY_RUNS = {"game_theory": (0.35, 10.0, 1.0), "quasi_lpv": (0.3, 10.0, 1.0),
               "markovian": (0.05, 10.0, 0.0)}


def markov_mode(t, ph):
    return np.where(ph == "AAA", 1 + (t > 2.0) * 7,
                    np.where(ph == "APA_u", 16, 24)).astype(float)


def write_inputs(tmp: Path, *, markov_gamma=10.0, with_q_lin=True) -> dict:
    """All inputs of the compare rule, synthetic, under ``tmp``; returns the path lists."""
    brakes = (("AAA", 0.0), ("brake", 2.5), ("APA_u", 3.5), ("APA_l", 5.0))
    runs = {
        ("fully_actuated", "quasi_lpv"): synthetic_run(
            t_end=6.0, qf_deg=(-20, 30, -30), dist=DIST["fully_actuated"], tau_osc=0.05),
        ("fully_actuated", "game_theory"): synthetic_run(
            # tracking error 10 exp(-t) deg: outside 0.5 deg until 3.0 s (claim C-VIA-1)
            t_end=6.0, qf_deg=(-20, 30, -30), dist=DIST["fully_actuated"], lag_deg=10.0),
        ("underactuated", "quasi_lpv"): synthetic_run(
            t_end=8.0, phases=(("APA_u", 0.0), ("APA_l", 1.5)), dist=DIST["underactuated"]),
        ("underactuated", "game_theory"): synthetic_run(
            t_end=8.0, phases=(("APA_u", 0.0), ("APA_l", 1.5)), dist=DIST["underactuated"],
            osc_deg=1.0, osc_window=(0.3, 1.5)),
        ("fault_no_brakes", "quasi_lpv"): synthetic_run(
            phases=(("AAA", 0.0), ("APA_u", 2.5)), final_offset_deg=5.0),
        ("fault_no_brakes", "game_theory"): synthetic_run(
            phases=(("AAA", 0.0), ("APA_u", 2.5)), final_offset_deg=-4.0),
        ("fault_brakes", "quasi_lpv"): synthetic_run(
            phases=brakes, brake_osc=30.0, tau_level=ENERGY_RUNS["quasi_lpv"][0]),
        ("fault_brakes", "game_theory"): synthetic_run(
            phases=brakes, brake_osc=30.0, tau_level=ENERGY_RUNS["game_theory"][0]),
        ("markov_fault", "markovian"): synthetic_run(
            Ts=0.02, phases=(("AAA", 0.0), ("APA_u", 4.0), ("APA_l", 6.0)),
            tau_level=ENERGY_RUNS["markovian"][0], mode=markov_mode),
    }
    traj = []
    for (e, c), df in runs.items():
        p = tmp / "results" / "trajectories" / e / f"{c}.parquet"
        io.write_trajectory(p, df, metadata={"experiment": e, "controller": c})
        traj.append(str(p))
    gains = []
    for (c, ph), g in GAMMA.items():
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
        entries["dq_lin"] = np.zeros((24, 3))
    markov = tmp / "results" / "gains" / "markov" / "uarm2.parquet"
    io.write_gains(markov, entries)
    gains.append(str(markov))
    out = tmp / "results" / "tables"
    tb.write_table(tb.table1(ROOT / "data" / "uarm2_parameters.csv"), out / "table1.csv",
                   out / "table1.md", "Table I")
    t2, _ = tb.table2(gains[:6], REF)
    tb.write_table(t2, out / "table2.csv", out / "table2.md", "Table II")
    numbers = (1, 2, 4)
    if with_q_lin:  # Table III needs the linearization points of the Markov gains
        tb.write_table(tb.table3(markov), out / "table3.csv", out / "table3.md", "III")
        numbers = (1, 2, 3, 4)
    t4, _ = tb.table4([t for t in traj if "fault_brakes" in t or "markov" in t], REF)
    tb.write_table(t4, out / "table4.csv", out / "table4.md", "Table IV")
    tables = [str(out / f"table{n}.csv") for n in numbers]
    return {"trajectories": traj, "gains": gains, "tables": tables}


def _argv(tmp_path, paths, params: dict, reference=None) -> list[str]:
    out, head = tmp_path / "results" / "comparison.md", tmp_path / "results" / "headline.md"
    reference = reference or [str(REF / n) for n in REFERENCE_FILES]
    return ["compare", "--params", json.dumps(params), "--reference", *reference,
            "--tables", *paths["tables"], "--trajectories", *paths["trajectories"],
            "--gains", *paths["gains"], "--errata", str(ERRATA),
            "--assumptions", str(ASSUMPTIONS), "--out", str(out), "--headline", str(head)]


def _run_cli(tmp_path, paths, params=None):
    """Run ``python -m replicate compare`` as the rule does; return (report, headline)."""
    params = params or {"reference_dir": "data/reference", "rel_tol": REL_TOL,
                        "energy_method": "left", "claim_params": {}}
    assert cli.main(_argv(tmp_path, paths, params)) == 0
    results = tmp_path / "results"
    return (results / "comparison.md").read_text(), (results / "headline.md").read_text()


def _rows(report: str) -> dict:
    """First table line of each id (the 'not reproduced' list repeats some ids)."""
    rows: dict = {}
    for line in report.splitlines():
        if line.startswith("| "):
            rows.setdefault(line.split("|")[1].strip(), line)
    return rows


def _cells(line: str) -> list[str]:
    return [c.strip() for c in re.split(r"(?<!\\)\|", line.strip()[1:-1])]


def _raw(name: str) -> list[dict]:
    with open(REF / name, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _verdict(rep: float, paper: float) -> str:
    return "match" if abs(rep - paper) / abs(paper) <= REL_TOL else "differs"


# --------------------------------------------------------------------------------------
# reference numbers and their reproduction
# --------------------------------------------------------------------------------------
def test_reference_numbers_cover_every_row_of_the_tables():
    refs = reference_numbers(REF)
    ids = [r.id for r in refs]
    assert len(ids) == len(set(ids))
    n_t1 = len(_raw("table1_parameters.csv")) * 5  # m, I, L, lc, F per link
    expected = {"T1": n_t1, "G": len(_raw("gamma.csv")), "T2": len(_raw("table2_gamma.csv")),
                "T3": len(_raw("table3_linearization.csv")),
                "T4": len(_raw("table4_energy.csv")), "DR": len(_raw("disturbance_ratio.csv")),
                "QF": len(_raw("positions_at_fault.csv"))}
    assert {k: sum(r.kind == k for r in refs) for k in expected} == expected
    assert [r.id for r in refs if r.kind == "G"] == [r["id"] for r in _raw("gamma.csv")]
    t4 = {r.key["controller"]: r.paper for r in refs if r.kind == "T4"}
    assert t4 == {r["controller"]: float(r["energy_Nms"]) for r in _raw("table4_energy.csv")}
    for r in refs:
        assert re.search(r"\(text line \d+\)$", r.source), r


def test_load_context_keys_and_table_names(tmp_path):
    paths = write_inputs(tmp_path)
    ctx = load_context(paths["tables"], paths["trajectories"], paths["gains"])
    assert sorted(ctx.tables) == ["table1", "table2", "table3", "table4"]
    assert "markov_fault/markovian" in ctx.trajectories and len(ctx.trajectories) == 9
    assert "markov/uarm2" in ctx.gains and "quasi_lpv/APA_u" in ctx.gains
    assert ctx.gains["quasi_lpv/APA_u"][0]["gamma"] == pytest.approx(1.3)
    with pytest.raises(ValueError, match="tableN.csv"):
        load_context([str(tmp_path / "results" / "tables" / "table1.md")], [], [])


def test_compare_numbers_verdicts_and_tolerance(tmp_path):
    paths = write_inputs(tmp_path)
    ctx = load_context(paths["tables"], paths["trajectories"], paths["gains"])
    refs = {r.id: r for r in reference_numbers(REF)}
    row = compare_numbers([refs["G-VI-A-quasi_lpv"]], ctx, rel_tol=0.1)[0]
    assert row.reproduced == pytest.approx(1.0)
    assert row.rel_diff == pytest.approx(0.2 / 1.2) and row.verdict == "differs"
    assert compare_numbers([refs["G-VI-A-quasi_lpv"]], ctx, rel_tol=0.2)[0].verdict == "match"
    # Table IV: 3 joints x 0.3 N m x 9 s of torque (the brakes hold for 1 s)
    t4 = compare_numbers([refs["T4-quasi_lpv"]], ctx, rel_tol=0.1)[0]
    assert t4.reproduced == pytest.approx(8.1, rel=1e-9) and t4.verdict == "differs"
    # positions at the fault: the largest joint difference from 15 deg over 15 deg
    qf = {r.label: r for r in compare_numbers([refs["QF-VI-C"]], ctx, rel_tol=0.1)}
    assert sorted(qf) == ["fault_brakes/game_theory", "fault_brakes/quasi_lpv",
                          "fault_no_brakes/game_theory", "fault_no_brakes/quasi_lpv"]
    q = 20 * quintic(2.5, 4.0) + 5.0 * quintic(2.5, 10.0)  # fault_no_brakes/quasi_lpv
    assert qf["fault_no_brakes/quasi_lpv"].reproduced == pytest.approx((q, q, q), abs=1e-9)
    assert qf["fault_no_brakes/quasi_lpv"].rel_diff == pytest.approx(abs(q - 15) / 15)
    # nothing reproduced: not available, with the reason
    empty = compare_numbers([refs["T4-markovian"], refs["DR-VI-A"]], Context(), rel_tol=0.1)
    assert [r.verdict for r in empty] == ["not available"] * 2
    assert "table4.csv not given" in empty[0].note and "no trajectory" in empty[1].note


# --------------------------------------------------------------------------------------
# the report, through the command as the workflow runs it
# --------------------------------------------------------------------------------------
def test_report_lists_every_reference_number_and_claim(tmp_path, config):
    paths = write_inputs(tmp_path)
    report, _ = _run_cli(tmp_path, paths, config["compare"])
    for ref in reference_numbers(REF):
        assert f"| {ref.id} |" in report, ref.id
    claims = load_claims(REF)
    for cid in claims["id"]:
        assert f"| {cid} |" in report, cid
    # every claim could be evaluated on the complete synthetic inputs
    assert "not evaluated" not in report.split("## 2. Claims")[1].split("## 3.")[0]
    for e in load_errata(ERRATA)["id"]:
        assert f"| {e} |" in report
    not_reproduced = report.split("## 4. Not reproduced")[1].split("## 5.")[0]
    for item, _ in NOT_REPRODUCED:
        assert f"| {item} |" in not_reproduced
    assert "## 5. Assumptions cited" in report


def test_headline_rows_are_the_gamma_energy_and_ratio_rows(tmp_path):
    """The headline holds exactly the G, T4 and DR rows, in that order, with their paper
    and reproduced values and verdicts, then the claims summary."""
    paths = write_inputs(tmp_path)
    _, headline = _run_cli(tmp_path, paths)
    lines = headline.rstrip("\n").split("\n")
    assert lines[:2] == ["| quantity | paper | reproduced | verdict |", "|---|---|---|---|"]
    rows = [_cells(line) for line in lines[2:]]
    expected = []  # (words in the quantity, paper, reproduced, verdict)
    for r in _raw("gamma.csv"):
        ph = r["phase"]
        rep = 10.0 if r["controller"] == "markovian" else GAMMA[(r["controller"], ph)]
        expected.append(([f"gamma {r['controller']} {ph}", r["experiment"]],
                         float(r["gamma"]), rep))
    for r in _raw("table4_energy.csv"):
        level, t_end, brake = ENERGY_RUNS[r["controller"]]
        expected.append(([f"energy {r['controller']}", f"Fig. {r['figure']}"],
                         float(r["energy_Nms"]), 3 * level * (t_end - brake)))
    for r in _raw("disturbance_ratio.csv"):
        start, amp = DIST[r["experiment"]]
        ratio = max(map(abs, amp)) * peak_of_decaying_sine(start) / TAU_AT_START
        for c in ("game_theory", "quasi_lpv"):  # the runs of the experiment, sorted
            expected.append(([r["experiment"], f"[{r['experiment']}/{c}]"],
                             float(r["ratio"]), ratio))
    assert len(rows) == len(expected) + 1
    for cells, (words, paper, rep) in zip(rows, expected, strict=False):
        quantity, paper_cell, rep_cell, verdict = cells
        assert all(w in quantity for w in words), (quantity, words)
        assert float(paper_cell) == pytest.approx(paper, rel=1e-3), quantity
        assert float(rep_cell) == pytest.approx(rep, rel=5e-3), quantity
        assert verdict == _verdict(rep, paper), quantity
    # the verdicts are not all the same: both outcomes occur in the headline
    assert {c[3] for c in rows[:-1]} == {"match", "differs"}
    n_claims = len(_raw("claims.csv"))
    assert rows[-1][:2] == ["claims of Sections VI-VII", str(n_claims)]
    assert rows[-1][2].endswith("0 not evaluated") and rows[-1][3] == "-"


def test_report_verdicts_follow_the_numbers(tmp_path):
    paths = write_inputs(tmp_path, markov_gamma=10.5)
    report, _ = _run_cli(tmp_path, paths)
    rows = _rows(report)
    assert "| match |" in rows["G-VII-markovian"]          # 5 % off, within 10 %
    assert "| match |" in rows["T1-m_kg-1"]
    assert "| differs |" in rows["G-VI-A-quasi_lpv"]       # 1.0 vs 1.2: 17 %
    # a difference carries its explanation and the register link of its topic
    assert "sampled-data rule" in rows["G-VI-A-quasi_lpv"]
    assert "A-QLPV-6" in rows["G-VI-A-quasi_lpv"]
    # a match carries its derivation too (game theory: gamma is a design input), and a
    # match without an explanation row carries none
    assert "| match |" in rows["G-VI-A-game_theory"]
    assert "gamma is an input" in rows["G-VI-A-game_theory"] and "A-GT-1" in rows[
        "G-VI-A-game_theory"]
    assert "A-" not in rows["T1-m_kg-1"].split("| match |")[1]
    # the synthetic game-theory run lags: its tracking error settles later (C-VIA-1 supported)
    assert "| supported |" in rows["C-VIA-1"]
    assert "| supported |" in rows["C-VIB-4"]
    assert "| supported |" in rows["C-VIC-1"]
    assert "| supported |" in rows["C-VIIC-5"]
    # the markovian run ends at the set point and spends the least energy
    assert "| supported |" in rows["C-VIIC-1"]
    assert "| supported |" in rows["C-VIIC-4"]


def test_report_handles_missing_inputs(tmp_path):
    paths = write_inputs(tmp_path, with_q_lin=False)
    paths["trajectories"] = [p for p in paths["trajectories"] if "markov" not in p]
    report, _ = _run_cli(tmp_path, paths)
    rows = _rows(report)
    assert "| not available |" in rows["T3-1"]
    assert "table3.csv not given" in rows["T3-1"]
    assert "| not evaluated |" in rows["C-VIIC-1"]
    assert "C-VIIC-1" in report.split("## 4. Not reproduced")[1]
    assert "QF-VII-C" in report.split("## 4. Not reproduced")[1]


def test_library_functions_build_the_report_of_the_command(tmp_path):
    paths = write_inputs(tmp_path)
    report, headline = _run_cli(tmp_path, paths)
    ctx = load_context(paths["tables"], paths["trajectories"], paths["gains"])
    rows = compare_numbers(reference_numbers(REF), ctx, REL_TOL)
    claims = evaluate_claims(load_claims(REF), ctx)
    texts, merged = register_texts([str(ASSUMPTIONS)])
    sources = {k: " ".join(paths[k]) for k in ("tables", "trajectories", "gains")}
    mine = build_report(rows, claims, load_errata(ERRATA),
                        load_reference("explanations.csv", REF), register_entries(texts),
                        merged, REL_TOL, sources)
    assert mine == (report, headline)
    n = {v: sum(r.verdict == v for r in rows) for v in ("match", "differs", "not available")}
    assert (f"**Summary:** {n['match']} numbers match, {n['differs']} differ, "
            f"{n['not available']} not available;") in report


def test_compare_command_errors(tmp_path, capsys):
    paths = write_inputs(tmp_path)
    # the reference tables must be in one folder
    elsewhere = tmp_path / "other" / "gamma.csv"
    elsewhere.parent.mkdir()
    elsewhere.write_text((REF / "gamma.csv").read_text())
    refs = [str(REF / n) for n in REFERENCE_FILES if n != "gamma.csv"] + [str(elsewhere)]
    assert cli.main(_argv(tmp_path, paths, COMPARE_PARAMS, reference=refs)) == 1
    assert "one folder" in capsys.readouterr().err
    # rel_tol must be in (0, 1)
    assert cli.main(_argv(tmp_path, paths, {"rel_tol": 1.5, "energy_method": "left",
                                                "claim_params": {}})) == 1
    assert "compare.rel_tol = 1.5" in capsys.readouterr().err
    # an explanation of a number that does not exist
    ref = tmp_path / "ref"
    ref.mkdir()
    for n in REFERENCE_FILES:
        (ref / n).write_text((REF / n).read_text(encoding="utf-8"), encoding="utf-8")
    with open(ref / "explanations.csv", "a", encoding="utf-8") as fh:
        fh.write("G-IX-nothing,no such number,A-CMP-1\n")
    assert cli.main(_argv(tmp_path, paths, COMPARE_PARAMS,
                          reference=[str(ref / n) for n in REFERENCE_FILES])) == 1
    err = capsys.readouterr().err
    assert "explanations.csv: ref_id 'G-IX-nothing' matches no reference number" in err
    assert not (tmp_path / "results" / "comparison.md").exists()
