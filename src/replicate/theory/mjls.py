"""H-infinity state feedback for discrete-time Markov jump linear systems (MJLS).

Robot-agnostic (the arm's 24-mode model is built in :mod:`replicate.controllers.markov`),
after Costa & do Val (1996) as used in Section VII-B. For the MJLS of eq. (38),

    x(k+1) = A_i x + B_i u + W_i w,   z = C_i x + D_i u,   i = Theta(k) with matrix P,

the state feedback ``u = F_i x`` with ``||z||_2 < gamma ||w||_2`` exists iff the coupled
Riccati equations ii) have a solution ``X >= 0`` with i) ``I - W_i' E_i(X) W_i / gamma^2 >
0`` and iii) ``r_sigma(L) < 1`` for the operator ``L_i(V) = Acl_i' E_i(V) Acl_i`` of the
closed loop under the worst-case disturbance.

* :func:`coupled_riccati` solves ii) at one gamma by value iteration and checks i), iii);
* :func:`spectral_radius_L` and :func:`mean_square_stable` evaluate condition iii) and the
  mean-square stability of any closed loop;
* :func:`synthesize` bisects gamma to its minimum and returns the gains.

The cross term ``C_i' D_i != 0`` is removed by ``u = v - (D'D)^-1 D'C x`` and the gain is
mapped back; input directions with ``D_i n = 0`` must also have ``B_i n = 0`` (dead
inputs, gain 0). The LMI cross-checks are in :mod:`replicate.theory.mjls_lmi`.

Examples
--------
>>> s = MJLS(A=[[[0.5]]], B=[[[1.0]]], W=[[[1.0]]], C=[[[1.0], [0.0]]],
...          D=[[[0.0], [1.0]]], P=[[1.0]])
>>> s.N, s.n
(1, 1)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from replicate.core.errors import SynthesisError
from replicate.theory.result import SolverInfo
from replicate.theory.transition import check_transition

__all__ = [
    "MJLS",
    "RiccatiOutcome",
    "MJLSHinfResult",
    "coupled_riccati",
    "operator_L_matrix",
    "spectral_radius_L",
    "mean_square_stable",
    "synthesize",
]


@dataclass(frozen=True)
class MJLS:
    """Discrete-time Markov jump linear system of eq. (38).

    ``x(k+1) = A_i x + B_i u + W_i w``, ``z = C_i x + D_i u``, ``i = Theta(k)`` with
    transition matrix ``P``. Arrays are stacked over the modes (leading axis N).
    """

    A: np.ndarray
    B: np.ndarray
    W: np.ndarray
    C: np.ndarray
    D: np.ndarray
    P: np.ndarray

    def __post_init__(self) -> None:
        A, B, W, C, D = (np.asarray(getattr(self, k), dtype=float) for k in "ABWCD")
        if A.ndim != 3 or A.shape[1] != A.shape[2]:
            raise ValueError(f"MJLS: A must have shape (N, n, n), got {A.shape}")
        N, n = A.shape[0], A.shape[1]
        for key, arr in (("B", B), ("W", W), ("C", C), ("D", D)):
            if arr.ndim != 3 or arr.shape[0] != N:
                raise ValueError(f"MJLS: {key} must have shape (N={N}, ., .), got {arr.shape}")
        if B.shape[1] != n or W.shape[1] != n or C.shape[2] != n:
            raise ValueError("MJLS: B, W need n rows and C n columns")
        if D.shape[1] != C.shape[1] or D.shape[2] != B.shape[2]:
            raise ValueError(f"MJLS: D must have shape (N, {C.shape[1]}, {B.shape[2]})")
        for key, arr in (("A", A), ("B", B), ("W", W), ("C", C), ("D", D)):
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"MJLS: {key} holds non-finite entries")
            object.__setattr__(self, key, arr)
        object.__setattr__(self, "P", check_transition(self.P, N, key="MJLS.P"))

    @property
    def N(self) -> int:
        """Number of modes."""
        return self.A.shape[0]

    @property
    def n(self) -> int:
        """State dimension."""
        return self.A.shape[1]


@dataclass(frozen=True)
class _Prepared:
    """gamma-independent data: cross term removed, dead input directions regularized."""

    Abar: np.ndarray  # A - B R^-1 D'C
    Q: np.ndarray  # C'(I - D R^-1 D')C
    R: np.ndarray  # D'D (+ identity on dead directions)
    L: np.ndarray  # R^-1 D'C: u = v - L x
    dead: tuple[int, ...]  # number of dead input directions per mode


def _prepare(sys: MJLS, rtol: float = 1e-12) -> _Prepared:
    """Remove the cross term ``C'D`` and handle singular ``D'D`` (see module docstring).

    An input direction ``n`` with ``D_i n = 0`` is accepted only if ``B_i n = 0`` too (it
    acts on neither the state nor the output, e.g. the passive joint's torque when its
    D column is zero); it gets a unit fictitious weight, which is equivalent to removing
    it, and its gain comes out exactly 0. Otherwise ``ValueError``.
    """
    N = sys.N
    R = np.einsum("isa,isb->iab", sys.D, sys.D)
    Rfix = R.copy()
    dead = []
    for i in range(N):
        w, V = np.linalg.eigh(R[i])
        null = w <= rtol * max(1.0, float(w.max(initial=0.0)))
        if null.any():
            Nsp = V[:, null]
            leak = np.abs(sys.B[i] @ Nsp).max()
            scale = max(1.0, np.abs(sys.B[i]).max())
            if leak > 1e-10 * scale:
                raise ValueError(
                    f"mode {i + 1}: D_i'D_i is singular and an input direction with zero "
                    f"weight moves the state (|B_i n| = {leak:.3g}); give every input that "
                    "acts on the state a weight in D_i (the design needs D_i'D_i > 0 on "
                    "the inputs that matter)"
                )
            Rfix[i] = R[i] + Nsp @ Nsp.T
        dead.append(int(null.sum()))
    DtC = np.einsum("isa,isn->ian", sys.D, sys.C)
    L = np.linalg.solve(Rfix, DtC)
    Abar = sys.A - sys.B @ L
    CtC = np.einsum("isa,isb->iab", sys.C, sys.C)
    Q = CtC - np.einsum("ian,iam->inm", DtC, L)
    Q = 0.5 * (Q + Q.transpose(0, 2, 1))
    return _Prepared(Abar=Abar, Q=Q, R=Rfix, L=L, dead=tuple(dead))


def _expect(P: np.ndarray, X: np.ndarray) -> np.ndarray:
    """The operator ``E_i(X) = sum_j p_ij X_j``."""
    return np.tensordot(P, X, axes=(1, 0))


@dataclass
class RiccatiOutcome:
    """Result of the value iteration of condition ii) at one gamma.

    ``status`` is ``"converged"`` (and i), iii) and ``X >= 0`` hold), or one of
    ``"condition_i"``, ``"diverged"``, ``"max_iter"``, ``"not_stabilizing"``,
    ``"not_psd"``.
    """

    gamma: float
    status: str
    iterations: int
    X: np.ndarray
    F: np.ndarray | None = None  # gain of the original input u = F x
    G: np.ndarray | None = None  # worst-case disturbance gain, w = G x / gamma
    Acl: np.ndarray | None = None  # A + B F + W G / gamma (operator L of iii))
    cond_i_margin: float = float("nan")  # min eig of I - W'E(X)W / gamma^2
    residual: float = float("nan")  # max |X - R(E(X))| at the end

    @property
    def feasible(self) -> bool:
        return self.status == "converged"


def _gains(prep: _Prepared, sys: MJLS, gamma: float, E: np.ndarray):
    """Saddle-point gains ``[Fbar; G] = -S^-1 [B W/gamma]' E Abar`` and S, rhs."""
    m, r = sys.B.shape[2], sys.W.shape[2]
    Gm = np.concatenate((sys.B, sys.W / gamma), axis=2)
    N = sys.N
    J = np.zeros((N, m + r, m + r))
    J[:, :m, :m] = prep.R
    J[:, m:, m:] = -np.eye(r)
    GtE = Gm.transpose(0, 2, 1) @ E
    S = J + GtE @ Gm
    rhs = GtE @ prep.Abar
    Kgain = -np.linalg.solve(S, rhs)
    return Kgain[:, :m], Kgain[:, m:], rhs, Kgain


