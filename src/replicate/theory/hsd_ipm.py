"""A homogeneous self-dual interior-point method for LMI programs with few variables.

Solves the conic pair

    (P)  min c'x  s.t.  G x + s = h,  s in K        (D)  max -h'z  s.t.  G'z + c = 0,  z in K

where ``K`` is a product of positive semidefinite cones, grouped as arrays of ``J`` blocks of
one size ``s`` (shape (J, s, s)). The LMI ``F0 + sum_v x_v F_v <= 0`` is ``G x = sum x_v F_v``,
``h = -F0``. The method is the homogeneous self-dual embedding of Andersen, Roos and Terlaky
as implemented in CVXOPT's ``conelp`` (L. Vandenberghe, "The CVXOPT linear and quadratic cone
program solvers", 2010, Sec. 7): Nesterov-Todd scaling, Mehrotra's predictor-corrector, and
the Newton system reduced to the ``nvar x nvar`` Schur complement ``H = G' (W^-1 . W^-1) G``
supplied by the problem (:meth:`~replicate.theory.congruence_lmi.CongruenceProgram.
schur`). The embedding certifies infeasibility: a returned status is one of

* ``optimal`` -- primal and dual residuals ``||Gx + s - h||`` and ``||G'z + c||``
  (infinity norms of the normalised iterate, relative to ``max(1, ||h|| + ||x|| + ||s||)``
  and ``max(1, ||c|| + ||x|| + ||z||)``, as Clarabel's) <= ``tol_feas``, and
  ``|pcost - dcost|`` <= ``tol_gap_abs`` or <= ``tol_gap_rel max(1, min(|pcost|, |dcost|))``;
* ``primal_infeasible`` / ``dual_infeasible`` -- a certificate ``z`` (``z >= 0``,
  ``||G'z|| <= tol_infeas (-h'z)``) or ``x`` (``||Gx + s|| <= tol_infeas (-c'x)``);
* ``optimal_inaccurate`` -- the iteration stalled (``numerical_error`` or ``max_iterations``
  below) at a point whose primal residual still meets ``tol_feas`` and whose dual residual
  and gap meet the reduced tolerances ``reduced_tol_feas``, ``reduced_tol_gap_abs`` /
  ``reduced_tol_gap_rel`` (Clarabel's ``AlmostSolved``, same defaults); the primal point,
  which carries the LMIs, is feasible, only its optimality is certified less tightly;
* ``max_iterations`` or ``numerical_error`` (a scaling or the Schur complement lost
  definiteness, or the step length collapsed).

The caller decides what a non-optimal status means (the X-N iteration raises
:class:`~replicate.core.errors.SynthesisError`). Robot-agnostic.

Examples
--------
>>> import numpy as np
>>> from replicate.theory.congruence_lmi import CongruenceProgram
>>> F = np.zeros((1, 2, 1, 1)); F[0, 0] = [[1.0]]; F[0, 1] = [[-1.0]]  # 1 - x <= 0
>>> res = solve(CongruenceProgram.from_dense([F], [1.0]))
>>> res.status, round(float(res.x[0]), 6)
('optimal', 1.0)
>>> F2 = np.zeros((1, 2, 1, 1)); F2[0, 1] = [[1.0]]  # and x <= 0: infeasible
>>> solve(CongruenceProgram.from_dense([F, F2], [1.0])).status
'primal_infeasible'
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

__all__ = ["IPMResult", "solve", "STATUSES"]

STATUSES = ("optimal", "optimal_inaccurate", "primal_infeasible", "dual_infeasible",
            "max_iterations", "numerical_error")


@dataclass
class IPMResult:
    """Outcome of :func:`solve`: ``x`` (primal), ``z`` (dual, per group) and the last
    residuals; ``x`` and ``z`` are the embedding's iterate divided by ``tau`` (for an
    infeasibility status, the unnormalised certificate)."""

    x: np.ndarray
    z: list
    status: str
    iterations: int
    pcost: float
    dcost: float
    gap: float
    pres: float
    dres: float
    solve_time_s: float
    history: list = field(default_factory=list)


class _NumericalError(Exception):
    pass


def _inner(a, b) -> float:
    return float(sum(np.einsum("jab,jab->", x, y) for x, y in zip(a, b, strict=True)))


def _amax(blocks) -> float:
    return max(float(np.abs(b).max(initial=0.0)) for b in blocks)


def _chol(blocks):
    try:
        return [np.linalg.cholesky(b) for b in blocks]
    except np.linalg.LinAlgError as exc:
        raise _NumericalError("a cone iterate lost positive definiteness") from exc


def _sym(a):
    return 0.5 * (a + np.swapaxes(a, -1, -2))


def _tr(a):
    return np.swapaxes(a, -1, -2)


class _Scaling:
    """Nesterov-Todd scaling per group: ``lambda = R' z R = R^-1 s R^-T`` diagonal.

    ``W(u) = R' u R`` scales ``z``, ``W^-T(u) = Rinv u Rinv'`` scales ``s``; the Schur
    complement needs ``Winv = (R R')^-1``.
    """

    def __init__(self, s, z) -> None:
        Ls, Lz = _chol(s), _chol(z)
        self.R, self.Rinv, self.lam = [], [], []
        for ls, lz in zip(Ls, Lz, strict=True):
            # lambda^2, U: eigen-decomposition of C C' with C = Lz' Ls (U Lambda V' its SVD);
            # near the central path the lambda of a block are balanced, so this is as accurate
            # as the SVD of C and twice as fast
            C = _tr(lz) @ ls
            lam2, U = np.linalg.eigh(C @ _tr(C))
            if not np.all(lam2 > 0):
                raise _NumericalError("singular scaling point")
            lam = np.sqrt(lam2)
            isq = 1.0 / np.sqrt(lam)
            self.R.append(ls @ (_tr(C) @ U) * (isq / lam)[:, None, :])  # Ls V Lambda^-1/2
            self.Rinv.append(isq[:, :, None] * (_tr(U) @ _tr(lz)))
            self.lam.append(lam)
        self.Winv = [_tr(r) @ r for r in self.Rinv]

    def s_from(self, u):
        """``W'(u) = R u R'``: a scaled s-direction in original coordinates."""
        return [r @ x @ _tr(r) for r, x in zip(self.R, u, strict=True)]

    def z_from(self, u):
        """``W^-1(u) = Rinv' u Rinv``: a scaled z-direction in original coordinates."""
        return [_tr(r) @ x @ r for r, x in zip(self.Rinv, u, strict=True)]

    def scale_s(self, u):
        """``W^-T(u) = Rinv u Rinv'``."""
        return [r @ x @ _tr(r) for r, x in zip(self.Rinv, u, strict=True)]

    def lam_solve(self, u):
        """``lambda \\ u``: ``X`` with ``(lambda X + X lambda) / 2 = u``."""
        return [2.0 * x / (lam[:, :, None] + lam[:, None, :]) for lam, x in
                zip(self.lam, u, strict=True)]

    def max_step(self, dirs, cap: float) -> float:
        """``min(cap, alpha_max)`` with ``alpha_max`` the largest ``alpha`` such that
        ``lambda + alpha d >= 0`` for every ``d`` of ``dirs``, exactly: a block whose
        Gershgorin or Frobenius lower bound of the smallest eigenvalue of
        ``lambda^-1/2 d lambda^-1/2`` is >= -1/cap cannot limit the step below ``cap``, so
        only the other blocks' eigenvalues are computed."""
        worst = -1.0 / cap
        for g, lam in enumerate(self.lam):
            isq = 1.0 / np.sqrt(lam)
            m = np.concatenate([isq[:, :, None] * d[g] * isq[:, None, :] for d in dirs])
            diag = np.diagonal(m, axis1=1, axis2=2)
            gersh = (diag + np.abs(diag) - np.abs(m).sum(axis=2)).min(axis=1)
            bound = np.maximum(gersh, -np.sqrt(np.einsum("jab,jab->j", m, m)))
            risky = bound < worst
            if risky.any():  # eigvalsh reads the lower triangle
                worst = min(worst, float(np.linalg.eigvalsh(m[risky])[:, 0].min()))
        return -1.0 / worst


def _factor(H: np.ndarray):
    """Cholesky factor of the diagonally scaled ``H`` and the ridge it needed: a tiny one if
    ``H`` is not numerically definite (:meth:`_Schur.solve` then refines)."""
    d = np.sqrt(np.clip(np.diag(H), 1e-300, None))
    Hs = H / d[:, None] / d[None, :]
    for ridge in (0.0, 1e-13, 1e-11, 1e-9):
        try:
            return d, sla.cho_factor(Hs + ridge * np.eye(H.shape[0]), lower=True), ridge
        except (np.linalg.LinAlgError, ValueError):
            continue
    raise _NumericalError("the Schur complement is not positive definite")


class _Schur:
    """The reduced Newton system for one scaling, in scaled form (as CVXOPT's ``conelp``).

    ``G' dz = r1`` and ``G dx - W'W dz = r2`` with ``dzs = W dz``, ``r2s = W^-T r2``:
    ``Gs' dzs = r1``, ``Gs dx - dzs = r2s`` for ``Gs = W^-T G``, so
    ``H dx = r1 + Gs' r2s`` (``H = Gs' Gs``) and ``dzs = Gs dx - r2s``.
    """

    def __init__(self, problem, scaling) -> None:
        self.problem, self.W = problem, scaling
        self.d, self.cho, self.ridge = _factor(problem.schur(scaling.Winv))

    def _h(self, r):
        return sla.cho_solve(self.cho, r / self.d) / self.d

    def solve(self, r1, r2s):
        """(dx, dzs) from ``r1`` and the scaled ``r2s``; one refinement step when the
        factorisation needed a ridge."""
        P, W = self.problem, self.W
        dx = self._h(r1 + P.adjoint(W.z_from(r2s)))
        dzs = [a - b for a, b in zip(W.scale_s(P.apply(dx)), r2s, strict=True)]
        if self.ridge > 0:
            cx = self._h(r1 - P.adjoint(W.z_from(dzs)))
            dzs = [a + b for a, b in zip(dzs, W.scale_s(P.apply(cx)), strict=True)]
            dx = dx + cx
        return dx, [_sym(b) for b in dzs]


def _eye_like(blocks):
    return [np.broadcast_to(np.eye(b.shape[-1]), b.shape).copy() for b in blocks]


def _min_eig(blocks) -> float:
    return min(float(np.linalg.eigvalsh(b)[:, 0].min()) for b in blocks)


class _Identity:
    """The scaling ``W = I`` of the starting point."""

    def __init__(self, h) -> None:
        self.Winv = _eye_like(h)

    def z_from(self, u):
        return u

    scale_s = z_from


def _start(problem):
    """CVXOPT's starting point: least-squares x, least-norm z, shifted into the cones."""
    h = problem.h
    unused = np.flatnonzero(np.diag(problem.schur(_Identity(h).Winv)) <= 0.0)
    if unused.size:
        raise _NumericalError(f"variables {unused.tolist()} appear in no LMI")
    try:
        K = _Schur(problem, _Identity(h))
    except _NumericalError as exc:
        raise _NumericalError("G has dependent columns (G'G is singular)") from exc
    zeros = [np.zeros_like(b) for b in h]
    x, _ = K.solve(np.zeros(problem.nvar), [-b for b in h])  # min ||G x - h||
    s = [b - g for b, g in zip(h, problem.apply(x), strict=True)]
    _, z = K.solve(-problem.c, zeros)  # min ||z|| s.t. G'z = -c
    for blocks in (s, z):
        shift = -_min_eig(blocks)
        if shift >= -1e-8 * max(1.0, np.sqrt(_inner(blocks, blocks))):
            for b in blocks:
                b += (1.0 + shift) * np.eye(b.shape[-1])
    return x, s, z


def _certificate(hz, cx, Gz, s, Gx, tol) -> str | None:
    """An infeasibility certificate at the (unnormalised) iterate: ``z`` with
    ``||G'z|| <= tol (-h'z)`` or ``x`` with ``||Gx + s|| <= tol (-c'x)``."""
    if hz < 0 and float(np.abs(Gz).max()) <= tol * -hz:
        return "primal_infeasible"
    if cx < 0 and _amax([a + g for a, g in zip(s, Gx, strict=True)]) <= tol * -cx:
        return "dual_infeasible"
    return None


@dataclass
class _Point:
    """The embedding's iterate ``(x, s, z, tau, kappa)``."""

    x: np.ndarray
    s: list
    z: list
    tau: float = 1.0
    kappa: float = 1.0


def _direction(P, pt, W, K, first, res, sigma, corr_s, corr_tk, cap):
    """Newton direction of the embedding with centring ``sigma`` and correctors."""
    x1, z1s, den, hs, rzs = first
    rx, _, rt, mu = res
    lam_rc = W.lam_solve([
        (sigma * mu - lam**2)[:, :, None] * np.eye(lam.shape[1]) - cs
        for lam, cs in zip(W.lam, corr_s, strict=True)])
    r2s = [-(1 - sigma) * a - b for a, b in zip(rzs, lam_rc, strict=True)]
    x2, z2s = K.solve(-(1 - sigma) * rx, r2s)
    rk = -pt.tau * pt.kappa + sigma * mu - corr_tk
    dt = (-(1 - sigma) * rt - float(P.c @ x2) - _inner(hs, z2s) - rk / pt.tau) / den
    dzs = [a + dt * b for a, b in zip(z2s, z1s, strict=True)]
    dss = [a - b for a, b in zip(lam_rc, dzs, strict=True)]
    dk = (rk - pt.kappa * dt) / pt.tau
    amax = min(W.max_step((dss, dzs), cap), -pt.tau / dt if dt < 0 else np.inf,
               -pt.kappa / dk if dk < 0 else np.inf)
    return x2 + dt * x1, dss, dzs, dt, dk, amax


def _step(P, pt: _Point, res, step: float) -> _Point:
    """One predictor-corrector step (Mehrotra) from ``pt``."""
    W = _Scaling(pt.s, pt.z)
    K = _Schur(P, W)
    hs = W.scale_s(P.h)
    x1, z1s = K.solve(-P.c, hs)
    den = -_inner(z1s, z1s) - pt.kappa / pt.tau  # = c'x1 + h'z1 - kappa / tau < 0
    first = (x1, z1s, den, hs, W.scale_s(res[1]))
    zeros = [np.zeros_like(b) for b in pt.s]
    _, dssa, dzsa, dta, dka, amax = _direction(P, pt, W, K, first, res, 0.0, zeros, 0.0, 1.0)
    sigma = (1.0 - min(1.0, amax)) ** 3
    corr = [_sym(a @ b) for a, b in zip(dssa, dzsa, strict=True)]
    dx, dss, dzs, dt, dk, amax = _direction(P, pt, W, K, first, res, sigma, corr, dta * dka,
                                            1.0 / step)
    alpha = min(1.0, step * amax)
    if alpha < 1e-10:
        raise _NumericalError(f"step length {alpha:.2e}")
    return _Point(
        x=pt.x + alpha * dx,
        s=[_sym(a + alpha * d) for a, d in zip(pt.s, W.s_from(dss), strict=True)],
        z=[_sym(a + alpha * d) for a, d in zip(pt.z, W.z_from(dzs), strict=True)],
        tau=pt.tau + alpha * dt, kappa=pt.kappa + alpha * dk)


def _almost_solved(info: dict, tol_feas, tol_dual, tol_gap_abs, tol_gap_rel) -> bool:
    """The last normalised iterate: primal residual within ``tol_feas``, dual residual and
    gap within the reduced tolerances (``optimal_inaccurate``)."""
    if not info:
        return False
    gap_abs = abs(info["pcost"] - info["dcost"])
    gap_rel = gap_abs / max(1.0, min(abs(info["pcost"]), abs(info["dcost"])))
    return bool(info["pres"] <= tol_feas and info["dres"] <= tol_dual
                and (gap_abs <= tol_gap_abs or gap_rel <= tol_gap_rel))


# long: one homogeneous self-dual iteration loop; its stopping tests share the iterate's state
def solve(problem, *, tol_gap_abs: float = 1e-7, tol_gap_rel: float = 1e-6,
          tol_feas: float = 1e-7, tol_infeas: float = 1e-8, max_iter: int = 100,
          reduced_tol_feas: float = 1e-4, reduced_tol_gap_abs: float = 5e-5,
          reduced_tol_gap_rel: float = 5e-5, step: float = 0.99,
          keep_history: bool = False) -> IPMResult:
    """Solve the conic pair of the module docstring for ``problem``.

    ``problem`` provides ``nvar``, ``c``, ``h`` (list of (J, s, s)), ``apply(x)`` (``G x``,
    list), ``adjoint(Z)`` (``G' Z``, vector) and ``schur(Winv)`` (``G' (Winv . Winv) G``).
    """
    t0 = time.perf_counter()
    c, h = np.asarray(problem.c, dtype=float), problem.h
    nu = sum(b.shape[0] * b.shape[-1] for b in h)
    cmax, hmax = float(np.abs(c).max(initial=0.0)), _amax(h)
    hist: list[dict] = []
    status, it, info, normalised = "max_iterations", 0, {}, True
    pt = _Point(np.zeros(problem.nvar), _eye_like(h), _eye_like(h))
    try:
        pt = _Point(*_start(problem))
        for it in range(max_iter + 1):
            Gx, Gz = problem.apply(pt.x), problem.adjoint(pt.z)
            hz, cx = _inner(h, pt.z), float(c @ pt.x)
            rx = Gz + c * pt.tau
            rz = [a + g - b * pt.tau for a, g, b in zip(pt.s, Gx, h, strict=True)]
            rt = pt.kappa + cx + hz
            mu = (_inner(pt.s, pt.z) + pt.tau * pt.kappa) / (nu + 1)
            tau = pt.tau
            certificate = _certificate(hz, cx, Gz, pt.s, Gx, tol_infeas)
            if not tau > 1e-100 * max(1.0, pt.kappa):  # tau vanishes: no normalised point
                status = certificate or "numerical_error"
                hist.append({"iteration": it, "error": f"tau = {tau:.3g}"})
                normalised = False  # info belongs to the previous point: no fallback
                break
            pcost, dcost = cx / tau, -hz / tau
            nx = float(np.abs(pt.x).max(initial=0.0)) / tau
            info = {"pcost": pcost, "dcost": dcost, "gap": _inner(pt.s, pt.z) / tau / tau,
                    "pres": _amax(rz) / tau / max(1.0, hmax + nx + _amax(pt.s) / tau),
                    "dres": float(np.abs(rx).max()) / tau / max(1.0, cmax + nx
                                                              + _amax(pt.z) / tau)}
            gap_abs = abs(pcost - dcost)
            gap_rel = gap_abs / max(1.0, min(abs(pcost), abs(dcost)))
            if keep_history:
                hist.append({"iteration": it, **info, "tau": tau, "kappa": pt.kappa})
            if info["pres"] <= tol_feas and info["dres"] <= tol_feas and (
                    gap_abs <= tol_gap_abs or gap_rel <= tol_gap_rel):
                status = "optimal"
                break
            if certificate:
                status = certificate
                break
            if it == max_iter:
                break
            pt = _step(problem, pt, (rx, rz, rt, mu), step)
    except _NumericalError as exc:
        status = "numerical_error"
        hist.append({"iteration": it, "error": str(exc)})
    if normalised and status in ("numerical_error", "max_iterations") and _almost_solved(
            info, tol_feas, reduced_tol_feas, reduced_tol_gap_abs, reduced_tol_gap_rel):
        hist.append({"iteration": it, "stalled": status})
        status = "optimal_inaccurate"
    return _result(pt, status, it, info, time.perf_counter() - t0, hist)


def _result(pt, status: str, iterations: int, info: dict, seconds: float,
            hist: list) -> IPMResult:
    """The :class:`IPMResult` of the last point (normalised by tau unless it is an
    infeasibility certificate)."""
    scale = 1.0 if status in ("primal_infeasible", "dual_infeasible") else 1.0 / pt.tau
    return IPMResult(x=pt.x * scale, z=[b * scale for b in pt.z], status=status,
                     iterations=iterations, pcost=info.get("pcost", np.nan),
                     dcost=info.get("dcost", np.nan), gap=info.get("gap", np.nan),
                     pres=info.get("pres", np.nan), dres=info.get("dres", np.nan),
                     solve_time_s=seconds, history=hist)
