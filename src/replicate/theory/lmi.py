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
* :func:`certificate` -- a posteriori check of LMI (12) at arbitrary points, and
  :func:`sampled_data_check` -- the frozen loops sampled with a zero-order hold.

LMI (12) as programs for the solvers is :mod:`replicate.theory.lmi12_programs`, their
solver routes :mod:`replicate.theory.lmi_program`, and the X-N iteration that solves
LMI (12) :mod:`replicate.theory.xn_iteration`; :func:`lmi12` and :func:`certificate` here
are the independent reference the solved programs are checked against.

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
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "Basis",
    "grid_points",
    "rate_vertices",
    "null_rows",
    "LPVModel",
    "PointData",
    "x_of",
    "n_of",
    "lmi12",
    "certificate",
    "Certificate",
    "sampled_data_check",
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


def lmi12(model: LPVModel, pts: PointData, X, dX, N, gamma2, rates=None) -> np.ndarray:
    """The matrix of LMI (12), batched.

    ``E = -sum_i nu_i dX/drho_i - B2 B2' + (Ahat + N) X + X (Ahat + N)'`` and
    ``[[E, X C1', B1], [C1 X, -I, 0], [B1', 0, -gamma^2 I]]`` for every point ``k``,
    A-vertex ``v`` and rate vertex ``r``.

    Parameters
    ----------
    X : (..., K, n, n);  dX : (..., K, m, n, n);  N : (..., K, n, n);  gamma2 : (...,)
    rates : (K, R, m), optional
        Rates ``nu`` per point instead of the model's rate vertices (e.g. the actual
        ``d rho / dt`` along a run).

    Returns
    -------
    ndarray (..., K, V, R, n+q+p, n+q+p)
    """
    X = np.asarray(X, dtype=float)
    lead = X.shape[:-3]
    n, q, p = model.n, model.C1.shape[0], model.B1.shape[1]
    AN = pts.Ahat + np.asarray(N, dtype=float)[..., :, None, :, :]  # (..., K, V, n, n)
    AX = AN @ X[..., :, None, :, :]
    if rates is None:
        rate = np.einsum("rd,...kdab->...krab", model.rates, dX)  # (..., K, R, n, n)
    else:
        rate = np.einsum("krd,...kdab->...krab", np.asarray(rates, dtype=float), dX)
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


def sampled_data_check(model: LPVModel, rho, Xc, Ts: float) -> dict:
    """Implementability checks of the frozen loops ``A(rho) - B2 K(rho)`` at points ``rho``.

    Returns the largest spectral radius of the ZOH-sampled loop ``Phi - Gamma K`` (``u``
    held over ``Ts``; < 1 means the sampled frozen loop is stable), the largest real part and
    the largest and smallest modulus ``|lambda|`` of the continuous closed-loop eigenvalues,
    and
    ``|lambda|_max Ts`` (the rule of thumb ``<= 0.1`` keeps the sampled loop close to the
    continuous-time design that the L2-gain certificate is about).
    """
    from scipy.linalg import expm

    pts = model.at(rho)
    X, _ = x_of(pts, Xc)
    K = model.gain(X)  # (K, s, n)
    n, s = model.n, model.s
    A = pts.Ahat + (model.B2 @ model.C2)[None, None]
    V = A.shape[1]
    aug = np.zeros((*A.shape[:2], n + s, n + s))
    aug[..., :n, :n] = A
    aug[..., :n, n:] = model.B2
    E = expm(aug.reshape(-1, n + s, n + s) * Ts).reshape(aug.shape)
    Phi, Gam = E[..., :n, :n], E[..., :n, n:]
    Kb = np.repeat(K[:, None], V, axis=1)
    rad = float(np.abs(np.linalg.eigvals(Phi - Gam @ Kb)).max())
    lam = np.linalg.eigvals(A - model.B2 @ Kb)
    return {"Ts_s": Ts, "max_spectral_radius": rad, "stable": bool(rad < 1.0),
            "continuous_max_real_part": float(lam.real.max()),
            "max_pole_modulus": float(np.abs(lam).max()),
            "min_pole_modulus": float(np.abs(lam).min()),
            "max_pole_modulus_times_Ts": float(np.abs(lam).max() * Ts)}
