"""The experiments of Section VI with the game-theory controller (simulated)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from replicate.arm.model import nominal_parameters
from replicate.arm.partition import PARTITIONS
from replicate.arm.plant import plant_parameters
from replicate.arm.trajectory import Quintic
from replicate.cli import main as cli_main
from replicate.config import load_config
from replicate.controllers import game_theory as gt
from replicate.core import io
from replicate.core.vocabulary import PHASES
from replicate.paper import experiments
from replicate.simulation.simulate import ReferenceSample
from tests.conftest import ROOT

ARM = nominal_parameters()  # Table I: the controllers' model and the base of the plant


@pytest.fixture(scope="module")
def cfg():
    """The validated configuration (schema defaults applied), shared by the module's runs."""
    return load_config(ROOT)


@pytest.fixture(scope="module")
def gt_gains(tmp_path_factory, cfg):
    d = tmp_path_factory.mktemp("gains")
    paths = {}
    for ph in PHASES:
        p = cfg["game_theory"][ph]
        des = gt.design(p["Q1"], p["Q2"], p["Q12"], p["R"], p["gamma"],
                        PARTITIONS[ph].n_controlled)
        paths[ph] = str(d / f"{ph}.parquet")
        io.write_gains(paths[ph], des.gains())
    return paths


@pytest.fixture(scope="module")
def runs(gt_gains, cfg):
    out = {}
    for name in ("fully_actuated", "underactuated", "fault_brakes"):
        out[name] = experiments.run_experiment(name, "game_theory", cfg, gt_gains, ARM)
    return out


def test_fully_actuated_reaches_set_point(runs):
    """VI-A: q(T) = [-20, 30, -30] deg is reached within 0.05 deg at the end of the run."""
    f, meta = runs["fully_actuated"]
    last = f.iloc[-1]
    err = np.degrees([last.q1 + np.radians(20), last.q2 - np.radians(30),
                      last.q3 + np.radians(30)])
    assert np.abs(err).max() < 0.05
    # the disturbance really acted after 2.0 s
    assert np.abs(f.loc[f.t > 2.0, "taud1"]).max() > 0
    assert np.all(f.loc[f.t < 2.0, ["taud1", "taud2", "taud3"]].to_numpy() == 0)


def test_underactuated_phase1_drives_passive_joint_to_set_point(runs):
    """VI-B phase APA_u: the passive joint 2 reaches 20 deg, then APA_l takes over."""
    f, meta = runs["underactuated"]
    phases = [e["phase"] for e in meta["events"]]
    assert phases == ["APA_u", "APA_l"]
    t_switch = meta["events"][1]["t"]
    assert 1.0 <= t_switch < 3.0
    at = f[f.t >= t_switch].iloc[0]
    assert abs(np.degrees(at.q2) - 20.0) <= 1.0
    assert np.all(f["tau2"] == 0.0)  # joint 2 is passive throughout
    last = f.iloc[-1]
    assert abs(np.degrees(last.q1) - 20) < 0.1 and abs(np.degrees(last.q3) - 20) < 0.1
    # joint 2 stays where the brake locked it
    locked = f[f.phase == "APA_l"]
    assert np.ptp(np.degrees(locked["q2"])) < 1.5  # brake compliance (A-SIM-3)


def test_every_trajectory_carries_its_task_outcome_as_columns(runs, tmp_path):
    """Issue 20: a run's ``outcome``, ``lock_time_s`` and ``lock_cycles`` are columns of its
    trajectory (constant over the run, equal to the metadata's) and survive the parquet
    round trip; a run without a passive joint has no lock time."""
    for name, (f, meta) in runs.items():
        for col in ("outcome", "lock_time_s", "lock_cycles"):
            assert f[col].nunique(dropna=False) == 1, (name, col)
        assert f["outcome"].iloc[0] == meta["outcome"]
        assert int(f["lock_cycles"].iloc[0]) == meta["lock_cycles"]
        np.testing.assert_equal(f["lock_time_s"].iloc[0], meta["lock_time_s"])
        io.write_trajectory(tmp_path / f"{name}.parquet", f, metadata=meta)
        back, _ = io.read_trajectory(tmp_path / f"{name}.parquet")
        assert back["outcome"].iloc[-1] == meta["outcome"]
    assert np.isnan(runs["fully_actuated"][0]["lock_time_s"]).all()
    assert runs["fully_actuated"][0]["lock_cycles"].eq(0).all()
    under, meta = runs["underactuated"]
    assert meta["outcome"] == "completed" and under["lock_cycles"].eq(1).all()
    # the lock time is the start of the phase that follows the lock (APA_l)
    apa_l = [e["t"] for e in meta["events"] if e["phase"] == "APA_l"]
    assert under["lock_time_s"].iloc[0] == pytest.approx(apa_l[0])


