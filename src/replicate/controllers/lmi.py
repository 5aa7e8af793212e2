"""Gridded parameter-dependent LMIs of Theorem IV.1 (Section IV) and their solution.

This module is robot-agnostic. It holds

* :class:`Basis` -- the C^1 basis functions ``f_i(rho)`` of ``X(rho) = sum f_i X_i`` and
  ``g_i(rho)`` of ``N(rho)``, with their gradients (for the rate term of ``E(rho)``);
* :func:`grid_points`, :func:`rate_vertices` and :func:`null_rows` (the row vectors
  ``r(rho)`` with ``r(rho) x = 0`` that build ``N(rho) = sum g_i N_i r(rho)``);
* :class:`LPVModel` -- the quasi-LPV model (11) with constant ``B1, B2, C1, C2`` and a
  callable ``A(rho)`` returning one or several frozen matrices (e.g. velocity vertices);
* :func:`lmi12` -- the matrix of LMI (12) evaluated, batched, at points, rate vertices and
  A-vertices, for given ``X(rho)``, ``dX/drho``, ``N(rho)`` and ``gamma^2``;
* :class:`AffineLMIProgram` -- ``min c'theta s.t. F_j(theta) <= 0`` in cvxpy, built once with
  sparse :class:`cvxpy.Parameter` coefficient matrices and *batched* PSD constraints, so the
  X-N iteration re-solves without re-canonicalising;
* :func:`xn_synthesis` -- steps 1-3 of the X-N iteration plus a final back-off/centring solve;
* :func:`certificate` -- a posteriori check of LMI (12) at arbitrary points.

Conventions: ``x`` has ``n`` states, ``w`` has ``p`` inputs, ``u`` has ``s`` inputs and ``z1``
has ``q`` rows; LMI (12) has size ``n + q + p``. All quantities are in SI units (rad, rad/s).

Examples
--------
>>> import numpy as np
>>> b, dropped = Basis.from_names(["one", "cos_rho1", "cos_rho1"], m=2)
>>> b.names, dropped
(('one', 'cos_rho1'), ['cos_rho1'])
>>> b.values(np.zeros((1, 2))).tolist()
[[1.0, 1.0]]
>>> grid_points(np.array([[-1.0, 1.0], [0.0, 2.0]]), 3).shape
(9, 2)
>>> rate_vertices(np.array([-1.0, -2.0]), np.array([1.0, 2.0])).tolist()
[[-1.0, -2.0], [-1.0, 2.0], [1.0, -2.0], [1.0, 2.0]]
"""

from __future__ import annotations

import itertools
import re
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial

import numpy as np

from replicate.controllers.base import SolverInfo, SynthesisError

__all__ = [
    "Basis",
    "grid_points",
    "rate_vertices",
    "null_rows",
    "LPVModel",
    "lmi12",
    "AffineLMIProgram",
    "XNResult",
    "xn_synthesis",
    "certificate",
    "Certificate",
]

_BASIS_RE = re.compile(r"^(?:one|(cos|sin)_rho([1-9][0-9]*))$")


# --------------------------------------------------------------------------- bases
@dataclass(frozen=True)
class Basis:
    """Scalar C^1 basis functions of the scheduling vector ``rho`` (Section IV).

    Names: ``one`` (f = 1), ``cos_rhoK`` (f = cos rho_K) and ``sin_rhoK`` (f = sin rho_K),
    with ``K`` 1-based. ``rho`` is in rad (or rad/s for a velocity parameter).

    >>> b = Basis(("one", "sin_rho2"), m=2)
    >>> b.gradients(np.array([[0.0, 0.0]]))[0].tolist()
    [[0.0, 0.0], [0.0, 1.0]]
    """

    names: tuple[str, ...]
    m: int

    def __post_init__(self) -> None:
        if not self.names:
            raise ValueError("basis = []: at least one basis function is needed")
        for name in self.names:
            mt = _BASIS_RE.match(str(name))
            if mt is None:
                raise ValueError(
                    f"basis function {name!r}: unknown; expected 'one', 'cos_rhoK' or 'sin_rhoK'"
                )
            if mt.group(2) is not None and not 1 <= int(mt.group(2)) <= self.m:
                raise ValueError(
                    f"basis function {name!r}: rho index must be in 1..{self.m} (m = {self.m})"
                )
        if len(set(self.names)) != len(self.names):
            raise ValueError(f"basis = {list(self.names)}: duplicate functions are linearly "
                             "dependent; use Basis.from_names to drop them")

    @classmethod
    def from_names(cls, names: Sequence[str], m: int) -> tuple[Basis, list[str]]:
        """Build a basis, dropping repeated names (linearly dependent); return the dropped."""
        kept: list[str] = []
        dropped: list[str] = []
        for name in names:
            (dropped if name in kept else kept).append(str(name))
        return cls(tuple(kept), m), dropped

    def __len__(self) -> int:
        return len(self.names)

    def _parts(self):
        for name in self.names:
            mt = _BASIS_RE.match(name)
            yield (None, -1) if mt.group(1) is None else (mt.group(1), int(mt.group(2)) - 1)

    def values(self, rho) -> np.ndarray:
        """``f_i(rho_k)`` for points ``rho`` of shape (K, m); returns (K, M)."""
        rho = np.atleast_2d(np.asarray(rho, dtype=float))
        out = np.empty((rho.shape[0], len(self)))
        for i, (kind, d) in enumerate(self._parts()):
            out[:, i] = 1.0 if kind is None else (np.cos if kind == "cos" else np.sin)(rho[:, d])
        return out

    def gradients(self, rho) -> np.ndarray:
        """``d f_i / d rho_j`` at points (K, m); returns (K, M, m)."""
        rho = np.atleast_2d(np.asarray(rho, dtype=float))
        out = np.zeros((rho.shape[0], len(self), self.m))
        for i, (kind, d) in enumerate(self._parts()):
            if kind == "cos":
                out[:, i, d] = -np.sin(rho[:, d])
            elif kind == "sin":
                out[:, i, d] = np.cos(rho[:, d])
        return out