def _riccati_map(prep: _Prepared, sys: MJLS, gamma: float, E: np.ndarray) -> np.ndarray:
    """Right-hand side of condition ii) evaluated at ``E = E(X)``."""
    _, _, rhs, Kgain = _gains(prep, sys, gamma, E)
    Ab = prep.Abar
    Xn = prep.Q + Ab.transpose(0, 2, 1) @ E @ Ab + rhs.transpose(0, 2, 1) @ Kgain
    return 0.5 * (Xn + Xn.transpose(0, 2, 1))


def _cond_i_margin(sys: MJLS, gamma: float, E: np.ndarray) -> float:
    WtEW = sys.W.transpose(0, 2, 1) @ E @ sys.W
    r = sys.W.shape[2]
    return float(np.linalg.eigvalsh(np.eye(r) - WtEW / gamma**2).min())


def coupled_riccati(
    sys: MJLS,
    gamma: float,
    *,
    tol: float = 1e-10,
    max_iter: int = 20000,
    X0: np.ndarray | None = None,
    check_stability: bool = True,
    _prep: _Prepared | None = None,
) -> RiccatiOutcome:
    """Solve the coupled Riccati equation ii) at ``gamma`` by value iteration.

    ``X^{k+1}_i = R_i(E_i(X^k))`` from ``X^0 = 0`` (or a warm start ``X0`` that is a
    sub-solution, e.g. the solution at a larger gamma). The iterates are the values of
    the finite-horizon game and increase monotonically, so a violation of condition i)
    at an iterate is final. Stops when ``max|X^{k+1} - X^k| <= tol max(1, max|X|)``.

    Returns
    -------
    RiccatiOutcome
        With ``F`` mapped back to the original input (cross term restored).
    """
    if not (math.isfinite(gamma) and gamma > 0):
        raise ValueError(f"gamma = {gamma!r}: must be a finite number > 0")
    prep = _prep if _prep is not None else _prepare(sys)
    X = np.zeros_like(sys.A) if X0 is None else np.array(X0, dtype=float)
    status = "max_iter"
    it = 0
    for it in range(1, max_iter + 1):
        E = _expect(sys.P, X)
        margin = _cond_i_margin(sys, gamma, E)
        if margin <= 0:
            return RiccatiOutcome(gamma, "condition_i", it, X, cond_i_margin=margin)
        Xn = _riccati_map(prep, sys, gamma, E)
        scale = float(np.abs(Xn).max())
        if not math.isfinite(scale) or scale > 1e12:
            return RiccatiOutcome(gamma, "diverged", it, Xn)
        delta = float(np.abs(Xn - X).max())
        X = Xn
        if delta <= tol * max(1.0, scale):
            status = "converged"
            break
    E = _expect(sys.P, X)
    margin = _cond_i_margin(sys, gamma, E)
    Fbar, G, _, _ = _gains(prep, sys, gamma, E)
    Acl = prep.Abar + sys.B @ Fbar + sys.W @ G / gamma
    F = Fbar - prep.L
    residual = float(np.abs(X - _riccati_map(prep, sys, gamma, E)).max())
    out = RiccatiOutcome(gamma, status, it, X, F, G, Acl, margin, residual)
    if status != "converged":
        return out
    if margin <= 0:
        out.status = "condition_i"
    elif float(np.linalg.eigvalsh(X).min()) < -1e-9 * max(1.0, float(np.abs(X).max())):
        out.status = "not_psd"
    elif check_stability and not mean_square_stable(Acl, sys.P, max_iter):
        out.status = "not_stabilizing"
    return out