def test_disturbance_time_base_reading(runs):
    """A-EXP-1: measured from t = 0 the peak/torque ratio is near the paper's 40 % / 30 %;
    measured from the disturbance start it is tens of times larger."""
    for name, paper in (("fully_actuated", 0.40), ("underactuated", 0.30)):
        dr = runs[name][1]["disturbance_ratio"]
        assert abs(np.log10(dr["absolute"]["ratio"] / paper)) < np.log10(3)
        assert dr["shifted"]["ratio"] > 2 * dr["absolute"]["ratio"]
        assert abs(np.log10(dr["shifted"]["ratio"] / paper)) > abs(
            np.log10(dr["absolute"]["ratio"] / paper))


def test_fault_with_brakes_sequence(runs):
    f, meta = runs["fault_brakes"]
    names = [e["phase"] for e in meta["events"]]
    assert names == ["AAA", "brake", "APA_u", "APA_l"]
    brake = f[f.phase == "brake"]
    assert np.all(brake[["tau1", "tau2", "tau3"]].to_numpy() == 0)
    assert brake.t.iloc[-1] - brake.t.iloc[0] == pytest.approx(1.0, abs=0.01)
    assert np.all(f.loc[f.t >= 2.5, "tau2"] == 0.0)


def test_disturbance_ratio_command_reads_the_paper_ratio(runs, tmp_path, capsys):
    """``disturbance-ratio`` tabulates both time bases beside the paper's ratio, which it
    takes from the reference table it is given (40 % in VI-A, 30 % in VI-B)."""
    paths = []
    for name in ("fully_actuated", "underactuated"):
        frame, meta = runs[name]
        paths.append(tmp_path / name / "game_theory.parquet")
        io.write_trajectory(paths[-1], frame, metadata=meta)
    ref = ROOT / "data" / "reference" / "disturbance_ratio.csv"
    out = tmp_path / "disturbance_ratio.csv"
    assert cli_main(["disturbance-ratio", "--trajectories", *map(str, paths),
                     "--reference", str(ref), "--out", str(out)]) == 0
    df = pd.read_csv(out)
    assert list(df.columns) == ["experiment", "controller", "time_base", "used_in_simulation",
                                "ratio", "paper_ratio", "log10_distance"]
    assert df["time_base"].tolist() == ["absolute", "shifted"] * 2
    assert dict(zip(df.experiment, df.paper_ratio, strict=False)) == {
        "fully_actuated": 0.40, "underactuated": 0.30}
    assert df.loc[df.time_base == "absolute", "used_in_simulation"].all()
    dr = runs["fully_actuated"][1]["disturbance_ratio"]
    assert df["ratio"].iloc[1] == pytest.approx(dr["shifted"]["ratio"], rel=1e-5)
    # a trajectory without a disturbance (no ratio in its metadata) is refused
    frame, meta = runs["fault_brakes"]
    other = tmp_path / "fault_brakes" / "game_theory.parquet"
    io.write_trajectory(other, frame, metadata=meta)
    capsys.readouterr()
    assert cli_main(["disturbance-ratio", "--trajectories", str(other), "--reference",
                     str(ref), "--out", str(tmp_path / "x.csv")]) == 1
    assert "has no disturbance_ratio" in capsys.readouterr().err
    assert not (tmp_path / "x.csv").exists()