def grid_points(box, L: int) -> np.ndarray:
    """Tensor grid of ``L`` equally spaced points per dimension of ``box`` (m, 2).

    Returns (L^m, m), the last dimension varying fastest. Endpoints are included.
    """
    box = np.asarray(box, dtype=float)
    if box.ndim != 2 or box.shape[1] != 2:
        raise ValueError(f"box = {box.tolist()}: expected one [lower, upper] pair per parameter")
    if isinstance(L, bool) or not isinstance(L, int | np.integer) or L < 2:
        raise ValueError(f"L = {L!r}: the grid needs an integer L >= 2 points per dimension")
    if not np.all(box[:, 0] < box[:, 1]):
        raise ValueError(f"box = {box.tolist()}: every lower bound must be below its upper bound")
    axes = [np.linspace(lo, hi, int(L)) for lo, hi in box]
    return np.array(list(itertools.product(*axes)), dtype=float).reshape(-1, len(axes))


def rate_vertices(lower, upper) -> np.ndarray:
    """Every combination of lower/upper rate bounds: (2^m, m) (the sum in E(rho), eq. (12))."""
    lower = np.asarray(lower, dtype=float).ravel()
    upper = np.asarray(upper, dtype=float).ravel()
    if lower.shape != upper.shape or np.any(lower > upper):
        raise ValueError(f"rate bounds lower = {lower.tolist()}, upper = {upper.tolist()}: "
                         "need one pair per parameter with lower <= upper")
    return np.array(list(itertools.product(*zip(lower, upper, strict=True))), dtype=float)


def null_rows(rho, sched_state: Sequence[int | None], n: int) -> np.ndarray:
    """Row vectors ``r_p(rho)`` with ``r_p(rho) x = 0`` whenever ``x[sched_state[i]] = rho_i``.

    For every pair ``a < b`` of parameters that are state components (``sched_state`` not
    None), ``r[sched_state[a]] = -rho_b`` and ``r[sched_state[b]] = rho_a``, so
    ``r x = -rho_b rho_a + rho_a rho_b = 0``. This is the paper's ``[-x4 -x3 x2 x1]``
    construction restricted to the scheduled states (the printed ``[-q~' dq~']`` uses
    states outside ``rho`` and cannot be evaluated on a rho-grid).

    Returns (K, P, n) with ``P`` the number of pairs (0 when fewer than two parameters are
    states).

    >>> r = null_rows(np.array([[0.5, -0.25]]), [3, 1], 4)
    >>> x = np.array([7.0, -0.25, 3.0, 0.5]); float(r[0, 0] @ x)
    0.0
    """
    rho = np.atleast_2d(np.asarray(rho, dtype=float))
    idx = [i for i, s in enumerate(sched_state) if s is not None]
    pairs = list(itertools.combinations(idx, 2))
    out = np.zeros((rho.shape[0], len(pairs), n))
    for p, (a, b) in enumerate(pairs):
        out[:, p, sched_state[a]] = -rho[:, b]
        out[:, p, sched_state[b]] = rho[:, a]
    return out


