"""Tests of replicate.paper.tables: Tables I-IV from synthetic gains and trajectories."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from replicate.cli import main as cli_main
from replicate.core import io
from replicate.core.markdown import markdown_table
from replicate.paper import tables

ROOT = Path(__file__).resolve().parents[2]
REF = ROOT / "data" / "reference"


def constant_run(path: Path, tau, t_end=10.0, Ts=0.005, phase="AAA"):
    t = np.arange(0.0, t_end + Ts / 2, Ts)
    cols = {"t": t}
    for key in ("q", "dq", "qd", "dqd", "taud"):
        for j in (1, 2, 3):
            cols[f"{key}{j}"] = np.zeros(t.size)
    for j in (1, 2, 3):
        cols[f"tau{j}"] = np.full(t.size, float(tau[j - 1]))
    df = pd.DataFrame(cols)
    df["phase"] = pd.Series([phase] * t.size, dtype="string")
    io.write_trajectory(path, df)
    return t


def write_gt_lpv_gains(root: Path, with_infimum=True):
    paths = []
    for c, gam in (("quasi_lpv", (1.05, 1.3, 1.75)), ("game_theory", (1.9, 1.9, 1.9))):
        for ph, g in zip(("AAA", "APA_u", "APA_l"), gam, strict=True):
            p = root / "gains" / c / f"{ph}.parquet"
            entries = {"K": np.eye(3), "gamma": g}
            if with_infimum and c == "game_theory":
                entries["gamma_infimum"] = math.sqrt(3.5)
            io.write_gains(p, entries)
            paths.append(p)
    return paths


def test_markdown_table_renders_and_escapes():
    md = markdown_table(["name", "x"], [["a|b", 1.23456], ["c", float("nan")]], {"x": ".3f"})
    lines = md.splitlines()
    assert lines[0] == "| name | x |"
    assert lines[1] == "|---|---:|"
    assert lines[2] == "| a\\|b | 1.235 |"
    assert lines[3] == "| c | n/a |"


def test_table1_from_parameters(tmp_path):
    df = tables.table1(ROOT / "data" / "uarm2_parameters.csv")
    assert list(df.columns) == ["link", "m_kg", "I_kgm2", "L_m", "lc_m", "F_kgm2_per_s"]
    assert df["m_kg"].tolist() == [0.85, 0.85, 0.625]
    assert df["F_kgm2_per_s"].tolist() == [0.28, 0.18, 0.10]
    csv, md = tmp_path / "t1.csv", tmp_path / "t1.md"
    assert cli_main(["table1", "--parameters", str(ROOT / "data" / "uarm2_parameters.csv"),
                     "--csv", str(csv), "--md", str(md)]) == 0
    assert pd.read_csv(csv).equals(df)
    assert "| link | m_kg |" in md.read_text()


def test_table2_columns_and_values(tmp_path):
    paths = write_gt_lpv_gains(tmp_path)
    df, md = tables.table2(paths, REF)
    assert list(df.columns) == ["controller", "phase", "gamma", "paper_gamma"]
    assert len(df) == 6
    row = df[(df.controller == "quasi_lpv") & (df.phase == "APA_u")].iloc[0]
    assert row.gamma == 1.3 and row.paper_gamma == 1.35
    aaa = df[(df.controller == "quasi_lpv") & (df.phase == "AAA")].iloc[0]
    assert aaa.paper_gamma == 1.2                      # Section VI-A text
    assert set(df.phase) == {"AAA", "APA_u", "APA_l"}
    assert "gamma_infimum" in md.columns
    gt = md[md.controller == "game_theory"]["gamma_infimum"]
    assert np.allclose(gt, math.sqrt(3.5))
    csv, mdp = tmp_path / "t2.csv", tmp_path / "t2.md"
    assert cli_main(["tables", "--table", "2", "--inputs", *map(str, paths), "--reference",
                     str(REF / "table2_gamma.csv"), str(REF / "gamma.csv"), "--csv", str(csv),
                     "--md", str(mdp)]) == 0
    written = pd.read_csv(csv)
    assert list(written.columns) == ["controller", "phase", "gamma", "paper_gamma"]
    pd.testing.assert_frame_equal(written, df)
    assert "gamma_infimum" in mdp.read_text()


def test_table2_rejects_bad_inputs(tmp_path):
    paths = write_gt_lpv_gains(tmp_path, with_infimum=False)
    _, md = tables.table2(paths, REF)
    assert "gamma_infimum" not in md.columns
    with pytest.raises(ValueError, match="missing for"):
        tables.table2(paths[:5], REF)
    io.write_gains(paths[0], {"K": np.eye(3)})
    with pytest.raises(ValueError, match="no 'gamma' entry"):
        tables.table2(paths, REF)
    odd = tmp_path / "gains" / "markov" / "AAA.parquet"
    io.write_gains(odd, {"gamma": 2.0})
    with pytest.raises(ValueError, match="expected results/gains"):
        tables.table2([*paths[1:], odd], REF)


TABLE3_HEADER = ["AAA", "APA_u", "APA_l", "q1_deg", "q2_deg", "q3_deg", "dq1_deg_s",
                 "dq2_deg_s", "dq3_deg_s", "source"]


def test_table3_from_q_lin(tmp_path):
    pts = np.array([[5 + 10 * (i % 2), 5 + 10 * ((i // 2) % 2), 5 + 10 * (i // 4)]
                    for i in range(8)], dtype=float)
    vel = np.arange(24.0).reshape(8, 3) / 10.0  # deg/s, distinct per point and joint
    p = tmp_path / "markov" / "uarm2.parquet"
    # the layout of the Markov synthesis: (24, 1, 3) in rad and rad/s
    q_lin = np.radians(np.vstack([pts] * 3))[:, None, :]
    dq_lin = np.radians(np.vstack([vel] * 3))[:, None, :]
    io.write_gains(p, {"P": np.eye(24), "q_lin": q_lin, "dq_lin": dq_lin})
    df = tables.table3(p)
    assert list(df.columns) == TABLE3_HEADER
    assert df["AAA"].tolist() == list(range(1, 9))
    assert df["APA_u"].tolist() == list(range(9, 17))
    assert df["APA_l"].tolist() == list(range(17, 25))
    assert np.allclose(df[["q1_deg", "q2_deg", "q3_deg"]].to_numpy(), pts)
    assert np.allclose(df[["dq1_deg_s", "dq2_deg_s", "dq3_deg_s"]].to_numpy(), vel)
    assert df["source"].str.startswith("gains").all()
    csv, mdp = tmp_path / "t3.csv", tmp_path / "t3.md"
    assert cli_main(["tables", "--table", "3", "--inputs", str(p), "--csv", str(csv),
                     "--md", str(mdp)]) == 0
    assert list(pd.read_csv(csv).columns) == TABLE3_HEADER
    bad = np.radians(np.vstack([pts] * 3))
    bad[10] += 0.1
    io.write_gains(p, {"q_lin": bad, "dq_lin": dq_lin})
    with pytest.raises(ValueError, match="different linearization points"):
        tables.table3(p)
    io.write_gains(p, {"q_lin": np.vstack([pts] * 3), "dq_lin": dq_lin})  # degrees by mistake
    with pytest.raises(ValueError, match="look like degrees"):
        tables.table3(p)


@pytest.mark.parametrize("absent", ["q_lin", "dq_lin"])
def test_table3_needs_the_linearization_points(tmp_path, capsys, absent):
    """No fallback to the paper's points: gains without q_lin / dq_lin are an error that
    names the file."""
    p = tmp_path / "markov" / "uarm2.parquet"
    entries = {"P": np.eye(24), "q_lin": np.zeros((24, 1, 3)), "dq_lin": np.zeros((24, 1, 3))}
    del entries[absent]
    io.write_gains(p, entries)
    with pytest.raises(ValueError, match=re.escape(f"{p}: the Markov gains hold no '{absent}'")):
        tables.table3(p)
    csv, mdp = tmp_path / "t3.csv", tmp_path / "t3.md"
    assert cli_main(["tables", "--table", "3", "--inputs", str(p), "--csv", str(csv),
                     "--md", str(mdp)]) == 1
    err = capsys.readouterr().err
    assert err.startswith("error: ") and str(p) in err and absent in err
    assert not csv.exists() and not mdp.exists()


def test_table4_energy_of_constant_torque_is_analytic(tmp_path, capsys):
    traj = tmp_path / "trajectories"
    constant_run(traj / "fault_brakes" / "game_theory.parquet", (0.1, -0.2, 0.05))
    constant_run(traj / "fault_brakes" / "quasi_lpv.parquet", (0.3, 0.0, 0.0), t_end=4.0)
    constant_run(traj / "markov_fault" / "markovian.parquet", (0.01, 0.02, -0.03), Ts=0.02)
    paths = [traj / "fault_brakes" / "game_theory.parquet",
             traj / "fault_brakes" / "quasi_lpv.parquet",
             traj / "markov_fault" / "markovian.parquet"]
    df, md = tables.table4(paths, REF)
    assert list(df.columns) == ["controller", "energy_Nms", "paper_energy_Nms"]
    e = dict(zip(df.controller, df.energy_Nms, strict=True))
    assert e["game_theory"] == pytest.approx(0.35 * 10.0, rel=1e-9)
    assert e["quasi_lpv"] == pytest.approx(0.3 * 4.0, rel=1e-9)
    assert e["markovian"] == pytest.approx(0.06 * 10.0, rel=1e-9)
    assert dict(zip(df.controller, df.paper_energy_Nms, strict=True)) == {
        "game_theory": 0.94, "quasi_lpv": 0.78, "markovian": 0.39}
    assert md["figure"].tolist() == ["Fig. 17", "Fig. 15", "Fig. 20"]
    csv, mdp = tmp_path / "t4.csv", tmp_path / "t4.md"
    assert cli_main(["tables", "--table", "4", "--inputs", *map(str, paths), "--reference",
                     str(REF / "table4_energy.csv"), "--params", '{"energy_method": "left"}',
                     "--csv", str(csv), "--md", str(mdp)]) == 0
    capsys.readouterr()
    assert cli_main(["tables", "--table", "4", "--inputs", *map(str, paths), "--reference",
                     str(REF / "table4_energy.csv"), str(tmp_path / "x.csv"), "--params",
                     '{"energy_method": "left"}', "--csv",
                     str(tmp_path / "other.csv"), "--md", str(tmp_path / "other.md")]) == 1
    assert "in one folder" in capsys.readouterr().err
    assert not (tmp_path / "other.csv").exists()
    written = pd.read_csv(csv)
    assert list(written.columns) == ["controller", "energy_Nms", "paper_energy_Nms"]
    pd.testing.assert_frame_equal(written, df)
    assert "left Riemann" in mdp.read_text()
    with pytest.raises(ValueError, match="Table IV uses"):
        tables.table4([traj / "fault_brakes" / "game_theory.parquet",
                       traj / "markov_fault" / "markovian.parquet",
                       tmp_path / "fully_actuated" / "quasi_lpv.parquet"], REF)


def test_tables_report_a_broken_reference_table(tmp_path):
    ref = tmp_path / "ref"
    ref.mkdir()
    for f in REF.iterdir():
        (ref / f.name).write_bytes(f.read_bytes())
    (ref / "table4_energy.csv").write_text("controller,energy\n")
    traj = tmp_path / "fault_brakes" / "game_theory.parquet"
    constant_run(traj, (1, 1, 1), t_end=1.0)
    with pytest.raises(ValueError, match="table4_energy.csv: missing columns"):
        tables.table4([traj], ref)
