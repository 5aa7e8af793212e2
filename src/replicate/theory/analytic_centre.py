"""The analytic centre of an LMI set: a strictly convex selection with a unique solution.

For the set ``S = {theta : F_j(theta) < 0 for every block j}`` of a
:class:`~replicate.theory.congruence_lmi.CongruenceProgram` (its objective is ignored), the
analytic centre is the minimiser of the logarithmic barrier

    phi(theta) = - sum_j log det(-F_j(theta)),

with gradient ``G' S^-1`` (``S = -F(theta)``, :meth:`~CongruenceProgram.adjoint`) and
Hessian ``H = G' (S^-1 (.) S^-1) G`` (:meth:`~CongruenceProgram.schur` with
``Winv = S^-1``). ``phi`` is strictly convex exactly when ``G`` is injective (then ``H`` is
positive definite at every interior point), so ``S`` has at most one analytic centre; it
has one when ``S`` is bounded with a non-empty interior. :func:`analytic_centre` finds it
by Newton steps with an exact line search (``phi`` along a line is a sum of logarithms of
the eigenvalues of one small matrix per block), which converge quadratically, so
the returned point is fixed to a few rounding errors of the data -- whatever the order of
floating-point operations of the solver that found the starting point. The X-N iteration
(:mod:`replicate.theory.xn_iteration`) ends with this step so that its stored designs do
not depend on the BLAS kernel (docs/assumptions.md, A-QLPV-19). Robot-agnostic.

Examples
--------
>>> import numpy as np
>>> from replicate.theory.congruence_lmi import CongruenceProgram
>>> # -1 <= y <= 3, y in two 1x1 blocks (y - 3 <= 0, -1 - y <= 0): centre y = 1
>>> F = np.zeros((2, 2, 1, 1)); F[0, 0], F[0, 1], F[1, 0], F[1, 1] = -3.0, 1.0, -1.0, -1.0
>>> prog = CongruenceProgram.from_dense([F], [0.0])
>>> theta, info = analytic_centre(prog, np.array([2.9]))
>>> round(float(theta[0]), 12), info.status, info.extra["decrement"] < 1e-12
(1.0, 'optimal', True)
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg as sla

from replicate.core.errors import SynthesisError
from replicate.theory.result import SolverInfo

__all__ = ["analytic_centre", "interior", "margin_program", "DECREMENT_TOL", "FLOOR_TOL"]

DECREMENT_TOL = 1e-10
"""Newton decrement ``lambda = ||grad||_{H^-1}`` at which the centre is reached: the
distance to the centre in the local norm is then about ``lambda`` (quadratic convergence
makes the next step's about ``lambda^2``), far below the 1e-8 relative the gains need."""
FLOOR_TOL = 1e-7
"""Newton's method from a decrement of 1e-7 reaches 1e-10 in one or two steps unless the
gradient (a sum over many blocks) has a rounding floor above it; after four steps below
``FLOOR_TOL`` the centre is taken as reached to that floor (stored as ``decrement``)."""


def margin_program(program):
    """The start of :func:`analytic_centre`: ``max s`` with ``F_j(theta) + s I <= 0`` in every
    group (``theta`` of ``program`` followed by ``s``). Its optimum is strictly inside every
    group by ``s*``: a start deep in a thin set (the optimum of an earlier step lies on a
    face, where Newton's method needs hundreds of steps to leave the face).

    >>> import numpy as np
    >>> from replicate.theory.congruence_lmi import CongruenceProgram
    >>> F = np.zeros((2, 2, 1, 1)); F[0, 0], F[0, 1], F[1, 0], F[1, 1] = -3.0, 1.0, -1.0, -1.0
    >>> margin_program(CongruenceProgram.from_dense([F], [0.0])).nvar
    2
    """
    from replicate.theory.congruence_lmi import CongruenceProgram, Group

    m = program.n_scalars
    groups = [Group(C=g.C, terms=g.terms,
                    scalars={**g.scalars, m: np.broadcast_to(np.eye(g.size), g.C.shape).copy()})
              for g in program.groups]
    c = np.zeros(program.nvar + 1)
    c[-1] = -1.0
    return CongruenceProgram(program.variables, m + 1, groups, c)


def _slacks(program, theta):
    """``S_j = -F_j(theta)`` per group and their Cholesky factors (None if not > 0)."""
    S = [-(g.C + a) for g, a in zip(program.groups, program.apply(theta), strict=True)]
    try:
        return S, [np.linalg.cholesky(s) for s in S]
    except np.linalg.LinAlgError:
        return S, None


def interior(program, theta) -> bool:
    """Whether ``theta`` is strictly inside the set of ``program``: every ``-F_j(theta)``
    has a Cholesky factor (exact arithmetic on the data, no solver tolerance).

    >>> import numpy as np
    >>> from replicate.theory.congruence_lmi import CongruenceProgram
    >>> F = np.zeros((2, 2, 1, 1)); F[0, 0], F[0, 1], F[1, 0], F[1, 1] = -3.0, 1.0, -1.0, -1.0
    >>> prog = CongruenceProgram.from_dense([F], [0.0])
    >>> interior(prog, np.array([2.9])), interior(prog, np.array([3.0]))
    (True, False)
    """
    theta = np.asarray(theta, dtype=float)
    return bool(np.all(np.isfinite(theta)) and _slacks(program, theta)[1] is not None)


def _barrier(chol) -> float:
    return float(-2.0 * sum(np.log(np.diagonal(L, axis1=1, axis2=2)).sum() for L in chol))


def _inverse(chol):
    eye = [np.broadcast_to(np.eye(L.shape[-1]), L.shape) for L in chol]
    Linv = [np.linalg.solve(L, e) for L, e in zip(chol, eye, strict=True)]
    return [np.swapaxes(li, 1, 2) @ li for li in Linv]


def _newton(program, chol, label, theta, reg):
    """Gradient, Newton step, decrement and the ridge the factorisation needed at the point
    of ``chol``. Near the boundary (a starting point on a face of the set, e.g. X at x_min)
    ``H`` is definite but numerically singular; a tiny ridge on the diagonally scaled ``H``
    then still gives a descent direction. At the centre no ridge may be needed."""
    Sinv = _inverse(chol)
    grad = program.adjoint(Sinv) + reg * theta
    H = program.schur(Sinv) + reg * np.eye(theta.size)
    if not np.all(np.diag(H) > 0.0):  # a variable that enters no block: a flat direction
        raise SynthesisError(f"{label}: status 'not_unique': variables "
                             f"{np.flatnonzero(np.diag(H) <= 0.0).tolist()} enter no LMI (no "
                             "unique analytic centre)")
    d = np.sqrt(np.diag(H))
    Hs = H / d[:, None] / d[None, :]
    for ridge in (0.0, 1e-14, 1e-12, 1e-10, 1e-8):
        try:
            cho = sla.cho_factor(Hs + ridge * np.eye(H.shape[0]), lower=True)
            break
        except (np.linalg.LinAlgError, ValueError):
            continue
    else:
        raise SynthesisError(f"{label}: status 'not_unique': the barrier Hessian is singular "
                             "(the LMI set has no unique analytic centre)")
    step = -sla.cho_solve(cho, grad / d) / d
    return step, float(np.sqrt(max(-float(grad @ step), 0.0))), ridge


def _line_search(program, chol, step, theta, reg) -> float:
    """The exact minimiser over ``alpha`` of ``phi(theta + alpha step)``: with ``S = L L'``
    and ``mu_i`` the eigenvalues of ``L^-1 (G step) L^-T`` (all blocks), ``phi`` changes by
    ``-sum_i log(1 - alpha mu_i)``, a convex function on ``alpha < 1 / max mu`` minimised by
    a safeguarded 1-D Newton iteration."""
    mus = []
    for L, Gs in zip(chol, program.apply(step), strict=True):
        Li = np.linalg.inv(L)
        mus.append(np.linalg.eigvalsh(Li @ (Gs + np.swapaxes(Gs, 1, 2)) / 2.0
                                      @ np.swapaxes(Li, 1, 2)).ravel())
    mu = np.concatenate(mus)
    hi = 1.0 / mu.max() if mu.max() > 0 else np.inf
    a, lo = min(1.0, 0.5 * hi), 0.0
    tp, pp = float(theta @ step), float(step @ step)
    for _ in range(50):
        r = 1.0 - a * mu
        d1 = float((mu / r).sum()) + reg * (tp + a * pp)
        d2 = float((mu**2 / r**2).sum()) + reg * pp
        if abs(d1) <= 1e-12 * max(1.0, a * np.sqrt(d2)):
            break
        lo, top = (a, hi) if d1 < 0 else (lo, a)
        hi = min(hi, top) if d1 > 0 else hi
        nxt = a - d1 / d2
        a = nxt if lo < nxt < hi else 0.5 * (lo + (hi if np.isfinite(hi) else 2.0 * a + 1.0))
    return float(a)


# long: one damped-Newton loop; the line search and the stopping tests share its state
def analytic_centre(program, theta0, *, tol: float = DECREMENT_TOL, max_iter: int = 100,
                    reg: float = 0.0, label: str = "analytic centre"
                    ) -> tuple[np.ndarray, SolverInfo]:
    """The analytic centre of the LMI set of ``program`` from a strictly feasible ``theta0``.

    Parameters
    ----------
    program : CongruenceProgram
        The set ``F_j(theta) < 0``; its objective is not used.
    theta0 : ndarray (nvar,)
        A point with every ``F_j(theta0)`` negative definite.
    tol : float
        Newton decrement at which to stop (:data:`DECREMENT_TOL`).
    reg : float
        Adds ``reg ||theta||^2 / 2`` to the barrier: strictly convex even when ``G`` is not
        injective (a direction no block depends on then takes its smallest norm); 0 for the
        plain analytic centre.

    Returns
    -------
    theta, SolverInfo
        ``info.extra`` holds the final ``decrement`` and ``barrier``; status ``optimal``.

    Raises
    ------
    SynthesisError
        If ``theta0`` is not strictly feasible, the Hessian is singular (no unique centre),
        the iterates grow without bound (the set is unbounded) or ``max_iter`` is reached.
    """
    t0 = time.perf_counter()
    theta = np.array(theta0, dtype=float)
    _, chol = _slacks(program, theta)
    if chol is None:
        raise SynthesisError(f"{label}: status 'infeasible_start': the starting point is not "
                             "strictly inside the LMI set")
    phi, lam, it, lams = _barrier(chol) + 0.5 * reg * float(theta @ theta), np.inf, 0, []
    for it in range(1, max_iter + 1):
        step, lam, ridge = _newton(program, chol, label, theta, reg)
        lams.append(lam)
        if ridge == 0.0 and (lam <= tol or sum(v <= FLOOR_TOL for v in lams) > 4):
            break  # converged, or at the rounding floor (no more quadratic progress)
        alpha = _line_search(program, chol, step, theta, reg)
        trial = theta + alpha * step
        _, chol_t = _slacks(program, trial)
        while chol_t is None and alpha > 1e-12:  # only rounding can leave the set
            alpha *= 0.5
            trial = theta + alpha * step
            _, chol_t = _slacks(program, trial)
        if chol_t is None:
            raise SynthesisError(f"{label}: status 'numerical_error': no step stays inside "
                                 f"the set at Newton decrement {lam:.3g} (iteration {it})")
        theta, chol = trial, chol_t
        phi = _barrier(chol_t) + 0.5 * reg * float(theta @ theta)
        if not np.all(np.isfinite(theta)) or np.abs(theta).max() > 1e12:
            raise SynthesisError(f"{label}: status 'unbounded': the LMI set is unbounded (no "
                                 "analytic centre)")
    else:
        raise SynthesisError(f"{label}: status 'max_iterations' after {max_iter} Newton "
                             f"steps (decrement {lam:.3g} > {tol:.1g})")
    return theta, SolverInfo(solver="ANALYTIC_CENTRE", status="optimal", iterations=it,
                             solve_time_s=time.perf_counter() - t0,
                             extra={"decrement": lam, "barrier": phi, "build_time_s": 0.0,
                                    "decrements": lams})