# --------------------------------------------------------------------------- model
@dataclass
class LPVModel:
    """Quasi-LPV model (11) with ``D11 = D12 = D21 = 0`` and ``D22 = I``.

    Parameters
    ----------
    A_of : callable
        ``A_of(rho) -> (V, n, n)``: the frozen ``A(rho)`` at one point (``rho`` of shape
        (m,)); ``V > 1`` lists vertices of a polytope the LMI must hold on (e.g. velocities).
    B1, B2, C1, C2 : ndarray
        Constant matrices of (11): (n, p), (n, s), (q, n), (s, n).
    box : ndarray (m, 2)
        The compact set P of rho (rad, rad/s).
    rate_lower, rate_upper : ndarray (m,)
        Bounds of rho-dot.
    fbasis, gbasis : Basis
        Bases of X(rho) and N(rho).
    sched_state : tuple
        State index of each rho component (None if rho_i is not a state); used by N(rho).
    """

    A_of: Callable[[np.ndarray], np.ndarray]
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    box: np.ndarray
    rate_lower: np.ndarray
    rate_upper: np.ndarray
    fbasis: Basis
    gbasis: Basis
    sched_state: tuple = ()

    def __post_init__(self) -> None:
        self.B1 = np.atleast_2d(np.asarray(self.B1, dtype=float))
        self.B2 = np.atleast_2d(np.asarray(self.B2, dtype=float))
        self.C1 = np.atleast_2d(np.asarray(self.C1, dtype=float))
        self.C2 = np.atleast_2d(np.asarray(self.C2, dtype=float))
        self.box = np.asarray(self.box, dtype=float).reshape(-1, 2)
        n = self.n
        if self.B2.shape[0] != n or self.C1.shape[1] != n or self.C2.shape != (self.s, n):
            raise ValueError(
                f"LPV model: inconsistent shapes B1 {self.B1.shape}, B2 {self.B2.shape}, "
                f"C1 {self.C1.shape}, C2 {self.C2.shape}"
            )
        if self.fbasis.m != self.m or self.gbasis.m != self.m:
            raise ValueError("LPV model: the bases must be functions of the m parameters")
        if not self.sched_state:
            self.sched_state = (None,) * self.m
        if len(self.sched_state) != self.m:
            raise ValueError(f"sched_state = {self.sched_state}: needs one entry per parameter")
        self.rates = rate_vertices(self.rate_lower, self.rate_upper)
        if self.rates.shape[1] != self.m:
            raise ValueError(f"rate bounds: {self.rates.shape[1]} given for m = {self.m}")

    @property
    def n(self) -> int:
        return self.B1.shape[0]

    @property
    def m(self) -> int:
        return self.box.shape[0]

    @property
    def s(self) -> int:
        return self.B2.shape[1]

    @property
    def n_pairs(self) -> int:
        k = sum(1 for s in self.sched_state if s is not None)
        return k * (k - 1) // 2

    def frozen_A(self, rho) -> np.ndarray:
        """``A(rho_k)`` at points (K, m): (K, V, n, n)."""
        rho = np.atleast_2d(np.asarray(rho, dtype=float))
        out = np.array([np.asarray(self.A_of(r), dtype=float) for r in rho])
        if out.ndim == 3:
            out = out[:, None]
        return out

    def at(self, rho) -> PointData:
        """Everything LMI (12) needs at points ``rho`` (K, m)."""
        rho = np.atleast_2d(np.asarray(rho, dtype=float))
        A = self.frozen_A(rho)
        Ahat = A - (self.B2 @ self.C2)[None, None]
        return PointData(
            rho=rho,
            Ahat=Ahat,
            f=self.fbasis.values(rho),
            df=self.fbasis.gradients(rho),
            g=self.gbasis.values(rho),
            r=null_rows(rho, self.sched_state, self.n),
        )

    def gain(self, X) -> np.ndarray:
        """State-feedback gain ``K = B2' X^-1 + C2`` of eq. (13) (transpose restored)."""
        X = np.asarray(X, dtype=float)
        return np.swapaxes(np.linalg.solve(X, self.B2), -1, -2) + self.C2


@dataclass
class PointData:
    """Model data of LMI (12) at K points: basis values, frozen Ahat, null rows."""

    rho: np.ndarray  # (K, m)
    Ahat: np.ndarray  # (K, V, n, n)
    f: np.ndarray  # (K, M)
    df: np.ndarray  # (K, M, m)
    g: np.ndarray  # (K, Q)
    r: np.ndarray  # (K, P, n)


def x_of(pts: PointData, Xc) -> tuple[np.ndarray, np.ndarray]:
    """``X(rho_k)`` and ``dX/drho_j`` from coefficients ``Xc`` (..., M, n, n).

    Returns (..., K, n, n) and (..., K, m, n, n).
    """
    Xc = np.asarray(Xc, dtype=float)
    X = np.einsum("ki,...iab->...kab", pts.f, Xc)
    dX = np.einsum("kid,...iab->...kdab", pts.df, Xc)
    return X, dX


