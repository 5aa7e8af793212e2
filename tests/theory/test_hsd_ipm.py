"""The interior-point method and the solver routes of an LMI program: the same optimum as
cvxpy + Clarabel on random problems, and every failure status raised as SynthesisError."""

from __future__ import annotations

import numpy as np
import pytest

from replicate.core.errors import SynthesisError
from replicate.theory import hsd_ipm
from replicate.theory.congruence_lmi import CongruenceProgram
from replicate.theory.lmi_program import SOLVERS, ProgramSolver

pytestmark = pytest.mark.solver  # run once more under another BLAS kernel in CI (A-REL-8)

SEED = 20040601
TOL = {"tol_gap_abs": 1e-7, "tol_gap_rel": 1e-7, "tol_feas": 1e-8, "tol_infeas": 1e-9,
       "max_iter": 100}
"""Tolerances the method meets on these problems under every BLAS kernel (issue 24): one
digit tighter (gap 1e-8, residuals 1e-9) is this problem's rounding floor, where the status
(``optimal`` or a stall kept as ``optimal_inaccurate``) follows the order of the
floating-point operations (OpenBLAS's default and Haswell kernels stall at iteration 17,
Prescott and Sandybridge reach ``optimal`` at iteration 10)."""
OPTIONS = {"SCHUR_IPM": TOL, "CVXOPT": TOL, "CVXOPT_DENSE": TOL,
           "CLARABEL": {"tol_gap_abs": 1e-8, "tol_gap_rel": 1e-8, "tol_feas": 1e-9},
           "CLARABEL_DIRECT": {"tol_gap_abs": 1e-8, "tol_gap_rel": 1e-8, "tol_feas": 1e-9},
           "SCS": {"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iters": 100000}}


def _sym(a):
    return 0.5 * (a + np.swapaxes(a, -1, -2))


def random_lmi(rng, nvar=5, groups=((6, 4), (3, 2))) -> tuple[list, np.ndarray]:
    """``min c'x`` s.t. ``F0 + sum x_v F_v <= 0``: strictly feasible (at a random x0) and
    with a strictly feasible dual (c = -G'Z0, Z0 > 0), hence a finite optimum."""
    x0 = rng.standard_normal(nvar)
    arrays, c = [], np.zeros(nvar)
    for J, s in groups:
        Fv = _sym(rng.standard_normal((J, nvar, s, s)))
        F0 = -np.einsum("v,jvab->jab", x0, Fv) - np.eye(s)
        A = rng.standard_normal((J, s, s))
        Z0 = A @ np.swapaxes(A, 1, 2) + 0.5 * np.eye(s)
        c -= np.einsum("jvab,jab->v", Fv, Z0)
        arrays.append(np.concatenate([F0[:, None], Fv], axis=1))
    return arrays, c


def cvxpy_optimum(arrays, c) -> float:
    """The optimum by cvxpy with Clarabel on the LMI as written (an independent oracle)."""
    import cvxpy as cp

    x = cp.Variable(c.size)
    cons = []
    for F in arrays:
        for Fj in F:
            M = Fj[0] + sum(x[v] * Fj[v + 1] for v in range(c.size))
            cons.append(0.5 * (M + M.T) << 0)
    prob = cp.Problem(cp.Minimize(c @ x), cons)
    prob.solve(solver="CLARABEL")
    assert prob.status == "optimal"
    return float(prob.value)


@pytest.mark.parametrize("case", range(4))
def test_optimum_equals_cvxpy_clarabel_on_random_lmis(case):
    rng = np.random.default_rng(SEED + case)
    arrays, c = random_lmi(rng, nvar=3 + case)
    res = hsd_ipm.solve(CongruenceProgram.from_dense(arrays, c), **TOL)
    assert res.status == "optimal"
    want = cvxpy_optimum(arrays, c)
    assert float(c @ res.x) == pytest.approx(want, rel=1e-6, abs=1e-7)
    assert res.pcost == pytest.approx(res.dcost, rel=1e-6, abs=1e-7)
    # the returned x is feasible: F(x) <= 0 up to the tolerance
    for F in arrays:
        M = F[:, 0] + np.einsum("v,jvab->jab", res.x, F[:, 1:])
        assert np.linalg.eigvalsh(M).max() < 1e-6


@pytest.mark.parametrize("solver", SOLVERS)
def test_every_route_reaches_the_same_optimum(solver):
    rng = np.random.default_rng(SEED)
    arrays, c = random_lmi(rng)
    theta, info = ProgramSolver(solver, OPTIONS[solver]).solve(
        "X", CongruenceProgram.from_dense(arrays, c), label="random")
    assert info.status == "optimal" and info.solver.startswith(solver.split("_")[0])
    assert float(c @ theta) == pytest.approx(cvxpy_optimum(arrays, c), rel=1e-5, abs=1e-6)


def _infeasible(rng):
    """Traceless coefficients and tr F0 > 0: tr F(x) = tr F0 > 0, so F(x) <= 0 never holds."""
    s, nvar = 4, 3
    Fv = _sym(rng.standard_normal((2, nvar, s, s)))
    Fv -= np.trace(Fv, axis1=2, axis2=3)[..., None, None] * np.eye(s) / s
    F0 = _sym(rng.standard_normal((2, s, s))) + 2.0 * np.eye(s)
    F0 += (1.0 - np.trace(F0, axis1=1, axis2=2)[:, None, None] / s) * np.eye(s)
    return [np.concatenate([F0[:, None], Fv], axis=1)], np.ones(nvar)


