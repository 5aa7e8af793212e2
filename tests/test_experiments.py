"""The experiments of Section VI with the game-theory controller (simulated)."""

from __future__ import annotations

import numpy as np
import pytest

from replicate import experiments, io
from replicate.controllers import game_theory as gt
from replicate.partition import PHASES


@pytest.fixture(scope="module")
def gt_gains(tmp_path_factory):
    import yaml

    from tests.conftest import ROOT

    cfg = yaml.safe_load(open(ROOT / "config" / "config.yaml"))
    d = tmp_path_factory.mktemp("gains")
    paths = {}
    for ph in PHASES:
        p = cfg["game_theory"][ph]
        des = gt.design(p["Q1"], p["Q2"], p["Q12"], p["R"], p["gamma"], PHASES[ph].n_controlled)
        paths[ph] = str(d / f"{ph}.parquet")
        io.write_gains(paths[ph], des.gains())
    return paths


@pytest.fixture(scope="module")
def runs(gt_gains):
    import yaml

    from tests.conftest import ROOT

    cfg = yaml.safe_load(open(ROOT / "config" / "config.yaml"))
    out = {}
    for name in ("fully_actuated", "underactuated", "fault_brakes"):
        out[name] = experiments.run_experiment(name, "game_theory", cfg, gt_gains)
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


def test_invalid_combination_is_rejected(gt_gains, config):
    with pytest.raises(ValueError, match="not run with controller"):
        experiments.run_experiment("markov_fault", "game_theory", config, gt_gains)
    with pytest.raises(ValueError, match="experiment = 'nope'"):
        experiments.build_simulation("nope", config, lambda p: None)


@pytest.fixture(scope="module")
def markov_run(tmp_path_factory):
    """Section VII-C with the Markovian gains synthesized from the shipped configuration."""
    import json

    import yaml

    from replicate.controllers import markov
    from tests.conftest import ROOT

    cfg = yaml.safe_load(open(ROOT / "config" / "config.yaml"))
    out = tmp_path_factory.mktemp("markov") / "uarm2.parquet"
    assert markov.cli(["--params", json.dumps(cfg["markov"]), "--transition",
                       str(ROOT / cfg["markov"]["transition"]), "--out", str(out)]) == 0
    return experiments.run_experiment("markov_fault", "markovian", cfg, {"markov": str(out)})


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