def n_of(pts: PointData, Nc) -> np.ndarray:
    """``N(rho_k) = sum_i g_i(rho_k) sum_p N_ip r_p(rho_k)`` from ``Nc`` (..., Q, P, n)."""
    return np.einsum("kq,...qpa,kpb->...kab", pts.g, np.asarray(Nc, dtype=float), pts.r)


def lmi12(model: LPVModel, pts: PointData, X, dX, N, gamma2) -> np.ndarray:
    """The matrix of LMI (12), batched.

    ``E = -sum_i nu_i dX/drho_i - B2 B2' + (Ahat + N) X + X (Ahat + N)'`` and
    ``[[E, X C1', B1], [C1 X, -I, 0], [B1', 0, -gamma^2 I]]`` for every point ``k``,
    A-vertex ``v`` and rate vertex ``r``.

    Parameters
    ----------
    X : (..., K, n, n);  dX : (..., K, m, n, n);  N : (..., K, n, n);  gamma2 : (...,)

    Returns
    -------
    ndarray (..., K, V, R, n+q+p, n+q+p)
    """
    X = np.asarray(X, dtype=float)
    lead = X.shape[:-3]
    n, q, p = model.n, model.C1.shape[0], model.B1.shape[1]
    AN = pts.Ahat + np.asarray(N, dtype=float)[..., :, None, :, :]  # (..., K, V, n, n)
    AX = AN @ X[..., :, None, :, :]
    rate = np.einsum("rd,...kdab->...krab", model.rates, dX)  # (..., K, R, n, n)
    E = (AX + np.swapaxes(AX, -1, -2))[..., :, :, None, :, :] - rate[..., :, None, :, :, :]
    E = E - (model.B2 @ model.B2.T)
    K, V, R = E.shape[-5], E.shape[-4], E.shape[-3]
    size = n + q + p
    F = np.zeros((*lead, K, V, R, size, size))
    F[..., :n, :n] = E
    XC = X @ model.C1.T  # (..., K, n, q)
    F[..., :n, n : n + q] = XC[..., :, None, None, :, :]
    F[..., n : n + q, :n] = np.swapaxes(XC, -1, -2)[..., :, None, None, :, :]
    F[..., n : n + q, n : n + q] = -np.eye(q)
    F[..., :n, n + q :] = model.B1
    F[..., n + q :, :n] = model.B1.T
    g2 = np.asarray(gamma2, dtype=float).reshape(*lead, 1, 1, 1, 1, 1)
    F[..., n + q :, n + q :] = -g2 * np.eye(p)
    return F


# --------------------------------------------------------------------------- program
def _sym_units(n: int) -> np.ndarray:
    """Unit symmetric matrices for the upper-triangle free entries: (n(n+1)/2, n, n)."""
    iu = np.triu_indices(n)
    E = np.zeros((len(iu[0]), n, n))
    t = np.arange(len(iu[0]))
    E[t, iu[0], iu[1]] = 1.0
    E[t, iu[1], iu[0]] = 1.0
    return E


@dataclass
class _Group:
    size: int
    count: int
    rows: np.ndarray
    cols: np.ndarray
    G: object = None
    g: object = None