def test_infeasible_lmi_gives_a_primal_infeasibility_certificate():
    arrays, c = _infeasible(np.random.default_rng(SEED))
    res = hsd_ipm.solve(CongruenceProgram.from_dense(arrays, c), **TOL)
    assert res.status == "primal_infeasible"
    # the certificate: z >= 0, G'z ~ 0 and h'z < 0 (h = -F0)
    prog = CongruenceProgram.from_dense(arrays, c)
    hz = sum(float(np.vdot(h, z)) for h, z in zip(prog.h, res.z, strict=True))
    assert hz < 0 and np.abs(prog.adjoint(res.z)).max() <= 1e-8 * -hz
    assert all(np.linalg.eigvalsh(z).min() > -1e-12 for z in res.z)


def test_unbounded_lmi_is_dual_infeasible():
    # min -x s.t. -x <= 0: x -> infinity
    F = np.zeros((1, 2, 1, 1))
    F[0, 1] = [[-1.0]]
    res = hsd_ipm.solve(CongruenceProgram.from_dense([F], [-1.0]), **TOL)
    assert res.status == "dual_infeasible"


def test_iteration_limit_and_numerical_failure_are_statuses():
    arrays, c = random_lmi(np.random.default_rng(SEED))
    res = hsd_ipm.solve(CongruenceProgram.from_dense(arrays, c), **{**TOL, "max_iter": 2})
    assert res.status == "max_iterations" and res.iterations == 2
    # a variable that enters no LMI: the Schur complement is singular
    arrays[0][:, -1] = 0.0
    arrays[1][:, -1] = 0.0
    res = hsd_ipm.solve(CongruenceProgram.from_dense(arrays, c), **TOL)
    assert res.status == "numerical_error" and "appear in no LMI" in res.history[-1]["error"]


@pytest.mark.parametrize("solver", SOLVERS)
def test_every_route_raises_synthesis_error_with_its_status(solver):
    arrays, c = _infeasible(np.random.default_rng(SEED))
    with pytest.raises(SynthesisError, match=rf"solver {solver} returned status '[a-z_]*"
                                             r"infeasible"):
        ProgramSolver(solver, OPTIONS[solver]).solve(
            "X", CongruenceProgram.from_dense(arrays, c), label="infeasible")
    with pytest.raises(ValueError, match="solver = 'MOSEK'"):
        ProgramSolver("MOSEK")


def test_schur_ipm_iteration_limit_is_raised():
    arrays, c = random_lmi(np.random.default_rng(SEED))
    with pytest.raises(SynthesisError, match=r"status 'max_iterations' after 3 iterations"):
        ProgramSolver("SCHUR_IPM", {**TOL, "max_iter": 3}).solve(
            "X", CongruenceProgram.from_dense(arrays, c), label="limited")


def test_a_stalled_iteration_near_the_optimum_is_optimal_inaccurate():
    """An unreachable gap tolerance makes the method stall (iteration limit or a collapsed
    step); the last point, primal feasible within tol_feas and within the reduced
    tolerances, is reported ``optimal_inaccurate`` (and is the optimum); with reduced
    tolerances that the point misses, the stall stays a failure (A-QLPV-13).

    Where and how the stall ends (the iteration, a collapsed step or a lost Cholesky
    factor, primal residuals between 1e-10 and 1.1e-9) depends on the rounding of the BLAS
    kernel, so the stalled run's primal tolerance (1e-8) is a decade above that spread; what
    is checked is robust: the status, primal feasibility, the point against the exact
    optimum."""
    arrays, c = random_lmi(np.random.default_rng(SEED))
    program = CongruenceProgram.from_dense(arrays, c)
    exact = hsd_ipm.solve(program, **TOL)
    stalled = {**TOL, "tol_gap_abs": 1e-300, "tol_gap_rel": 1e-300, "max_iter": 60}
    res = hsd_ipm.solve(program, **stalled)
    assert exact.status == "optimal" and res.status == "optimal_inaccurate"
    assert res.pres <= TOL["tol_feas"]
    np.testing.assert_allclose(res.x, exact.x, rtol=1e-5, atol=1e-6)
    assert float(c @ res.x) == pytest.approx(float(c @ exact.x), rel=1e-7, abs=1e-7)
    strict = hsd_ipm.solve(program, **stalled, reduced_tol_gap_abs=1e-300,
                           reduced_tol_gap_rel=1e-300)
    assert strict.status in ("max_iterations", "numerical_error")
    theta, info = ProgramSolver("SCHUR_IPM", stalled).solve("X", program, label="stalled")
    assert info.status == "optimal_inaccurate"  # kept, and visible in the record
    with pytest.raises(SynthesisError, match="status '(max_iterations|numerical_error)'"):
        ProgramSolver("SCHUR_IPM", {**stalled, "reduced_tol_feas": 1e-300}).solve(
            "X", program, label="strict")
