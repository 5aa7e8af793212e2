"""Each design's disturbance channel and performance output on the arm
(replicate.studies.l2gain.arm), the simulator hook it uses, and the study's inputs
(replicate.studies.l2gain.study).

The hand-computable case: at rest, with C(q, dq) dq quadratic in dq, the sampled loop is
the ZOH of the plant's linearization (friction included) under the held control law of
eq. (17)/(22) (game theory) or (13) (quasi-LPV). Its matrices are derived here by hand and
compared with the finite-difference linearization of the project's simulator; its
continuous-time counterpart has H-infinity norm <= gamma, as the game-theory design
(eq. (21)) promises for every phase.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import scipy.linalg as sl

from replicate.arm import model
from replicate.arm.partition import PARTITIONS, reduced_dynamics
from replicate.arm.state import velocity_first_matrix
from replicate.config import load_config
from replicate.controllers import game_theory
from replicate.core import io
from replicate.core.errors import ConfigError
from replicate.core.vocabulary import PHASES, l2gain_experiment, l2gain_path
from replicate.simulation.simulate import Phase, ReferenceSample, SampleContext, Simulation
from replicate.studies.l2gain.arm import (
    ArmLoop,
    _mbar,
    frozen_model,
    game_theory_design,
    markov_design,
    quasi_lpv_design,
    rest_scenario,
    scenario,
)
from replicate.studies.l2gain.study import check_params, load_design
from replicate.theory.l2gain import GainProblem, estimate_gain
from tests.theory.test_hinf import pc_norm

CFG = load_config()


@pytest.fixture(scope="module")
def gt_files(tmp_path_factory):
    """The game-theory designs of the configuration, written as gains files."""
    d = tmp_path_factory.mktemp("gt")
    out = {}
    for ph in PHASES:
        res = game_theory.synthesize(ph, CFG["game_theory"][ph])
        out[ph] = d / f"{ph}.parquet"
        io.write_gains(out[ph], res.gains, metadata=res.file_metadata())
    return out


@pytest.fixture(scope="module")
def qlpv_file(tmp_path_factory):
    """A quasi-LPV AAA design written by hand: X constant (basis one), so that
    u = -B2' X^-1 x~ = -(kd dq~ + kp q~) with kd = 10, kp = 20 (X^-1 > 0)."""
    n = 3
    Xinv = np.block([[10 * np.eye(n), 20 * np.eye(n)], [20 * np.eye(n), 50 * np.eye(n)]])
    B = np.vstack([np.eye(n), np.zeros((n, n))])
    entries = {"X_i": np.linalg.inv(Xinv)[None], "B1": B, "B2": B, "C1": np.eye(2 * n),
               "C2": np.zeros((n, 2 * n)), "box": np.array([[-0.5, 0.5], [-0.5, 0.5]]),
               "gamma": 1.5}
    meta = {"controller": "quasi_lpv", "phase": "AAA", "basis": ["one"], "sched_state": [4, 5]}
    path = tmp_path_factory.mktemp("qlpv") / "AAA.parquet"
    io.write_gains(path, entries, metadata=meta)
    return path


def _zoh(A, B, Ts):
    n, m = B.shape
    M = sl.expm(np.block([[A, B], [np.zeros((m, n + m))]]) * Ts)
    return M[:n, :n], M[:n, n:]


def _plant_at_rest(arm):
    """x = [q; dq] at q = 0: xdot = Ap x + Bp tau (C(q, dq) dq is quadratic in dq)."""
    M = model.inertia(np.zeros(3), arm)
    Minv = np.linalg.inv(M)
    Ap = np.block([[np.zeros((3, 3)), np.eye(3)], [np.zeros((3, 3)), -Minv @ np.diag(arm.F)]])
    return M, Ap, np.vstack([np.zeros((3, 3)), Minv])


def _gt_hand(path, phase, arm):
    """Eq. (17), (22) at rest on q_c: accel = -Kd dq~ - Kp q~ + T11^-1 M_cc^-1 w, and
    z = [Q^1/2 x~; R^1/2 u] with x~ = [dq~; q~] (continuous time)."""
    g, _ = io.read_gains(path)
    n = PARTITIONS[phase].n_controlled
    T11, T12 = g["T0"][:n, :n], g["T0"][:n, n:]
    Ri, T11i = np.linalg.inv(g["R"]), np.linalg.inv(T11)
    M_cc = model.inertia(np.zeros(3), arm)[PARTITIONS[phase].blocks["cc"]]
    Mi = np.linalg.inv(M_cc)
    Kd, Kp = T11i @ T12 + T11i @ Mi @ Ri @ T11, T11i @ Mi @ Ri @ T12
    return dict(n=n, T11=T11, T12=T12, Ri=Ri, T11i=T11i, Kd=Kd, Kp=Kp, Mi=Mi,
                Qh=sl.sqrtm(g["Q"]).real, Rh=sl.sqrtm(g["R"]).real,
                gamma=float(g["gamma"].ravel()[0]))