class AffineLMIProgram:
    """``min c' theta`` subject to groups of LMIs ``F0 + sum_v theta_v F_v <= 0``, in cvxpy.

    Each group holds ``J`` matrices of one size ``s`` and is given as an array
    ``F`` of shape (J, nvar + 1, s, s): index 0 is the constant term, index ``v + 1`` the
    coefficient of ``theta_v``. The coefficients enter the cvxpy problem as a *sparse*
    :class:`cvxpy.Parameter` (pattern fixed at construction) and each group is one batched
    PSD constraint, so :meth:`solve` with new coefficients re-uses the compiled problem
    (DPP) instead of rebuilding it.

    Parameters
    ----------
    patterns : list of ndarray
        Per group, a boolean (J, nvar, s, s) mask of entries that may be non-zero in any
        update (the union of every coefficient array that will be passed).
    c : ndarray (nvar,)
        Objective.
    """

    def __init__(self, patterns: Sequence[np.ndarray], c: np.ndarray) -> None:
        import cvxpy as cp

        t0 = time.perf_counter()
        self.nvar = int(np.asarray(c).size)
        self.theta = cp.Variable(self.nvar, name="theta")
        self.groups: list[_Group] = []
        cons = []
        for mask in patterns:
            J, nv, s, s2 = mask.shape
            if nv != self.nvar or s != s2:
                raise ValueError(f"LMI group pattern of shape {mask.shape} for nvar = {self.nvar}")
            flat = mask.transpose(0, 2, 3, 1).reshape(J * s * s, nv)
            rows, cols = np.nonzero(flat)
            grp = _Group(size=s, count=J, rows=rows, cols=cols)
            grp.G = cp.Parameter((J * s * s, nv), sparsity=(rows, cols))
            grp.g = cp.Parameter(J * s * s)
            expr = cp.reshape(grp.G @ self.theta + grp.g, (J, s, s), order="C")
            cons.append(expr << 0)
            self.groups.append(grp)
        self.problem = cp.Problem(cp.Minimize(np.asarray(c, dtype=float) @ self.theta), cons)
        self.build_time_s = time.perf_counter() - t0

    def solve(self, coefficients: Sequence[np.ndarray], solver: str, options: dict | None = None,
              *, label: str = "") -> tuple[np.ndarray, SolverInfo]:
        """Solve with coefficient arrays (J, nvar + 1, s, s) per group.

        Raises
        ------
        SynthesisError
            If the status is not ``optimal`` (infeasible, unbounded, inaccurate, error).
        """
        import cvxpy as cp
        import scipy.sparse as sp

        t0 = time.perf_counter()
        for grp, F in zip(self.groups, coefficients, strict=True):
            J, nv1, s, _ = F.shape
            if (J, s) != (grp.count, grp.size) or nv1 != self.nvar + 1:
                raise ValueError(f"LMI group of shape {F.shape}: expected "
                                 f"({grp.count}, {self.nvar + 1}, {grp.size}, {grp.size})")
            flat = F[:, 1:].transpose(0, 2, 3, 1).reshape(J * s * s, self.nvar)
            outside = flat.copy()
            outside[grp.rows, grp.cols] = 0.0
            if np.any(outside != 0.0):
                raise ValueError("LMI coefficients outside the pattern fixed at construction")
            grp.G.value_sparse = sp.coo_array(
                (flat[grp.rows, grp.cols], (grp.rows, grp.cols)), shape=flat.shape
            )
            grp.g.value = F[:, 0].reshape(-1)
        opts = dict(options or {})
        t1 = time.perf_counter()
        try:
            with warnings.catch_warnings():
                # cvxpy reads the sparse parameters densely once per solve and warns about
                # inaccurate solutions; the status is checked (and raised) below
                warnings.simplefilter("ignore", RuntimeWarning)
                warnings.simplefilter("ignore", UserWarning)
                self.problem.solve(solver=solver, **opts)
        except cp.error.SolverError as exc:
            raise SynthesisError(
                f"{label}: solver {solver} failed ({exc}); settings {opts}"
            ) from exc
        t2 = time.perf_counter()
        stats = self.problem.solver_stats
        solve_time = float(stats.solve_time) if stats.solve_time is not None else t2 - t1
        info = SolverInfo(
            solver=solver,
            status=str(self.problem.status),
            iterations=int(stats.num_iters or 0),
            solve_time_s=solve_time,
            setup_time_s=float(stats.setup_time or 0.0),
            extra={"wall_time_s": t2 - t0, "build_time_s": (t1 - t0) + max(t2 - t1 - solve_time,
                                                                             0.0)},
        )
        if self.problem.status != cp.OPTIMAL or self.theta.value is None:
            raise SynthesisError(
                f"{label}: solver {solver} returned status {self.problem.status!r} "
                f"(objective {self.problem.value}); settings {opts}"
            )
        return np.array(self.theta.value, dtype=float), info


# --------------------------------------------------------------------------- X-N iteration
@dataclass
class XNResult:
    """Outcome of :func:`xn_synthesis` (SI units).

    ``Xc`` (M, n, n) and ``Nc`` (Q, P, n) are the coefficient matrices; ``gamma`` is the
    level certified on the grid for them (after back-off), ``gamma_opt`` the best level of
    the X-N iteration, ``margin`` = -(largest eigenvalue of (12)) over the design grid at
    ``gamma``; ``history`` lists every solve.
    """

    Xc: np.ndarray
    Nc: np.ndarray
    gamma: float
    gamma_opt: float
    margin: float
    history: list = field(default_factory=list)
    solver_infos: list = field(default_factory=list)
    n_lmis: int = 0


def _x_step_arrays(model, pts, Nc, x_min, margin, n_sym):
    """Coefficient arrays of step 1 (variables: X_i upper entries, gamma^2)."""
    M, n = len(model.fbasis), model.n
    nvar = M * n_sym + 1
    Xb = np.zeros((nvar + 1, M, n, n))
    units = _sym_units(n)
    for i in range(M):
        Xb[1 + i * n_sym : 1 + (i + 1) * n_sym, i] = units
    g2 = np.zeros(nvar + 1)
    g2[nvar] = 1.0
    Nb = np.broadcast_to(Nc, (nvar + 1, *Nc.shape))
    X, dX = x_of(pts, Xb)
    N = n_of(pts, Nb)  # N is data here (the same in every evaluation)
    F = _affine_from_batch(lmi12(model, pts, X, dX, N, g2))  # (nvar+1, K, V, R, s, s)
    s = F.shape[-1]
    F = F.reshape(nvar + 1, -1, s, s).swapaxes(0, 1)
    F[:, 0] += margin * np.eye(s)
    FX = -X.swapaxes(0, 1).copy()  # (K, nvar+1, n, n): -X(rho_k) + x_min I <= 0
    FX[:, 0] += x_min * np.eye(n)
    return [F, FX], nvar


