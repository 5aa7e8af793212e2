"""Game-theory H-infinity design (Section V) and its control laws (V, V-A)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from replicate.arm import model
from replicate.arm.partition import PARTITIONS, reduced_dynamics
from replicate.cli import main as cli_main
from replicate.commands.synthesis import synth_game_theory
from replicate.controllers import game_theory as gt
from replicate.core import io
from replicate.core.errors import SynthesisError
from replicate.simulation.simulate import ReferenceSample


def test_residual_of_21_and_conditions():
    d = gt.design(1.0, 2.0, 0.0, 3.5, 1.9, 3)
    n = 3
    B = np.vstack([np.eye(n), np.zeros((n, n))])
    lhs = (np.block([[np.zeros((n, n)), d.K], [d.K, np.zeros((n, n))]])
           - d.T0.T @ B @ (np.linalg.inv(d.R) - np.eye(n) / d.gamma**2) @ B.T @ d.T0 + d.Q)
    assert np.abs(lhs).max() < 1e-12
    assert np.linalg.eigvalsh(d.K).min() > 0
    S = np.linalg.inv(np.linalg.inv(d.R) - np.eye(3) / 1.9**2)
    np.testing.assert_allclose(d.R1.T @ d.R1, S)


def test_minimal_gamma_is_sqrt_of_r():
    d = gt.design(1.0, 2.0, 0.0, 3.5, 1.9, 3)
    assert d.gamma_infimum == pytest.approx(np.sqrt(3.5))
    assert d.gamma_infimum < 1.9  # the paper's 1.9 is the bound rounded up
    gt.design(1.0, 2.0, 0.0, 3.5, d.gamma_infimum * (1 + 1e-9), 3)
    with pytest.raises(SynthesisError, match="R < gamma\\^2 I violated"):
        gt.design(1.0, 2.0, 0.0, 3.5, d.gamma_infimum, 3)


def test_k_positive_condition_names_numbers():
    with pytest.raises(SynthesisError, match="K > 0 violated: eigenvalues of K"):
        gt.design(1.0, 2.0, 2.5, 3.5, 1.9, 2)


def test_nonsymmetric_cross_weight_fails_residual():
    Q1 = np.eye(2)
    Q2 = np.array([[2.0, 0.5], [0.0, 2.0]])  # Q1'Q2 not symmetric
    with pytest.raises(SynthesisError, match="\\(21\\) is not satisfied"):
        gt.design_matrices(Q1, Q2, np.zeros((2, 2)), 3.5 * np.eye(2), 1.9)


def test_torque_matches_closed_form_26():
    """With diagonal weights, (16)-(17), (22) equal the closed form (26)."""
    q1, q2, r = 1.0, 2.0, 3.5
    d = gt.design(q1, q2, 0.0, r, 1.9, 3)
    ctrl = gt.GameTheoryController(d.T0, d.R, PARTITIONS["AAA"], model.nominal_parameters())
    rng = np.random.default_rng(3)
    for _ in range(20):
        q, dq = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
        ref = ReferenceSample(*rng.uniform(-1, 1, (3, 3)))
        e, e_dot = q - ref.qd, dq - ref.dqd
        M, C = model.inertia(q), model.coriolis(q, dq)
        tau26 = (M @ (ref.ddqd - q2 / q1 * e_dot) + C @ (ref.dqd - q2 / q1 * e)
                 + model.friction(dq) - (1 / r) * (e_dot + q2 / q1 * e))
        np.testing.assert_allclose(ctrl(0.0, q, dq, ref), tau26, atol=1e-12)


@pytest.mark.parametrize("phase", ["APA_u", "APA_l"])
def test_underactuated_law_produces_commanded_acceleration(phase):
    """Eq. (33): the active torques produce the acceleration of (31) on q_c."""
    part = PARTITIONS[phase]
    d = gt.design(1.0, 4.0, 0.0, 3.5, 1.9, 2)
    ctrl = gt.GameTheoryController(d.T0, d.R, part, model.nominal_parameters())
    rng = np.random.default_rng(4)
    q, dq = rng.uniform(-0.5, 0.5, 3), rng.uniform(-0.5, 0.5, 3)
    dq[list(part.locked)] = 0.0
    ref = ReferenceSample(*rng.uniform(-0.5, 0.5, (3, 3)))
    tau = ctrl(0.0, q, dq, ref)
    assert np.all(tau[list(set(range(3)) - set(part.active))] == 0)
    red = reduced_dynamics(part, q, dq)
    ddq_c = np.linalg.solve(red.Mbar, tau[list(part.active)] - red.bbar)
    # eq. (31) directly
    c = list(part.controlled)
    e, e_dot = q[c] - ref.qd[c], dq[c] - ref.dqd[c]
    T11, T12 = d.T0[:2, :2], d.T0[:2, 2:]
    s = T11 @ e_dot + T12 @ e
    u = -np.linalg.solve(d.R, s)
    M = model.inertia(q)[np.ix_(c, c)]
    C = model.coriolis(q, dq)[np.ix_(c, c)]
    expect = ref.ddqd[c] - np.linalg.solve(T11, T12 @ e_dot) - np.linalg.solve(
        T11, np.linalg.solve(M, C @ s - u))
    np.testing.assert_allclose(ddq_c, expect, atol=1e-10)


def test_gains_round_trip(tmp_path):
    d = gt.design(1.0, 4.0, 0.0, 3.5, 1.9, 2)
    io.write_gains(tmp_path / "g.parquet", d.gains())
    g, _ = io.read_gains(tmp_path / "g.parquet")
    assert {"Q", "R", "T0", "K", "gamma"} <= set(g)
    assert g["Q"].shape == (4, 4) and g["gamma"].shape == (1, 1)
    ctrl = gt.controller_from_gains(io.load_gains(tmp_path / "g.parquet"), "APA_u",
                                    model.nominal_parameters())
    np.testing.assert_allclose(ctrl.T11, d.T0[:2, :2])


def test_controller_uses_the_arm_it_is_given(tmp_path):
    """The torque law is computed with the ``arm`` passed in (Table I), not a default."""
    d = gt.design(1.0, 2.0, 0.0, 3.5, 1.9, 3)
    io.write_gains(tmp_path / "g.parquet", d.gains())
    nominal = model.nominal_parameters()
    heavy = model.perturbed_parameters(nominal, mass_scale=2.0)
    q, dq = np.array([0.1, 0.4, -0.3]), np.array([0.2, -0.1, 0.3])
    ref = ReferenceSample(np.zeros(3), np.zeros(3), np.array([0.5, -0.5, 0.2]))
    g = io.load_gains(tmp_path / "g.parquet")
    tau_n = gt.controller_from_gains(g, "AAA", nominal)(0.0, q, dq, ref)
    tau_h = gt.controller_from_gains(g, "AAA", heavy)(0.0, q, dq, ref)
    np.testing.assert_array_equal(
        tau_n, gt.GameTheoryController(d.T0, d.R, PARTITIONS["AAA"], nominal)(0.0, q, dq, ref))
    assert np.abs(tau_h - tau_n).max() > 1e-3


def test_synthesize_returns_the_common_result():
    res = gt.synthesize("APA_l", {"Q1": 1.0, "Q2": 4.0, "Q12": 0.0, "R": 3.5, "gamma": 1.9})
    assert (res.controller, res.phase, res.gamma) == ("game_theory", "APA_l", 1.9)
    assert res.info.status == "optimal" and res.design.n == 2
    meta = res.file_metadata()
    assert (meta["controller"], meta["phase"], meta["gamma"]) == ("game_theory", "APA_l", 1.9)
    assert meta["synthesis"]["status"] == "optimal"
    with pytest.raises(ValueError, match="phase = 'APA'"):
        gt.synthesize("APA", {"Q1": 1.0, "Q2": 4.0, "Q12": 0.0, "R": 3.5, "gamma": 1.9})


def test_command_writes_gains_with_metadata(tmp_path, config):
    out = tmp_path / "APA_u.parquet"
    assert cli_main(["synth-game-theory", "--phase", "APA_u", "--params",
                     json.dumps(config["game_theory"]["APA_u"]), "--out", str(out)]) == 0
    g, meta = io.read_gains(out)
    assert g["T0"].shape == (4, 4) and float(g["gamma"][0, 0]) == 1.9
    assert (meta["controller"], meta["phase"], meta["gamma"]) == ("game_theory", "APA_u", 1.9)


@pytest.mark.parametrize("command", ["synth-game-theory", "synth-game-theory-general"])
def test_a_fault_phase_of_joint_1_or_3_gets_the_common_metadata(tmp_path, config, command):
    """The design of a new fault phase (issue 15) is the same command as the paper's phases
    (the -general name is an alias): its file has controller, phase, gamma and synthesis like
    every gains file, and its controller is built on the phase's own partition."""
    out = tmp_path / "PAA_u.parquet"
    params = config["general_faults"]["game_theory"]["PAA_u"]
    assert cli_main([command, "--phase", "PAA_u", "--params", json.dumps(params),
                     "--out", str(out)]) == 0
    g = io.load_gains(out)
    assert (g.controller, g.phase, g.gamma) == ("game_theory", "PAA_u", params["gamma"])
    assert g.synthesis["status"] == "optimal" and g.metadata["partition"] == "PAA[c=1,3;l=]"
    ctrl = gt.controller_from_gains(g, "PAA_u", model.nominal_parameters())
    assert ctrl.c == [0, 2] and ctrl.a == [1, 2]


def test_command_writes_no_file_on_violation(tmp_path, capsys):
    out = tmp_path / "AAA.parquet"
    rc = cli_main(["synth-game-theory", "--phase", "AAA", "--params",
                   '{"Q1": 1, "Q2": 2, "Q12": 0, "R": 3.5, "gamma": 1.5}', "--out", str(out)])
    assert rc == 1 and "error: game theory: condition R < gamma^2 I violated" in (
        capsys.readouterr().err)
    assert not out.exists() and not list(tmp_path.iterdir())
    with pytest.raises(SynthesisError):  # called directly, the command raises
        synth_game_theory(["--phase", "AAA", "--params",
                           '{"Q1": 1, "Q2": 2, "Q12": 0, "R": 3.5, "gamma": 1.5}',
                           "--out", str(out)])
    assert not out.exists()
