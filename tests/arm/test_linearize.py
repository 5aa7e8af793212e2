"""Tests of replicate.arm.linearize: eq. (35)-(36) against finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from replicate.arm import linearize as lz
from replicate.arm import model
from replicate.arm.partition import PARTITIONS

TABLE_III_DEG = [(a, b, c) for c in (5, 15) for b in (5, 15) for a in (5, 15)]


def _fd_jacobians(part, q0, h=1e-6):
    """Central differences of the nonlinear reduced model (q_r frozen, dq_r = 0)."""
    nc, na = len(part.controlled), len(part.active)
    x0 = np.concatenate((np.asarray(q0)[list(part.controlled)], np.zeros(nc)))
    tau0 = np.zeros(na)
    Jx = np.zeros((nc, 2 * nc))
    Ju = np.zeros((nc, na))
    for k in range(2 * nc):
        dx = np.zeros(2 * nc)
        dx[k] = h
        Jx[:, k] = (
            lz.reduced_acceleration(part, q0, x0 + dx, tau0)
            - lz.reduced_acceleration(part, q0, x0 - dx, tau0)
        ) / (2 * h)
    for k in range(na):
        du = np.zeros(na)
        du[k] = h
        Ju[:, k] = (
            lz.reduced_acceleration(part, q0, x0, tau0 + du)
            - lz.reduced_acceleration(part, q0, x0, tau0 - du)
        ) / (2 * h)
    return Jx, Ju


@pytest.mark.parametrize("phase", ["AAA", "APA_u", "APA_l"])
@pytest.mark.parametrize("q_deg", TABLE_III_DEG[::3] + [(-12.0, 33.0, 71.0)])
def test_linearization_matches_finite_differences(phase, q_deg):
    part = PARTITIONS[phase]
    q0 = np.radians(q_deg)
    lin = lz.linearize(part, q0)
    nc = len(part.controlled)
    Jx, Ju = _fd_jacobians(part, q0)
    # kinematic rows of eq. (36)
    assert np.array_equal(lin.A[:nc, :nc], np.zeros((nc, nc)))
    assert np.array_equal(lin.A[:nc, nc:], np.eye(nc))
    assert np.array_equal(lin.B[:nc], np.zeros((nc, len(part.active))))
    scale = np.abs(Jx).max()
    np.testing.assert_allclose(lin.A[nc:], Jx, atol=1e-6 * scale)
    np.testing.assert_allclose(lin.B[nc:], Ju, rtol=1e-6, atol=1e-6 * np.abs(Ju).max())
    # the position Jacobian -d/dq(Mbar^-1 bbar) vanishes at zero velocity (G = 0)
    assert np.abs(Jx[:, :nc]).max() < 1e-7 * scale


def test_position_jacobian_does_not_vanish_at_nonzero_velocity():
    """The zero-velocity simplification is specific: with dq != 0 Coriolis terms enter."""
    part = PARTITIONS["AAA"]
    q0 = np.radians([5.0, 15.0, 5.0])
    h = 1e-6
    x = np.concatenate((q0, [1.0, -1.0, 2.0]))
    J = np.zeros((3, 3))
    for k in range(3):
        dx = np.zeros(6)
        dx[k] = h
        J[:, k] = (
            lz.reduced_acceleration(part, q0, x + dx, np.zeros(3))
            - lz.reduced_acceleration(part, q0, x - dx, np.zeros(3))
        ) / (2 * h)
    assert np.abs(J).max() > 1e-2


def test_points_differing_only_in_q1_give_the_same_model():
    """M does not depend on q1 (notes section 3): Table III points 1/2, 3/4, ... coincide."""
    for phase in PARTITIONS:
        a = lz.linearize(PARTITIONS[phase], np.radians([5.0, 15.0, 5.0]))
        b = lz.linearize(PARTITIONS[phase], np.radians([15.0, 15.0, 5.0]))
        np.testing.assert_allclose(a.A, b.A, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(a.B, b.B, rtol=1e-12, atol=1e-12)


def test_fully_actuated_case_is_M_and_F():
    q0 = np.radians([5.0, 5.0, 15.0])
    lin = lz.linearize(PARTITIONS["AAA"], q0)
    np.testing.assert_allclose(lin.Mbar, model.inertia(q0))
    np.testing.assert_allclose(lin.Fbar, np.diag(model.nominal_parameters().F))
    np.testing.assert_allclose(lin.B[3:], np.linalg.inv(model.inertia(q0)))


def test_apa_u_friction_coupling_through_passive_joint():
    """Fbar = F_ac - M_ar M_ur^-1 F_uc: the passive joint's friction reaches joint 1's row."""
    part = PARTITIONS["APA_u"]
    q0 = np.radians([15.0, 15.0, 15.0])
    lin = lz.linearize(part, q0)
    M = model.inertia(q0)
    F = model.nominal_parameters().F
    expected_00 = -M[0, 0] / M[1, 0] * F[1]  # joint 1 row, q2 column
    assert lin.Fbar[0, 0] == pytest.approx(expected_00, rel=1e-12)
    assert lin.Fbar[1, 0] == pytest.approx(-M[2, 0] / M[1, 0] * F[1], rel=1e-12)
    assert lin.Fbar[1, 1] == pytest.approx(F[2], rel=1e-12)
    assert lin.Fbar[0, 1] == pytest.approx(0.0, abs=1e-15)  # friction is diagonal


def test_bad_point_and_gravity_guard(monkeypatch):
    with pytest.raises(ValueError, match="q0"):
        lz.linearize(PARTITIONS["AAA"], [0.1, 0.2])
    with pytest.raises(ValueError, match="q0"):
        lz.linearize(PARTITIONS["AAA"], [0.1, np.nan, 0.2])
    monkeypatch.setattr(model, "gravity", lambda q, params=None: np.array([0.0, 0.1, 0.0]))
    with pytest.raises(ValueError, match="G = 0"):
        lz.linearize(PARTITIONS["AAA"], np.radians([5.0, 5.0, 5.0]))