def _affine_from_batch(F):
    """Batch evaluated at theta = 0 and unit vectors -> [F0, F1 - F0, ...]."""
    F = F.copy()
    F[1:] -= F[0]
    return F


def _n_step_arrays(model, pts, Xc, Q, P, margin):
    """Coefficient arrays of step 2 (variables: N_qp entries, gamma^2)."""
    n = model.n
    nN = Q * P * n
    nvar = nN + 1
    Nb = np.zeros((nvar + 1, Q, P, n))
    Nb[1 : 1 + nN] = np.eye(nN).reshape(nN, Q, P, n)
    g2 = np.zeros(nvar + 1)
    g2[nvar] = 1.0
    X, dX = x_of(pts, Xc)
    Xb = np.broadcast_to(X, (nvar + 1, *X.shape))
    dXb = np.broadcast_to(dX, (nvar + 1, *dX.shape))
    F = _affine_from_batch(lmi12(model, pts, Xb, dXb, n_of(pts, Nb), g2))
    s = F.shape[-1]
    F = F.reshape(nvar + 1, -1, s, s).swapaxes(0, 1)
    F[:, 0] += margin * np.eye(s)
    return [F], nvar


def _centre_arrays(model, pts, Nc, x_min, gamma2, n_sym):
    """Back-off solve: variables X_i entries and t; gamma fixed; LMI + t I <= 0, max t."""
    arrays, nvar = _x_step_arrays(model, pts, Nc, x_min, 0.0, n_sym)
    F, FX = arrays
    # the last variable (gamma^2) becomes t: constant part gets -gamma2 I, column -> +I
    s, p = F.shape[-1], model.B1.shape[1]
    F[:, 0, s - p :, s - p :] -= gamma2 * np.eye(p)
    F[:, nvar] = np.eye(s)
    FX[:, nvar] = 0.0
    return [F, FX], nvar


def _pattern(arrays: Sequence[np.ndarray], generic: Sequence[np.ndarray]) -> list[np.ndarray]:
    return [
        (a[:, 1:] != 0.0) | (b[:, 1:] != 0.0) for a, b in zip(arrays, generic, strict=True)
    ]


def _objective(nvar: int, sign: float = 1.0) -> np.ndarray:
    c = np.zeros(nvar)
    c[-1] = sign
    return c


