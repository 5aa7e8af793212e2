"""The analytic centre of an LMI set (the selection step that makes the stored designs
unique, A-QLPV-19): known centres, the same point from any start, and every failure raised
as SynthesisError."""

from __future__ import annotations

import numpy as np
import pytest

from replicate.core.errors import SynthesisError
from replicate.theory.analytic_centre import analytic_centre, margin_program
from replicate.theory.congruence_lmi import CongruenceProgram, Group, MatrixVariable, Term
from replicate.theory.hsd_ipm import solve
from replicate.theory.lmi import Basis, LPVModel, grid_points
from replicate.theory.xn_iteration import xn_synthesis

pytestmark = pytest.mark.solver


def _interval(lo: float, hi: float) -> CongruenceProgram:
    """``lo <= y <= hi`` as two 1x1 blocks ``y - hi <= 0`` and ``lo - y <= 0``."""
    F = np.zeros((2, 2, 1, 1))
    F[0, 0], F[0, 1], F[1, 0], F[1, 1] = -hi, 1.0, lo, -1.0
    return CongruenceProgram.from_dense([F], [0.0])


def _unit_box_matrix(n: int = 3) -> CongruenceProgram:
    """``0 < Y < I`` for a symmetric n x n ``Y``: the centre is ``I / 2`` (the barrier
    ``-log det Y - log det (I - Y)`` is minimised where ``Y^-1 = (I - Y)^-1``)."""
    eye = np.eye(n)[None]
    upper = Group(C=-eye.copy(), terms=[Term(0, 0.5 * eye, np.eye(n))])  # Y - I <= 0
    lower = Group(C=np.zeros((1, n, n)), terms=[Term(0, -0.5 * eye, np.eye(n))])  # -Y <= 0
    return CongruenceProgram([MatrixVariable((n, n), True)], 0, [upper, lower],
                             np.zeros(n * (n + 1) // 2))


def test_centre_of_an_interval_is_its_midpoint():
    theta, info = analytic_centre(_interval(-1.0, 3.0), np.array([2.999]))
    assert theta[0] == pytest.approx(1.0, abs=1e-9)
    assert info.status == "optimal" and info.extra["decrement"] <= 1e-10


def test_centre_of_the_matrix_box_is_half_the_identity_from_any_start():
    prog = _unit_box_matrix()
    rng = np.random.default_rng(3)
    points = []
    for _ in range(3):
        A = rng.standard_normal((3, 3))
        Y0 = 0.5 * np.eye(3) + 0.45 * (A + A.T) / np.abs(np.linalg.eigvalsh(A + A.T)).max()
        theta0 = Y0[np.triu_indices(3)]
        theta, _ = analytic_centre(prog, theta0)
        points.append(prog.matrices(theta)[0])
    for Y in points:
        np.testing.assert_allclose(Y, 0.5 * np.eye(3), atol=1e-12)


def test_margin_program_gives_a_start_deep_inside():
    prog = _interval(-1.0, 3.0)
    res = solve(margin_program(prog), tol_gap_abs=1e-9, tol_gap_rel=1e-9, tol_feas=1e-9)
    assert res.status == "optimal"
    assert res.x[0] == pytest.approx(1.0, abs=1e-6) and res.x[1] == pytest.approx(2.0, abs=1e-6)


def test_failures_are_synthesis_errors_with_a_status():
    with pytest.raises(SynthesisError, match="infeasible_start"):
        analytic_centre(_interval(-1.0, 3.0), np.array([4.0]))
    F = np.zeros((1, 2, 1, 1))
    F[0, 1] = [[-1.0]]  # -y <= 0 only: no centre
    with pytest.raises(SynthesisError, match="unbounded"):
        analytic_centre(CongruenceProgram.from_dense([F], [0.0]), np.array([1.0]))
    G = np.zeros((2, 3, 1, 1))  # the second variable enters no block: a flat direction
    G[0, 0], G[0, 1], G[1, 0], G[1, 1] = -3.0, 1.0, -1.0, -1.0
    with pytest.raises(SynthesisError, match="not_unique"):
        analytic_centre(CongruenceProgram.from_dense([G], [0.0, 0.0]), np.array([0.0, 0.0]))


def _small_model() -> LPVModel:
    """Two states, one scheduling parameter; A(rho) with a rho-dependent coupling."""
    return LPVModel(
        A_of=lambda r: np.array([[[-1.0, 0.5 * np.cos(r[0])], [0.3, -0.5]]]),
        B1=[[1.0], [0.0]], B2=[[1.0], [0.0]], C1=np.eye(2), C2=[[0.0, 0.0]],
        box=[[-0.5, 0.5]], rate_lower=[-1.0], rate_upper=[1.0],
        fbasis=Basis(("one", "cos_rho1"), 1), gbasis=Basis(("one",), 1))


@pytest.mark.slow
def test_the_selected_x_does_not_depend_on_where_the_solver_stopped():
    """Two tolerance settings stop the interior-point method at different iterates of the
    X-step and the centring step; the selected X (step 1c) is the same to the accuracy the
    optimal values were found to (A-QLPV-19)."""
    model, grid = _small_model(), grid_points(np.array([[-0.5, 0.5]]), 4)
    loose = {"tol_gap_abs": 1e-5, "tol_gap_rel": 1e-5, "tol_feas": 1e-6}
    tight = {"tol_gap_abs": 1e-7, "tol_gap_rel": 1e-7, "tol_feas": 1e-8}
    a = xn_synthesis(model, grid, x_min=0.05, xn_iterations=0, options=loose)
    b = xn_synthesis(model, grid, x_min=0.05, xn_iterations=0, options=tight)
    assert a.margin > 0 and b.margin > 0
    assert [h["step"] for h in a.history] == ["X", "centre", "select-X-start", "select-X"]
    rel_gamma = abs(a.gamma - b.gamma) / b.gamma
    rel_x = np.abs(a.Xc - b.Xc).max() / np.abs(b.Xc).max()
    # measured: gamma 6e-8 apart, X 2e-8: X follows gamma smoothly, not the iterates
    assert rel_gamma < 1e-6 and rel_x < 1e2 * max(rel_gamma, 1e-9), (rel_gamma, rel_x)


def test_the_norm_term_fixes_a_direction_no_block_depends_on():
    """With ``reg > 0`` (the N selection, ``xn_iteration.N_REG``) a variable that enters no
    block takes its smallest value, 0, from any start; the others stay at the centre."""
    G = np.zeros((2, 3, 1, 1))  # -1 <= y0 <= 3; y1 enters no block
    G[0, 0], G[0, 1], G[1, 0], G[1, 1] = -3.0, 1.0, -1.0, -1.0
    prog = CongruenceProgram.from_dense([G], [0.0, 0.0])
    for start in ([2.5, 4.0], [-0.5, -7.0]):
        theta, _ = analytic_centre(prog, np.array(start), reg=1e-9)
        np.testing.assert_allclose(theta, [1.0, 0.0], atol=1e-6)