@pytest.mark.parametrize("phase", PHASES)
def test_game_theory_continuous_loop_at_rest_keeps_its_gamma(gt_files, arm, phase):
    """With w = M_cc T11 M_cc^-1 delta and z = [Q^1/2 x~; R^1/2 u] (A-L2-1), the frozen
    continuous-time loop has H-inf norm <= gamma, as eq. (21) promises; the norm is within
    0.1 % of it (the design is tight at DC)."""
    h = _gt_hand(gt_files[phase], phase, arm)
    n = h["n"]
    A = np.block([[-h["Kd"], -h["Kp"]], [np.eye(n), np.zeros((n, n))]])  # x~ = [dq~; q~]
    B = np.vstack([h["T11i"] @ h["Mi"], np.zeros((n, n))])
    C = np.vstack([h["Qh"], -h["Rh"] @ h["Ri"] @ np.hstack([h["T11"], h["T12"]])])
    norm = pc_norm(A, B, C, np.zeros((3 * n, n)))
    assert norm <= h["gamma"] * (1 + 1e-9)
    assert norm >= 0.999 * h["gamma"]
    # with the physical torque as w (w = delta, no M T11 M^-1) the bound fails by ~T11
    wrong = np.vstack([h["Mi"], np.zeros((n, n))])
    assert pc_norm(A, wrong, C, np.zeros((3 * n, n))) > 5 * h["gamma"]


def test_game_theory_sampled_loop_at_rest_is_the_hand_model(gt_files, arm):
    """The simulator's linearization at rest = ZOH of the plant under the held law."""
    d = game_theory_design(gt_files["AAA"], "AAA", arm)
    sim = scenario(d, CFG, arm, 1.0)
    A, B, C, D = frozen_model(d, rest_scenario(d, sim, 2 * sim.Ts))
    h = _gt_hand(gt_files["AAA"], "AAA", arm)
    M, Ap, Bp = _plant_at_rest(arm)
    Ad, Bd = _zoh(Ap, Bp, sim.Ts)
    P = velocity_first_matrix(3)  # [q; dq] -> x~ = [dq; q]
    L = np.hstack([-M @ h["Kp"], -M @ h["Kd"] + np.diag(arm.F)])  # tau = L x (held)
    A_h = Ad + Bd @ L
    B_h = Bd @ M @ h["T11i"] @ h["Mi"]  # delta = M T11^-1 M^-1 w, held
    C_h = np.vstack([h["Qh"] @ P, -h["Rh"] @ h["Ri"] @ np.hstack([h["T11"], h["T12"]]) @ P])
    for got, want in ((A, A_h), (B, B_h), (C, C_h)):
        assert np.abs(got - want).max() <= 1e-5 * max(1.0, np.abs(want).max())
    assert np.abs(D).max() < 1e-9


def test_estimator_on_the_arm_at_rest_reaches_the_frozen_norm(gt_files, arm):
    """Small disturbances at rest: the estimate approaches the sampled frozen loop's norm
    from below (finite horizon, 1 s + 0.25 s)."""
    d = game_theory_design(gt_files["AAA"], "AAA", arm)
    sim = scenario(d, CFG, arm, 1.0)
    rest = rest_scenario(d, sim, 1.25)
    norm = pc_norm(*frozen_model(d, rest), dt=sim.Ts)
    loop = ArmLoop(rest, d, n_inputs=200, stride=20)
    est = estimate_gain(GainProblem(loop), [1e-3], iterations=1)
    assert 0.98 * norm <= est.gain <= norm * (1 + 1e-4)


def test_quasi_lpv_channel_and_output_at_rest(qlpv_file, arm):
    """Theorem IV.1's z = [C1 x~; u] and w through B1 = [I; 0], i.e. delta = M w (A-L2-2)."""
    d = quasi_lpv_design(qlpv_file, "AAA", arm)
    sim = scenario(d, CFG, arm, 1.0)
    A, B, C, _ = frozen_model(d, rest_scenario(d, sim, 2 * sim.Ts))
    M, Ap, Bp = _plant_at_rest(arm)
    Ad, Bd = _zoh(Ap, Bp, sim.Ts)
    P = velocity_first_matrix(3)
    K = np.hstack([10 * np.eye(3), 20 * np.eye(3)])  # u = -K x~, x~ = [dq~; q~]
    tau = -M @ K @ P + np.hstack([np.zeros((3, 3)), np.diag(arm.F)])
    for got, want in ((A, Ad + Bd @ tau), (B, Bd @ M), (C, np.vstack([P, -K @ P]))):
        assert np.abs(got - want).max() <= 1e-5 * max(1.0, np.abs(want).max())


def test_channels_use_the_partitions_mbar(arm):
    q = np.array([0.1, 0.4, -0.3])
    for part in PARTITIONS.values():
        want = reduced_dynamics(part, q, np.array([0.2, 0.3, 0.1]), arm).Mbar
        assert np.abs(_mbar(part, model.inertia(q, arm)) - want).max() < 1e-12