def xn_synthesis(
    model: LPVModel,
    rho_grid: np.ndarray,
    *,
    x_min: float,
    xn_iterations: int = 2,
    solver: str = "CLARABEL",
    options: dict | None = None,
    margin: float = 0.0,
    backoff: float = 0.01,
    xn_rtol: float = 1e-4,
    seed: int = 0,
    label: str = "quasi-LPV",
    centre: bool = True,
) -> XNResult:
    """Theorem IV.1 on a grid with the X-N iteration of Section IV.

    Each pass runs

    1. **X-step**: minimise gamma^2 over ``X_i`` with ``N`` fixed (``N = 0`` in pass 1):
       LMI (12) at every grid point, rate vertex and A-vertex, and ``X(rho_k) >= x_min I``.
    1b. **centring**: fix ``gamma_c = gamma_X (1 + backoff)`` and maximise ``t`` in
       ``LMI(12) + t I <= 0`` over ``X_i`` (same constraints). The X-step optimum sits on
       the boundary in directions gamma cannot relieve; without this the N-step below has
       no interior point and the solver ends "inaccurate". The centred X is the one kept.
    2. **N-step**: minimise gamma^2 over the coefficients ``N_i`` with X fixed.
    3. Replace ``A`` by ``A + N`` (the total ``N`` is carried) and go to 1.

    The iteration stops ("unchanged", step 2 of Section IV) when the N-step does not lower
    gamma below the centred level, or when an X-step does not improve on the previous pass
    (both relative to ``xn_rtol``; the previous pass is then kept), or after
    ``xn_iterations`` passes.

    ``xn_iterations`` counts passes (0: steps 1-1b only, ``N = 0``). The returned pair
    ``(X, N)`` is the centred X of the last pass with either the ``N`` it was centred for
    (certified level ``gamma_c``) or the last N-step's ``N`` at ``gamma_N (1 + backoff)``,
    whichever level is lower. Strict inequalities are imposed as ``<= -margin I`` and
    ``X >= x_min I``. ``backoff`` must be > 0. ``centre=False`` (only with
    ``xn_iterations = 0``) returns the bare X-step optimum (used for the infimum of gamma).

    Raises
    ------
    SynthesisError
        When a solve is not optimal (status, gamma and settings in the message).
    """
    if not (np.isfinite(x_min) and x_min > 0):
        raise ValueError(f"x_min = {x_min!r}: X(rho) >= x_min I needs x_min > 0")
    if not centre and int(xn_iterations) != 0:
        raise ValueError("centre=False is only meaningful with xn_iterations = 0")
    if centre and not backoff > 0:
        raise ValueError(f"backoff = {backoff!r}: must be > 0 (the centring step needs room)")
    xn_iterations = int(xn_iterations)
    pts = model.at(rho_grid)
    n, M, Q, P = model.n, len(model.fbasis), len(model.gbasis), model.n_pairs
    n_sym = n * (n + 1) // 2
    units = _sym_units(n)
    rng = np.random.default_rng(seed)
    history: list[dict] = []
    infos: list[SolverInfo] = []
    settings = f"solver={solver}, options={options}, x_min={x_min:.6g}, margin={margin}, " \
               f"backoff={backoff}"

    def record(it, step, value, info, build, **extra):
        info.extra["assembly_s"] = build
        infos.append(info)
        history.append({"iteration": it, "step": step, "gamma": float(value),
                        "status": info.status, "solver_iterations": info.iterations,
                        "solve_time_s": info.solve_time_s,
                        "build_time_s": info.extra["build_time_s"] + build, **extra})

    def unpack_x(theta):
        return np.stack([np.tensordot(theta[i * n_sym : (i + 1) * n_sym], units, axes=1)
                         for i in range(M)])

    generic_N = rng.standard_normal((Q, P, n))
    progs: dict[str, AffineLMIProgram] = {}

    def grid_margin(Xc, Nc, gamma):
        """-(largest eigenvalue of (12)) over the design grid for the pair (X, N)."""
        X, dX = x_of(pts, Xc)
        F = lmi12(model, pts, X, dX, n_of(pts, Nc) if P else np.zeros_like(X), gamma**2)
        return float(-np.linalg.eigvalsh(F)[..., -1].max())

    def run(kind, arrays_fn, generic_fn, sign, it):
        tb = time.perf_counter()
        arrays, nv = arrays_fn()
        if kind not in progs:  # built once, re-solved with new coefficients afterwards
            generic, _ = generic_fn()
            progs[kind] = AffineLMIProgram(_pattern(arrays, generic), _objective(nv, sign))
        build = time.perf_counter() - tb
        theta, info = progs[kind].solve(arrays, solver, options,
                                        label=f"{label} {kind}-step (pass {it})")
        return theta, info, build

    Nc = np.zeros((Q, P, n))
    claim: tuple | None = None  # (X coefficients, N coefficients, certified gamma)
    best_gamma, prev_gamma_x = np.inf, np.inf
    for it in range(1, max(xn_iterations, 1) + 1):
        # step 1: X with N fixed (A <- A + N of the previous pass, step 3)
        theta, info, build = run(
            "X", partial(_x_step_arrays, model, pts, Nc, x_min, margin, n_sym),
            partial(_x_step_arrays, model, pts, generic_N, x_min, margin, n_sym), 1.0, it)
        gamma_x = float(np.sqrt(max(theta[-1], 0.0)))
        record(it, "X", gamma_x, info, build)
        best_gamma = min(best_gamma, gamma_x)
        if not centre:
            claim = (unpack_x(theta), Nc, gamma_x)
            break
        if it > 1 and gamma_x >= prev_gamma_x * (1.0 - xn_rtol):
            history[-1]["stop"] = "unchanged"  # no progress: keep the previous pass
            break
        prev_gamma_x = gamma_x
        # step 1b: centring at gamma_c = gamma_X (1 + backoff)
        gamma_c = gamma_x * (1.0 + backoff)
        theta, info, build = run(
            "centre", partial(_centre_arrays, model, pts, Nc, x_min, gamma_c**2, n_sym),
            partial(_centre_arrays, model, pts, generic_N, x_min, gamma_c**2, n_sym),
            -1.0, it)
        record(it, "centre", gamma_c, info, build, margin=float(theta[-1]))
        if not theta[-1] > 0:
            raise SynthesisError(
                f"{label}: the centring solve found no interior point (margin "
                f"{theta[-1]:.3g}) at gamma = {gamma_c:.6g}; settings {settings}")
        Xc = unpack_x(theta)
        claim = (Xc, Nc, gamma_c)
        if xn_iterations == 0 or P == 0:
            break  # N(rho) needs two scheduled states; with 0 passes N = 0
        # step 2: N with X fixed
        theta, info, build = run(
            "N", partial(_n_step_arrays, model, pts, Xc, Q, P, margin),
            partial(_n_step_arrays, model, pts, _sym(rng.standard_normal(Xc.shape)), Q, P,
                    margin), 1.0, it)
        gamma_n = float(np.sqrt(max(theta[-1], 0.0)))
        record(it, "N", gamma_n, info, build)
        best_gamma = min(best_gamma, gamma_n)
        N_new = theta[:-1].reshape(Q, P, n)
        if gamma_n * (1.0 + backoff) < claim[2] and \
                grid_margin(Xc, N_new, gamma_n * (1.0 + backoff)) > 0:
            claim = (Xc, N_new, gamma_n * (1.0 + backoff))
        if gamma_n >= gamma_c * (1.0 - xn_rtol):
            history[-1]["stop"] = "unchanged"
            break
        Nc = N_new  # step 3
    Xc, Nc, gamma = claim
    margin_claim = grid_margin(Xc, Nc, gamma)
    K, V = pts.Ahat.shape[:2]
    n_lmis = K * V * model.rates.shape[0] + K  # LMI (12) per point/vertex, plus X > 0
    return XNResult(Xc=Xc, Nc=Nc, gamma=float(gamma), gamma_opt=float(best_gamma),
                    margin=margin_claim, history=history, solver_infos=infos,
                    n_lmis=int(n_lmis))


