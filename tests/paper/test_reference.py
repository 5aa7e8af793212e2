"""Tests of replicate.paper.reference: the reference tables transcribed from the paper, checked
against their quotes, the paper's extracted text and the data files; the errata table and
the evidence for its entries (skew-symmetry of the Lagrangian)."""

from __future__ import annotations

import csv
import math
import re
import shutil

import numpy as np
import pytest

from replicate.arm import model
from replicate.paper.reference import (
    ERRATA_COLUMNS,
    PROVENANCE,
    REFERENCE_FILES,
    check_reference_folder,
    load_errata,
    load_reference,
    paper_value,
    reference_folder,
    split_ids,
)
from tests.conftest import PAPER, ROOT

REF = ROOT / "data" / "reference"


def _raw(name: str) -> tuple[list[str], list[dict]]:
    with open(REF / name, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        return list(reader.fieldnames or []), list(reader)


# --------------------------------------------------------------------------------------
# the tables
# --------------------------------------------------------------------------------------
def test_every_reference_table_loads_with_provenance():
    assert set(REFERENCE_FILES) == {p.name for p in REF.glob("*.csv")}
    for name, spec in REFERENCE_FILES.items():
        header, raw = _raw(name)
        # the file has exactly the documented columns: none is dropped silently
        assert header == list(spec.columns), name
        df = load_reference(name, REF)
        assert len(df) == len(raw) > 0, name
        if "text_line" in spec.columns:
            assert (df["text_line"] >= 1).all() and (df["text_line"] % 1 == 0).all(), name
        for col in PROVENANCE:
            if col in spec.columns:
                assert all(str(v).strip() for v in df[col]), (name, col)
        for col in spec.numeric:  # numbers as floats, equal to the file's text
            assert [float(r[col]) for r in raw] == list(df[col]), (name, col)


def test_reference_values_appear_in_their_quotes():
    g = load_reference("gamma.csv", REF)
    raw = {r["id"]: r["gamma"] for r in _raw("gamma.csv")[1]}
    for _, r in g.iterrows():
        assert raw[r["id"]] in r["quote"], r["id"]
    dr = load_reference("disturbance_ratio.csv", REF)
    start = {r["id"]: r["start_s"] for r in _raw("disturbance_ratio.csv")[1]}
    for _, r in dr.iterrows():
        assert f"{r['ratio'] * 100:g}%" in r["quote"]
        assert f"t={start[r['id']]} s" in r["quote"], r["id"]
    for _, r in load_reference("table4_energy.csv", REF).iterrows():
        assert f"{r['energy_Nms']:.2f}" in r["quote"]
    for _, r in load_reference("positions_at_fault.csv", REF).iterrows():
        assert f"{r['q_deg']:g}°" in r["quote"] and f"t = {r['t_s']:g}" in r["quote"]
    for _, r in load_reference("table2_gamma.csv", REF).iterrows():
        assert f"{r['gamma']:g}" in r["quote"]


def test_table1_matches_the_parameter_file_and_table3_is_the_grid():
    t1 = load_reference("table1_parameters.csv", REF)
    params = model.load_parameters(ROOT / "data" / "uarm2_parameters.csv")
    assert np.allclose(t1["m_kg"], params.m) and np.allclose(t1["I_kgm2"], params.I)
    assert np.allclose(t1["F_kgm2_per_s"], params.F) and np.allclose(t1["lc_m"], params.lc)
    assert np.allclose(t1["L_m"], params.L)
    t3 = load_reference("table3_linearization.csv", REF)
    assert sorted(map(tuple, t3[["q1_deg", "q2_deg", "q3_deg"]].to_numpy())) == sorted(
        (a, b, c) for a in (5, 15) for b in (5, 15) for c in (5, 15))
    # modes of the same point in the three sets: p, p + 8, p + 16
    assert (t3["point_APA_u"] == t3["point_AAA"] + 8).all()
    assert (t3["point_APA_l"] == t3["point_AAA"] + 16).all()


def test_reference_numbers_are_on_their_line_of_the_paper():
    """Each transcribed number is on the cited line of the extracted paper."""
    if not PAPER.is_file():
        pytest.skip(f"the paper's extracted text was not found at {PAPER}")
    lines = PAPER.read_text(encoding="utf-8").splitlines()
    for name in ("gamma.csv", "table2_gamma.csv", "table4_energy.csv",
                 "disturbance_ratio.csv", "positions_at_fault.csv"):
        for row in _raw(name)[1]:
            value = row.get("gamma") or row.get("energy_Nms") or row.get("q_deg") or ""
            if name == "disturbance_ratio.csv":
                value = f"{float(row['ratio']) * 100:g}%"
            assert value, (name, row)
            assert value in lines[int(row["text_line"]) - 1], (name, row)
    for _, r in load_reference("claims.csv", REF).iterrows():
        line = lines[int(r["text_line"]) - 1]
        words = re.findall(r"[a-z]{5,}", r["quote"].lower())
        hits = sum(w in line.lower() for w in words)
        assert words and hits >= 0.7 * len(words), (r["id"], hits, len(words))


@pytest.mark.parametrize("mutate, message", [
    (lambda p: p.unlink(), "reference table missing"),
    (lambda p: p.write_text("controller,energy_Nms\nmarkovian,0.39\n"), "missing columns"),
    (lambda p: p.write_text(p.read_text().replace("0.39", "zero point four")),
     "is not a number"),
    (lambda p: p.write_text(p.read_text().replace("0.39", "inf")), "is not finite"),
    (lambda p: p.write_text(p.read_text().replace("quasi_lpv", "game_theory")),
     "duplicated key"),
    (lambda p: p.write_text(p.read_text().replace("markovian", "markov")), "expected one of"),
    (lambda p: p.write_text(p.read_text().splitlines()[0] + "\n"), "no rows"),
    (lambda p: p.write_text(p.read_text() + "extra,row\n"), "different number of fields"),
    (lambda p: p.write_text(p.read_text().replace(",812,", ",0,")), "line numbers >= 1"),
])
def test_malformed_reference_table_raises_naming_file(tmp_path, mutate, message):
    shutil.copytree(REF, tmp_path / "ref")
    path = tmp_path / "ref" / "table4_energy.csv"
    mutate(path)
    with pytest.raises(ValueError, match=message) as exc:
        load_reference("table4_energy.csv", tmp_path / "ref")
    assert str(path) in str(exc.value)


def test_malformed_claims_table_raises(tmp_path):
    shutil.copytree(REF, tmp_path / "ref")
    path = tmp_path / "ref" / "claims.csv"
    text = path.read_text()
    path.write_text(text.replace('{""t0"": 2.0, ""band_deg""', '{""t0"" 2.0, ""band_deg""', 1))
    with pytest.raises(ValueError, match="claims.csv.*not valid JSON"):
        load_reference("claims.csv", tmp_path / "ref")
    path.write_text(text.replace("A-CMP-3", "CMP3", 1))
    with pytest.raises(ValueError, match="claims.csv.*'CMP3' is malformed"):
        load_reference("claims.csv", tmp_path / "ref")


def test_unknown_reference_table_is_refused():
    with pytest.raises(ValueError, match="unknown; expected one of"):
        load_reference("table5.csv", REF)


def test_check_reference_folder(tmp_path):
    check_reference_folder(REF)
    with pytest.raises(ValueError, match="not a folder"):
        check_reference_folder(tmp_path / "nowhere")
    shutil.copytree(REF, tmp_path / "ref")
    (tmp_path / "ref" / "gamma.csv").unlink()
    with pytest.raises(ValueError, match="gamma.csv: reference table missing"):
        check_reference_folder(tmp_path / "ref")


def test_reference_folder_is_the_one_folder_of_the_files(tmp_path):
    files = [REF / n for n in REFERENCE_FILES]
    assert reference_folder(files) == REF
    with pytest.raises(ValueError, match="in one folder"):
        reference_folder([*files, tmp_path / "gamma.csv"])
    with pytest.raises(ValueError, match="in one folder"):
        reference_folder([])


def test_paper_value_selects_one_row():
    raw = {r["experiment"]: float(r["ratio"]) for r in _raw("disturbance_ratio.csv")[1]}
    for exp, ratio in raw.items():
        assert paper_value("disturbance_ratio.csv", REF, "ratio", experiment=exp) == ratio
    assert paper_value("table4_energy.csv", REF, "energy_Nms", controller="markovian") == 0.39
    with pytest.raises(ValueError, match="0 rows"):
        paper_value("disturbance_ratio.csv", REF, "ratio", experiment="nowhere")
    with pytest.raises(ValueError, match="2 rows"):  # both controllers have an APA_u row
        paper_value("table2_gamma.csv", REF, "gamma", phase="APA_u")


def test_split_ids():
    assert split_ids("A-GT-1; A-CMP-2,A-QLPV-*") == ["A-GT-1", "A-CMP-2", "A-QLPV-*"]
    assert split_ids("") == [] and split_ids(" ; ") == []


# --------------------------------------------------------------------------------------
# errata
# --------------------------------------------------------------------------------------
def test_errata_table_is_complete():
    e = load_errata(ROOT / "data" / "errata.csv")
    locs = " ".join(e["location"])
    for needle in ("M12", "C13", "C12", "C31", "eq. (13)", "Section VII"):
        assert needle in locs
    assert all(e[c].str.len().gt(0).all() for c in ERRATA_COLUMNS)


def test_malformed_errata_raise(tmp_path):
    with pytest.raises(ValueError, match="errata table missing"):
        load_errata(tmp_path / "errata.csv")
    text = (ROOT / "data" / "errata.csv").read_text(encoding="utf-8")
    first = next(csv.DictReader(text.splitlines()))["id"]
    second = next(r for r in csv.DictReader(text.splitlines()) if r["id"] != first)["id"]
    path = tmp_path / "errata.csv"
    path.write_text(text.replace(f"\n{second},", f"\n{first},", 1), encoding="utf-8")
    with pytest.raises(ValueError, match="unique, non-empty id") as exc:
        load_errata(path)
    assert str(path) in str(exc.value)


# errata evidence: the printed Appendix against the Lagrangian (skew-symmetry)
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
