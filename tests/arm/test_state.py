"""One state convention, checked across the modules that use it.

The project orders the tracking error positions first, ``x = [q~_c; dq~_c]``
(:mod:`replicate.arm.state`): the linearization (35)-(36), the Markov model and its controller
use it; the quasi-LPV design keeps the paper's ``[dq~_c; q~_c]`` of eq. (3) inside its
module. These tests combine modules, so that a mix-up of the orderings anywhere fails.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from replicate.arm.fault_transition import transition_from_blocks
from replicate.arm.linearize import linearize
from replicate.arm.partition import PARTITIONS
from replicate.arm.state import error_state, position_first, velocity_first, velocity_first_matrix
from replicate.controllers import markov, quasi_lpv
from replicate.simulation.simulate import ReferenceSample

RNG = np.random.default_rng(7)


def test_error_state_is_positions_first_on_the_given_joints():
    q, dq = np.array([0.1, 0.2, 0.3]), np.array([1.0, 2.0, 3.0])
    qd, dqd = np.array([0.0, 0.5, 0.0]), np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(error_state(q, dq, qd, dqd, [2, 0]), [0.3, 0.1, 2.0, 1.0])
    np.testing.assert_allclose(error_state(q, dq, qd, dqd), [0.1, -0.3, 0.3, 1, 2, 2])
    x = RNG.standard_normal(6)
    np.testing.assert_allclose(position_first(velocity_first(x)), x)
    np.testing.assert_allclose(velocity_first_matrix(3) @ x, velocity_first(x))


@pytest.mark.parametrize("phase", list(PARTITIONS))
def test_linearization_in_the_paper_ordering_has_the_quasi_lpv_structure(config, arm, phase):
    """The linearization (position first), converted by the one permutation, has the
    kinematic block of the quasi-LPV model (11) where that model has it, and its input
    matrix, times Mbar, is the quasi-LPV B2 = [I; 0] (u is an acceleration)."""
    part = PARTITIONS[phase]
    lin = linearize(part, np.radians([5.0, 15.0, 5.0]), arm)
    na = part.n_controlled
    T = velocity_first_matrix(na)
    A_paper, B_paper = T @ lin.A @ T.T, T @ lin.B
    params = {**config["quasi_lpv"][phase], "solver": "CLARABEL", "seed": 0}
    model, _ = quasi_lpv.build_model(quasi_lpv.parse_params(phase, params), arm)
    A_lpv = model.frozen_A(np.zeros((1, model.m)))[0, 0]
    np.testing.assert_allclose(A_paper[na:, :na], A_lpv[na:, :na])  # d/dt q~ = dq~
    np.testing.assert_allclose(A_paper[na:, na:], 0.0)
    np.testing.assert_allclose(B_paper @ lin.Mbar, model.B2, atol=1e-12)


def test_quasi_lpv_controller_schedules_on_the_errors_it_names(config, arm):
    """``rho = [q2 - q2^d, q3 - q3^d]`` for AAA (scheduling q2_err, q3_err), read from
    the paper-ordered state the controller builds from the project's convention."""
    params = {**config["quasi_lpv"]["AAA"], "solver": "CLARABEL", "seed": 0}
    spec = quasi_lpv.parse_params("AAA", params)
    model, _ = quasi_lpv.build_model(spec, arm)
    gains = {"X_i": np.stack([np.eye(6)] * len(spec.basis)), "B2": model.B2, "C2": model.C2,
             "box": spec.box, "gamma": 1.0}
    meta = {"controller": "quasi_lpv", "phase": "AAA", "basis": list(spec.basis),
            "sched_state": list(model.sched_state)}
    ctrl = quasi_lpv.QuasiLPVController(gains, meta, "AAA", arm)
    q, dq = np.array([0.05, -0.1, 0.2]), np.array([0.3, -0.2, 0.1])
    ref = ReferenceSample(np.zeros(3), np.zeros(3), np.zeros(3))
    ctrl(0.0, q, dq, ref)
    info = ctrl.info()
    assert (info["lpv_rho1"], info["lpv_rho2"]) == pytest.approx((-0.1, 0.2))


def test_markov_modes_are_the_zoh_of_the_linearization_in_the_same_ordering(config, arm):
    """Mode 1 (AAA, point 1) of the Markov model equals the zero-order-hold sampled
    linearization with the PD ``tau = u - K_P e - K_D de`` applied in the project's
    ordering; the Markov controller with F = 0 applies exactly that PD."""
    cfg = config["markov"]
    mm = markov.build_markov_model(cfg, transition_from_blocks(), arm)
    lin = linearize(PARTITIONS["AAA"], markov.linearization_points(cfg["points_deg"])[0], arm)
    K = np.hstack((cfg["pd_gains"]["AAA"]["KP"], cfg["pd_gains"]["AAA"]["KD"]))
    aug = np.zeros((9, 9))
    aug[:6, :6], aug[:6, 6:] = lin.A, lin.B
    E = expm(aug * cfg["Ts"])
    np.testing.assert_allclose(mm.system.A[0], E[:6, :6] - E[:6, 6:] @ K, atol=1e-12)
    np.testing.assert_allclose(mm.K[0], K)
    ctrl = markov.MarkovController(np.zeros_like(mm.K), mm.K, "AAA",
                                   cfg["area_boundary_deg"])
    q, dq = np.radians([1.0, 2.0, 3.0]), np.array([0.1, 0.2, 0.3])
    ref = ReferenceSample(np.zeros(3), np.zeros(3), np.zeros(3))
    e = np.concatenate((q, dq))
    np.testing.assert_allclose(ctrl(0.0, q, dq, ref), -K @ e)