def test_plant_section_changes_the_plant_not_the_controllers(gt_gains, cfg, runs):
    """Editing only ``plant`` changes the simulated arm; the controllers keep ``arm``.

    The nominal plant reproduces the default run exactly; a scaled plant (masses and
    inertias +50 %, friction doubled) changes the trajectory, while the controllers built
    for it are still the nominal ones (the same torque law at the same state).
    """
    frame0, meta0 = runs["fully_actuated"]
    nominal = json.loads(json.dumps(cfg))
    frame, _ = experiments.run_experiment("fully_actuated", "game_theory", nominal, gt_gains,
                                          ARM)
    pd.testing.assert_frame_equal(frame, frame0)
    assert plant_parameters(nominal["plant"], ARM) == ARM

    scaled = json.loads(json.dumps(cfg))
    scaled["plant"].update(kind="scaled", mass_scale=1.5, inertia_scale=1.5,
                           friction_scale=2.0)
    plant = plant_parameters(scaled["plant"], ARM)
    assert plant != ARM and plant.m == tuple(1.5 * m for m in ARM.m)
    sim = experiments.build_simulation("fully_actuated", scaled, lambda phase: None, ARM)
    assert sim.plant == plant
    frame_s, meta_s = experiments.run_experiment("fully_actuated", "game_theory", scaled,
                                                 gt_gains, ARM)
    assert meta_s["plant"]["kind"] == "scaled" and meta0["plant"]["kind"] == "nominal"
    q = ["q1", "q2", "q3"]
    dev = np.abs(frame_s[q].to_numpy(float) - frame0[q].to_numpy(float)).max()
    assert dev > 1e-4  # the plant changed ...
    np.testing.assert_array_equal(frame_s["qd1"], frame0["qd1"])  # ... the scenario did not
    # ... and the controllers did not: at the scaled run's own states, its torques are
    # those of the controller built on Table I, not on the plant's parameters
    exp = scaled["experiments"]["fully_actuated"]
    ref = Quintic(np.radians(exp["q0_deg"]), np.radians(exp["qf_deg"]), exp["durations_s"])
    nominal_ctrl = experiments.controller_factory("game_theory", gt_gains, ARM)("AAA")
    plant_ctrl = experiments.controller_factory("game_theory", gt_gains, plant)("AAA")
    dq = ["dq1", "dq2", "dq3"]
    tau = ["tau1", "tau2", "tau3"]
    for k in np.searchsorted(frame_s["t"].to_numpy(), [1.0, 2.5, 3.3]):
        row = frame_s.iloc[k]
        sample = ReferenceSample(*ref(float(row.t)))
        args = (float(row.t), row[q].to_numpy(float), row[dq].to_numpy(float), sample)
        np.testing.assert_allclose(row[tau].to_numpy(float), nominal_ctrl(*args), atol=1e-12)
        assert np.abs(row[tau].to_numpy(float) - plant_ctrl(*args)).max() > 1e-4


def test_invalid_combination_is_rejected(gt_gains, config):
    with pytest.raises(ValueError, match="not run with controller"):
        experiments.run_experiment("markov_fault", "game_theory", config, gt_gains, ARM)
    with pytest.raises(ValueError, match="experiment = 'nope'"):
        experiments.build_simulation("nope", config, lambda p: None, ARM)
    with pytest.raises(ValueError, match="controller = 'pid'"):
        experiments.controller_factory("pid", gt_gains, ARM)


@pytest.fixture(scope="module")
def markov_run(tmp_path_factory, cfg):
    """Section VII-C with the Markovian gains synthesized from the shipped configuration."""
    out = tmp_path_factory.mktemp("markov") / "uarm2.parquet"
    assert cli_main(["synth-markov", "--params", json.dumps(cfg["markov"]), "--transition",
                     str(ROOT / cfg["markov"]["transition"]), "--arm",
                     str(ROOT / cfg["model"]["parameters"]), "--out", str(out)]) == 0
    return experiments.run_experiment("markov_fault", "markovian", cfg, {"markov": str(out)},
                                      ARM)


def test_markov_fault_outcome_is_pinned(markov_run):
    """The outcome the comparison reports for VII-C (claim C-VIIC-1): after the fault of
    joint 2 at 4.0 s the arm stays stable and ends within 2 deg of the set point; joint 2
    gets no torque after the fault and the chain jumps from mode i to i + 8 at the fault."""
    f, meta = markov_run
    assert [e["phase"] for e in meta["events"]][:2] == ["AAA", "APA_u"]
    assert meta["events"][1]["t"] == pytest.approx(4.0)
    assert np.all(f.loc[f.t >= 4.0, "tau2"] == 0.0)
    q_end = np.degrees(f[["q1", "q2", "q3"]].iloc[-1].to_numpy(float))
    assert np.abs(q_end - 20.0).max() < 2.0
    # stable: no excursion beyond 5 deg of the set point after the fault, velocities die out
    after = f[f.t >= 4.0]
    assert np.abs(np.degrees(after[["q1", "q2", "q3"]].to_numpy(float)) - 20).max() < 5.0
    assert np.abs(f[["dq1", "dq2", "dq3"]].iloc[-1].to_numpy(float)).max() < np.radians(0.5)
    modes = f["mode"].to_numpy()
    k = int(np.searchsorted(f.t.to_numpy(), 4.0 - 1e-9))
    assert modes[0] == 1
    assert modes[k] == modes[k - 1] + 8
    assert modes.max() > 16  # the APA_l set is reached after joint 2 is locked