def test_markov_channel_and_output(tmp_path, arm):
    """W = B: w acts on the joints whose motor works; z = [e_c; tau] with q_c of the phase."""
    path = tmp_path / "markov.parquet"
    io.write_gains(path, {"F": np.zeros((24, 3, 6)), "K": np.zeros((24, 3, 6)), "gamma": 1.1},
                   metadata={"area_boundary_deg": 10.0})
    d = markov_design(path, arm)
    ctx = SampleContext(k=0, t=4.0, x=np.array([0.1, 0.2, 0.3, 0.0, 0.0, 0.0]),
                        phase=Phase("APA_u", None), mask=np.array([1.0, 0.0, 1.0]), lock=None,
                        ref=ReferenceSample(np.zeros(3), np.zeros(3), np.zeros(3)),
                        tau=np.array([0.5, 0.0, -0.5]))
    assert np.array_equal(d.channel(ctx), np.diag([1.0, 0.0, 1.0]))
    assert d.output(ctx).tolist() == [0.0, 0.2, 0.3, 0.5, 0.0, -0.5]
    assert d.gamma == 1.1 and not d.smooth


def test_on_sample_hook_holds_the_torque():
    """A held extra torque from the hook = the same constant disturbance; recorded in taud;
    without the hook the run is unchanged (pinned runs: tests/paper/test_regression.py)."""
    c = np.array([0.01, -0.02, 0.005])
    base = dict(phases=[Phase("AAA", None)], t_end=0.2, Ts=0.005, substeps=5)
    a = Simulation(**base, on_sample=lambda ctx: c).run().frame
    b = Simulation(**base, disturbance=lambda t: c).run().frame
    assert np.abs(a[["q1", "q2", "q3"]].to_numpy() - b[["q1", "q2", "q3"]].to_numpy()).max() < 1e-15
    assert np.allclose(a[["taud1", "taud2", "taud3"]].to_numpy(), c)


def test_study_inputs_are_checked(gt_files, arm):
    with pytest.raises(ValueError, match="controller = 'pid'"):
        load_design("pid", "AAA", "stored", str(gt_files["AAA"]), arm)
    with pytest.raises(ValueError, match="phase = 'AAP'"):
        load_design("game_theory", "AAP", "stored", str(gt_files["AAA"]), arm)
    with pytest.raises(ValueError, match="markovian"):
        load_design("markovian", "AAA", "arm", str(gt_files["AAA"]), arm)
    with pytest.raises(ValueError, match="phase = 'AAP'"):
        l2gain_experiment("quasi_lpv", "AAP")
    with pytest.raises(ValueError, match="what"):
        l2gain_path("quasi_lpv", "certified", "AAA", "csv")
    assert l2gain_experiment("quasi_lpv", "APA_l") == "underactuated"


@pytest.mark.parametrize("section, key, value, match", [
    ("arm", "horizon_s", 0.0, "l2gain.arm.horizon_s"),
    ("arm", "horizon_s", -1.0, "l2gain.arm.horizon_s"),
    ("arm", "amplitudes_Nm", [0.3, 0.03], "l2gain.arm.amplitudes_Nm"),
    ("arm", "amplitudes_Nm", [], "l2gain.arm.amplitudes_Nm"),
    ("estimator", "iterations", -1, "l2gain.estimator.iterations"),
    ("estimator", "chirp_band_hz", [5.0, 1.0], "l2gain.estimator.chirp_band_hz"),
    ("mjls", "horizon_steps", 0, "l2gain.mjls.horizon_steps"),
])
def test_bad_study_configuration_names_the_key(section, key, value, match):
    p = json.loads(json.dumps(CFG["l2gain"]))
    p[section][key] = value
    with pytest.raises(ConfigError, match=match):
        check_params(p)


def test_command_fails_cleanly_on_an_unknown_design(gt_files, tmp_path, root):
    params = json.dumps({"l2gain": {"estimator": CFG["l2gain"]["estimator"],
                                    "arm": CFG["l2gain"]["arm"]},
                         "experiments": CFG["experiments"], "simulation": CFG["simulation"],
                         "plant": CFG["plant"], "brakes": CFG["brakes"], "seed": 1})
    out = tmp_path / "r.json"
    proc = subprocess.run(
        [sys.executable, "-m", "replicate", "l2gain-design", "--controller", "game_theory",
         "--phase", "XYZ", "--variant", "stored", "--gains", str(gt_files["AAA"]),
         "--arm", str(root / "data" / "uarm2_parameters.csv"), "--params", params,
         "--json", str(out), "--worst", str(tmp_path / "w.parquet")],
        capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1
    assert "phase = 'XYZ'" in proc.stderr
    assert not out.exists() and not (tmp_path / "w.parquet").exists()


def test_markov_scenario_is_the_whole_vii_c_run(tmp_path, arm):
    path = tmp_path / "markov.parquet"
    io.write_gains(path, {"F": np.zeros((24, 3, 6)), "K": np.zeros((24, 3, 6)), "gamma": 1.1},
                   metadata={"area_boundary_deg": 10.0})
    sim = scenario(markov_design(path, arm), CFG, arm, 6.0)
    assert [ph.name for ph in sim.phases] == list(PHASES)
    assert sim.Ts == CFG["markov"]["Ts"] and math.isclose(sim.t_end, 6.0)