def _sym(a: np.ndarray) -> np.ndarray:
    return a + np.swapaxes(a, -1, -2)


# --------------------------------------------------------------------------- certificate
@dataclass
class Certificate:
    """Worst values of LMI (12) and of X(rho) over check points."""

    max_eig: float
    argmax_rho: list
    min_eig_X: float
    max_gain: float
    n_points: int
    passed: bool

    def as_dict(self) -> dict:
        return {"max_eig": self.max_eig, "argmax_rho": self.argmax_rho,
                "min_eig_X": self.min_eig_X, "max_gain": self.max_gain,
                "n_points": self.n_points, "passed": self.passed}


def certificate(model: LPVModel, rho, Xc=None, Nc=None, gamma: float = 1.0, *,
                X_fun=None, chunk: int = 256) -> Certificate:
    """Evaluate LMI (12) and ``X(rho) > 0`` at the points ``rho`` (K, m).

    ``X`` is given either by coefficients ``Xc`` (M, n, n) or by ``X_fun(rho) -> (X, dX)``
    with shapes (K, n, n), (K, m, n, n) (used to test broken certificates). ``passed`` is
    true when the largest eigenvalue of (12) over points, rate vertices and A-vertices is
    negative and ``X(rho)`` is positive definite at every point.

    >>> import numpy as np
    >>> m = LPVModel(A_of=lambda r: -np.eye(1), B1=[[1.0]], B2=[[0.0]], C1=[[1.0]],
    ...              C2=[[0.0]], box=[[-1.0, 1.0]], rate_lower=[-1.0], rate_upper=[1.0],
    ...              fbasis=Basis(("one",), 1), gbasis=Basis(("one",), 1))
    >>> c = certificate(m, np.zeros((1, 1)), Xc=np.array([[[1.0]]]), gamma=2.0)
    >>> c.passed, round(c.max_eig, 6) < 0
    (True, True)
    """
    rho = np.atleast_2d(np.asarray(rho, dtype=float))
    worst, arg, min_x, max_gain = -np.inf, None, np.inf, 0.0
    for start in range(0, rho.shape[0], chunk):
        sub = rho[start : start + chunk]
        pts = model.at(sub)
        if X_fun is not None:
            X, dX = X_fun(sub)
        else:
            X, dX = x_of(pts, Xc)
        N = n_of(pts, Nc) if Nc is not None and model.n_pairs else np.zeros_like(X)
        F = lmi12(model, pts, X, dX, N, gamma**2)
        eig = np.linalg.eigvalsh(F)[..., -1].reshape(sub.shape[0], -1).max(axis=1)
        k = int(np.argmax(eig))
        if eig[k] > worst:
            worst, arg = float(eig[k]), sub[k].tolist()
        min_x = min(min_x, float(np.linalg.eigvalsh(X)[..., 0].min()))
        if min_x > 0:
            Kg = model.gain(X)
            max_gain = max(max_gain, float(np.linalg.norm(Kg, ord=2, axis=(-2, -1)).max()))
        else:
            max_gain = np.inf
    return Certificate(max_eig=worst, argmax_rho=arg, min_eig_X=min_x, max_gain=max_gain,
                       n_points=int(rho.shape[0]), passed=bool(worst < 0 and min_x > 0))