def operator_L_matrix(Acl: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Matrix of ``L_i(V) = Acl_i' E_i(V) Acl_i`` on ``H^n`` (row-major vec), N n^2 square.

    Block ``(i, j)`` is ``p_ij kron(Acl_i', Acl_i')``.
    """
    N, n = Acl.shape[0], Acl.shape[1]
    M = np.zeros((N * n * n, N * n * n))
    for i in range(N):
        k = np.kron(Acl[i].T, Acl[i].T)
        for j in range(N):
            if P[i, j] != 0.0:
                M[i * n * n : (i + 1) * n * n, j * n * n : (j + 1) * n * n] = P[i, j] * k
    return M


def _reduced_L(Acl: np.ndarray, P: np.ndarray, atol: float = 0.0) -> np.ndarray:
    """``L`` restricted to symmetric matrices on each mode's active coordinates.

    Coordinates ``(a, b)`` where column ``a`` or ``b`` of ``Acl_i`` is zero are zero rows
    of the Kronecker matrix; dropping them (and their columns) keeps every nonzero
    eigenvalue (block-triangular structure). The dominant eigenvalue of a positive
    operator has a symmetric PSD eigenvector, so the symmetric restriction keeps
    ``r_sigma(L)``. Size: ``sum_i n_i (n_i + 1) / 2`` (504 for the arm with hold
    padding, 328 with zero padding, instead of ``N n^2 = 864``).
    """
    N = Acl.shape[0]
    coords = []
    for i in range(N):
        act = np.flatnonzero(np.abs(Acl[i]).max(axis=0) > atol)
        coords.append([(a, b) for ii, a in enumerate(act) for b in act[ii:]])
    offs = np.cumsum([0] + [len(c) for c in coords])
    M = np.zeros((offs[-1], offs[-1]))
    for i in range(N):
        Ai = Acl[i]
        ra = np.array([a for a, _ in coords[i]], dtype=int)
        rb = np.array([b for _, b in coords[i]], dtype=int)
        for j in range(N):
            if P[i, j] == 0.0 or not coords[j]:
                continue
            ca = np.array([a for a, _ in coords[j]], dtype=int)
            cb = np.array([b for _, b in coords[j]], dtype=int)
            # L_i(V)_{ab} = sum_{cd} A[c,a] A[d,b] V[c,d]; V symmetric stored as c <= d
            blk = Ai[ca][:, ra].T * Ai[cb][:, rb].T
            off = ca != cb
            blk[:, off] += (Ai[cb][:, ra].T * Ai[ca][:, rb].T)[:, off]
            M[offs[i] : offs[i + 1], offs[j] : offs[j + 1]] = P[i, j] * blk
    return M


def _apply_L(Acl: np.ndarray, P: np.ndarray, V: np.ndarray) -> np.ndarray:
    """``L_i(V) = Acl_i' E_i(V) Acl_i`` for stacked ``V`` (N, n, n)."""
    return Acl.transpose(0, 2, 1) @ _expect(P, V) @ Acl


def spectral_radius_L(Acl: np.ndarray, P: np.ndarray, method: str = "arnoldi") -> float:
    """``r_sigma(L)`` of condition iii).

    ``method="arnoldi"`` (default) runs ARPACK on the operator applied with small
    batched products (the dominant eigenvalue of the positive operator L); it falls back
    to ``"dense"``: all eigenvalues of the reduced matrix of :func:`_reduced_L`.
    ``"kronecker"`` uses the full ``N n^2`` matrix of :func:`operator_L_matrix`.
    """
    Acl = np.asarray(Acl, dtype=float)
    P = np.asarray(P, dtype=float)
    if method == "arnoldi" and Acl.shape[0] * Acl.shape[1] ** 2 <= 64:
        method = "kronecker"  # tiny operator: ARPACK needs k < size - 1; dense is exact
    if method == "kronecker":
        return float(np.abs(np.linalg.eigvals(operator_L_matrix(Acl, P))).max())
    if method == "arnoldi":
        from scipy.sparse.linalg import ArpackError, ArpackNoConvergence, LinearOperator, eigs

        shape = Acl.shape[0], Acl.shape[1], Acl.shape[1]
        size = int(np.prod(shape))
        op = LinearOperator(
            (size, size),
            matvec=lambda v: _apply_L(Acl, P, np.reshape(v, shape)).ravel(),
            dtype=float,
        )
        try:
            vals = eigs(op, k=1, which="LM", v0=np.tile(np.eye(shape[1]), (shape[0], 1, 1))
                        .ravel(), return_eigenvectors=False, maxiter=10000, tol=1e-12)
            return float(np.abs(vals).max())
        except (ArpackNoConvergence, ArpackError):
            method = "dense"
    if method != "dense":
        raise ValueError(f"method = {method!r}: expected 'arnoldi', 'dense' or 'kronecker'")
    M = _reduced_L(Acl, P)
    if M.size == 0:
        return 0.0
    return float(np.abs(np.linalg.eigvals(M)).max())


def mean_square_stable(Acl: np.ndarray, P: np.ndarray, max_iter: int = 20000) -> bool:
    """Certificate of ``r_sigma(L) < 1`` with small batched products only.

    Iterates ``V_k = L^k(I)``; as soon as ``V_k < I`` in every mode, ``Y = sum_{t<k}
    L^t(I) >= I`` satisfies ``L(Y) - Y = V_k - I < 0``, the coupled Lyapunov inequality,
    hence ``r_sigma(L) < 1``. If ``r_sigma(L) >= 1`` no such ``Y`` exists, so the test
    never passes; it gives up when ``V_k`` grows past 1e10 or after ``max_iter`` steps.
    """
    N, n = Acl.shape[0], Acl.shape[1]
    V = np.tile(np.eye(n), (N, 1, 1))
    for _ in range(max_iter):
        V = _apply_L(Acl, P, V)
        V = 0.5 * (V + V.transpose(0, 2, 1))
        top = float(np.linalg.eigvalsh(V).max())
        if top < 1.0:
            return True
        if not math.isfinite(top) or top > 1e10:
            return False
    return False


@dataclass
class MJLSHinfResult:
    """Outcome of :func:`synthesize`: gains at the smallest feasible gamma found."""

    F: np.ndarray
    X: np.ndarray
    G: np.ndarray
    gamma: float
    rho_L: float  # r_sigma(L) of condition iii): A + B F + W G / gamma (worst-case w)
    cond_i_margin: float
    info: SolverInfo
    history: list = field(default_factory=list)
    rho_closed_loop: float = float("nan")  # r_sigma of the actual closed loop A + B F


def synthesize(
    sys: MJLS,
    *,
    gamma_tol: float = 0.01,
    gamma_max: float = 1000.0,
    riccati_tol: float = 1e-10,
    max_iter: int = 20000,
) -> MJLSHinfResult:
    """Minimum-gamma Markov-jump H-infinity state feedback by bisection on gamma.

    At each trial gamma :func:`coupled_riccati` solves condition ii) (warm-started from
    the solution at the upper bound); a trial is feasible when it converges and i), iii)
    hold. The gains are those at the upper end ``hi`` of the final bracket. ``rho_L`` is
    iii)'s ``r_sigma(L)`` (worst-case w), ``rho_closed_loop`` that of ``A + B F``.

    Raises
    ------
    SynthesisError
        If ``gamma_max`` itself is infeasible (status, gamma and settings in the message).

    Examples
    --------
    ``x+ = 1.2 x + u + w``, ``z = [x; u]`` (LMI optimum 1.56205, bracketed):

    >>> s = MJLS(A=[[[1.2]]], B=[[[1.0]]], W=[[[1.0]]], C=[[[1.0], [0.0]]],
    ...          D=[[[0.0], [1.0]]], P=[[1.0]])
    >>> res = synthesize(s, gamma_tol=1e-4)
    >>> res.info.extra["gamma_lower"] < 1.56205 < res.gamma, bool(res.rho_L < 1)
    (True, True)
    >>> bool(abs(res.rho_closed_loop - (1.2 + res.F[0, 0, 0]) ** 2) < 1e-9)
    True
    """
    settings = {"gamma_tol": gamma_tol, "gamma_max": gamma_max, "riccati_tol": riccati_tol,
                "max_iter": max_iter}
    t0, prep, history = time.perf_counter(), _prepare(sys), []

    def trial(g, X0):
        out = coupled_riccati(sys, g, tol=riccati_tol, max_iter=max_iter, X0=X0, _prep=prep)
        history.append({"gamma": g, "status": out.status, "iterations": out.iterations})
        return out

    best = trial(gamma_max, None)
    if not best.feasible:
        raise SynthesisError(
            f"Markov H-infinity synthesis: status {best.status!r} after {best.iterations} "
            f"iterations at gamma = gamma_max = {gamma_max:g}; settings {settings}")
    hi, lo, best = _bisect(trial, gamma_max, best, gamma_tol)
    rho, rho_cl = _radii(sys, best, hi, settings)
    info = SolverInfo(
        solver="coupled-riccati value iteration + gamma bisection", status="optimal",
        iterations=sum(h["iterations"] for h in history),
        solve_time_s=time.perf_counter() - t0,
        extra={"gamma_lower": lo, "bisection_steps": len(history),
               "iterations_final": best.iterations, "residual": best.residual, "rho_L": rho,
               "rho_closed_loop": rho_cl,
               "cond_i_margin": best.cond_i_margin, "dead_inputs_per_mode": list(prep.dead),
               **settings})
    return MJLSHinfResult(F=best.F, X=best.X, G=best.G, gamma=hi, rho_L=rho,
                          cond_i_margin=best.cond_i_margin, info=info, history=history,
                          rho_closed_loop=rho_cl)


def _radii(sys: MJLS, best: RiccatiOutcome, hi: float, settings: dict):
    """``r_sigma(L)`` of condition iii) (worst-case w) and ``r_sigma`` of ``A + B F``."""
    rho = spectral_radius_L(best.Acl, sys.P)
    if not rho < 1.0:  # pragma: no cover - the bisection only keeps stabilizing trials
        raise SynthesisError(
            f"Markov H-infinity synthesis: r_sigma(L) = {rho:.6g} >= 1 at gamma = {hi:g}; "
            f"settings {settings}")
    return rho, spectral_radius_L(sys.A + sys.B @ best.F, sys.P)


def _bisect(trial, hi: float, best: RiccatiOutcome, gamma_tol: float):
    """Geometric bisection of gamma between 0 and a feasible ``hi``: ``(hi, lo, best)``.

    ``trial(gamma, X0)`` solves condition ii) warm-started from the solution at the current
    upper bound; it stops when ``hi - lo <= gamma_tol * hi``.
    """
    lo = 0.0
    while hi - lo > gamma_tol * hi:
        mid = math.sqrt(lo * hi) if lo > 0 else hi / 4.0
        out = trial(mid, best.X)
        if out.feasible:
            hi, best = mid, out
        else:
            lo = mid
    return hi, lo, best
