"""L2 gains of Markov jump linear systems, by class of disturbance.

Robot-agnostic. For the closed-loop MJLS (eq. (38) with ``u = F_i x``)

    x(k+1) = Abar_i x + W_i w,   z = Cbar_i x + Dbar_i w,   i = Theta(k),   x(0) = 0,

with ``Theta`` a Markov chain (matrix ``P``, initial distribution ``pi0``), the gain
``sup E||z||^2 / E||w||^2`` depends on what ``w`` may know about the chain:

==========================  =====================================  =========================
class of ``w``              computed by                            relation to norm (40)
==========================  =====================================  =========================
deterministic (open loop:   :class:`MeanSquareProblem` (exact      a **lower bound**:
chosen before the chain     expectation; the power iteration of    ``gamma_det <= gamma_ad``
runs, the same on every     :mod:`replicate.theory.l2gain` on it)
path)
adapted (``w(k)`` a         :func:`adapted_gain` (finite horizon,  **equal** to the norm
function of                 Riccati difference game);              ``||Z(Theta_0, .)||`` of
``Theta(0..k)``: the        :func:`closed_loop_norm` (infinite     (40), as the horizon grows
class of (40))              horizon, :mod:`replicate.controllers.
                            mjls`' coupled Riccati equations)
anticipative (``w`` knows   :func:`path_ltv` per path              an **upper bound**: the
the whole path)                                                    worst path's LTV gain
==========================  =====================================  =========================

The deterministic class is the one an experiment can apply (a disturbance that does not
watch the chain). Its gain is ``lambda_max(E[T_Theta^* T_Theta])`` on the horizon; the
product ``E[T^* T] w`` is computed exactly, without sampling paths, from the first moments
``m_i(k) = E[x(k) 1{Theta(k) = i}]`` (forward) and the costate's conditional mean
``E[lambda(k) | F_k] = S_i(k) x(k) + s_i(k)`` (backward; ``S`` is the coupled Lyapunov
recursion of the closed loop). :func:`enumerate_paths` gives the same expectation by brute
force on small examples (the test oracle).

Examples
--------
One mode is an LTI system: every class gives its H-infinity norm, here ``1/(1-0.5) = 2``
(the norm to 1e-3 here, with fewer Riccati iterations per gamma than the default: an
infeasible gamma runs them all, 20 s with the defaults on this scalar example):

>>> cl = ClosedLoopMJLS(A=[[[0.5]]], W=[[[1.0]]], C=[[[1.0]]], D=[[[0.0]]], P=[[1.0]])
>>> round(closed_loop_norm(cl, rtol=1e-3, max_iter=2000), 2), round(adapted_gain(cl, 200, 200), 3)
(2.0, 2.0)
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from replicate.theory.l2gain import LTV, Evaluation
from replicate.theory.transition import check_transition

__all__ = [
    "ClosedLoopMJLS",
    "closed_loop",
    "MeanSquareProblem",
    "enumerate_paths",
    "PathEnsemble",
    "path_ltv",
    "adapted_gain",
    "closed_loop_norm",
]


@dataclass(frozen=True)
class ClosedLoopMJLS:
    """``x+ = A_i x + W_i w``, ``z = C_i x + D_i w`` (stacked over the N modes), chain
    ``P`` and initial distribution ``pi0`` (default: uniform over the modes)."""

    A: np.ndarray
    W: np.ndarray
    C: np.ndarray
    D: np.ndarray
    P: np.ndarray
    pi0: np.ndarray = field(default=None)

    def __post_init__(self) -> None:
        A, W, C, D = (np.asarray(getattr(self, k), dtype=float) for k in "AWCD")
        N, n = A.shape[0], A.shape[1]
        if A.shape != (N, n, n) or W.shape[:2] != (N, n) or C.shape[0] != N or \
                C.shape[2] != n or D.shape != (N, C.shape[1], W.shape[2]):
            raise ValueError(f"ClosedLoopMJLS: shapes A {A.shape}, W {W.shape}, C {C.shape}, "
                             f"D {D.shape} do not fit N = {N} modes of n = {n} states")
        P = check_transition(self.P, N, key="ClosedLoopMJLS.P")
        pi0 = np.full(N, 1.0 / N) if self.pi0 is None else np.asarray(self.pi0, dtype=float)
        if pi0.shape != (N,) or np.any(pi0 < 0) or abs(pi0.sum() - 1.0) > 1e-9:
            raise ValueError(f"ClosedLoopMJLS.pi0 = {pi0.tolist()}: a distribution over "
                             f"the {N} modes")
        for key, val in zip("AWCD", (A, W, C, D), strict=True):
            object.__setattr__(self, key, val)
        object.__setattr__(self, "P", P)
        object.__setattr__(self, "pi0", pi0)

    @property
    def N(self) -> int:
        return self.A.shape[0]

    def with_initial(self, pi0) -> ClosedLoopMJLS:
        """The same loop started from another distribution (e.g. one mode)."""
        return ClosedLoopMJLS(self.A, self.W, self.C, self.D, self.P, pi0)


def closed_loop(sys, F, pi0=None) -> ClosedLoopMJLS:
    """The loop ``u = F_i x`` of an :class:`replicate.theory.mjls.MJLS` (``D w = 0``:
    the disturbance does not enter the output, eq. (38))."""
    F = np.asarray(F, dtype=float)
    A = sys.A + sys.B @ F
    C = sys.C + sys.D @ F
    D = np.zeros((sys.N, C.shape[1], sys.W.shape[2]))
    return ClosedLoopMJLS(A, sys.W, C, D, sys.P, pi0)


def _distributions(cl: ClosedLoopMJLS, n: int) -> np.ndarray:
    """``pi(k) = pi0 P^k`` for k = 0..n-1, shape (n, N)."""
    out = np.empty((n, cl.N))
    out[0] = cl.pi0
    for k in range(1, n):
        out[k] = out[k - 1] @ cl.P
    return out


class MeanSquareProblem:
    """Deterministic disturbances on the MJLS: ``E||z||^2`` and ``E[T^* T] w`` exactly.

    Has the interface of :class:`replicate.theory.l2gain.GainProblem` (``evaluate``,
    ``small_signal_gram``), so :func:`replicate.theory.l2gain.estimate_gain` runs the power
    iteration on it. ``w`` acts on the first ``n_inputs`` of ``n_steps`` samples.
    """

    def __init__(self, cl: ClosedLoopMJLS, n_steps: int, n_inputs: int, Ts: float = 1.0):
        if not (isinstance(n_steps, int) and isinstance(n_inputs, int)
                and 1 <= n_inputs <= n_steps):
            raise ValueError(f"n_steps = {n_steps!r}, n_inputs = {n_inputs!r}: need "
                             "integers 1 <= n_inputs <= n_steps")
        self.cl, self.n_steps, self.n_inputs, self.Ts = cl, n_steps, n_inputs, float(Ts)
        self.w_dim = cl.W.shape[2]
        self.forward_runs = self.linearizations = 0
        self.pi = _distributions(cl, n_steps)
        # S_i(k): coupled Lyapunov recursion of the closed loop, S(n_steps) = 0
        S = np.zeros((n_steps + 1, cl.N, cl.A.shape[1], cl.A.shape[1]))
        CtC = cl.C.transpose(0, 2, 1) @ cl.C
        for k in range(n_steps - 1, -1, -1):
            E = np.tensordot(cl.P, S[k + 1], axes=(1, 0))
            S[k] = CtC + cl.A.transpose(0, 2, 1) @ E @ cl.A
        ES = np.stack([np.tensordot(cl.P, S[k + 1], axes=(1, 0))
                       for k in range(n_steps)])  # E_i(S(k+1))
        self._ESW = ES @ cl.W  # (n_steps, N, n, r)
        self._ESWt = self._ESW.transpose(0, 1, 3, 2)
        self._At, self._Wt = cl.A.transpose(0, 2, 1), cl.W.transpose(0, 2, 1)
        self._CtD = cl.C.transpose(0, 2, 1) @ cl.D
        self._DtC = cl.D.transpose(0, 2, 1) @ cl.C
        self._DtD = cl.D.transpose(0, 2, 1) @ cl.D

    def _w(self, w, k):
        return w[k] if k < self.n_inputs else np.zeros(self.w_dim)

    def gram(self, w: np.ndarray) -> np.ndarray:
        """``E[T^* T] w`` (n_inputs, r), exactly."""
        cl, P = self.cl, self.cl.P
        n = cl.A.shape[1]
        s = np.zeros((cl.N, n, 1))  # s_i(k+1)
        Es = np.zeros((self.n_steps, cl.N, n, 1))  # E_i(s(k+1))
        for k in range(self.n_steps - 1, -1, -1):
            wk = self._w(w, k)[:, None]
            Es[k] = np.tensordot(P, s, axes=(1, 0))
            s = self._At @ (self._ESW[k] @ wk + Es[k]) + self._CtD @ wk
        m = np.zeros((cl.N, n, 1))  # m_i(k)
        out = np.empty((self.n_inputs, self.w_dim))
        for k in range(self.n_steps):
            wk, pik = self._w(w, k)[:, None], self.pi[k][:, None, None]
            xnext = cl.A @ m + pik * (cl.W @ wk)
            if k < self.n_inputs:
                out[k] = (self._ESWt[k] @ xnext + pik * (self._Wt @ Es[k])
                          + self._DtC @ m + pik * (self._DtD @ wk)).sum(axis=0)[:, 0]
            m = np.tensordot(P.T, xnext, axes=(1, 0))
        return out

    def evaluate(self, w, gradient: bool = False, label: str = "") -> Evaluation:
        """``E||z||^2 = <w, E[T^*T] w>`` (with ``Ts``) and the power step's direction."""
        w = np.asarray(w, dtype=float).reshape(self.n_inputs, self.w_dim)
        g = self.gram(w)
        self.forward_runs += 1
        nw = math.sqrt(self.Ts * float(np.sum(w * w)))
        nz = math.sqrt(max(self.Ts * float(np.sum(w * g)), 0.0))
        return Evaluation(w=w, norm_w=nw, norm_z=nz, gain=nz / nw if nw > 0 else 0.0,
                          label=label, gram=g if gradient else None)

    def small_signal_gram(self, w) -> np.ndarray:
        return self.gram(np.asarray(w, dtype=float).reshape(self.n_inputs, self.w_dim))


def enumerate_paths(cl: ClosedLoopMJLS, n_steps: int,
                    limit: int = 1 << 16) -> tuple[np.ndarray, np.ndarray]:
    """Every mode path of positive probability on ``n_steps`` samples, with its probability.

    Brute force (the oracle of :class:`MeanSquareProblem` on small examples); raises if
    more than ``limit`` paths would be needed.
    """
    if cl.N ** n_steps > limit:
        raise ValueError(f"enumerate_paths: {cl.N}^{n_steps} paths exceed limit = {limit}")
    paths, probs = [], []
    for path in itertools.product(range(cl.N), repeat=n_steps):
        p = cl.pi0[path[0]] * np.prod([cl.P[a, b] for a, b in itertools.pairwise(path)])
        if p > 0:
            paths.append(path)
            probs.append(p)
    return np.array(paths, dtype=int), np.array(probs)


def path_ltv(cl: ClosedLoopMJLS, path, n_inputs: int) -> LTV:
    """The loop along one mode path: an :class:`replicate.theory.l2gain.LTV`."""
    path = np.asarray(path, dtype=int)
    return LTV(cl.A[path], cl.W[path], cl.C[path], cl.D[path], n_inputs)


class PathEnsemble:
    """Deterministic ``w`` on an explicit set of paths with weights (expectation over them).

    With :func:`enumerate_paths` it is the exact expectation (the oracle of
    :class:`MeanSquareProblem`); with sampled paths and equal weights, a Monte Carlo one.
    Vectorized over the paths; same interface as :class:`MeanSquareProblem`.
    """

    def __init__(self, cl: ClosedLoopMJLS, paths, probs, n_inputs: int, Ts: float = 1.0):
        self.cl, self.paths = cl, np.asarray(paths, dtype=int)
        self.probs = np.asarray(probs, dtype=float)
        self.n_steps, self.n_inputs, self.Ts = self.paths.shape[1], n_inputs, float(Ts)
        self.w_dim = cl.W.shape[2]
        self.forward_runs = self.linearizations = 0

    def gram(self, w: np.ndarray) -> np.ndarray:
        cl, S = self.cl, self.paths.shape[0]
        n = cl.A.shape[1]
        x = np.zeros((S, n))
        z = np.empty((self.n_steps, S, cl.C.shape[1]))
        for k in range(self.n_steps):
            i = self.paths[:, k]
            wk = w[k] if k < self.n_inputs else np.zeros(self.w_dim)
            z[k] = np.einsum("spn,sn->sp", cl.C[i], x) + cl.D[i] @ wk
            x = np.einsum("snm,sm->sn", cl.A[i], x) + cl.W[i] @ wk
        lam = np.zeros((S, n))
        out = np.empty((self.n_inputs, self.w_dim))
        for k in range(self.n_steps - 1, -1, -1):
            i = self.paths[:, k]
            if k < self.n_inputs:
                g = (np.einsum("snr,sn->sr", cl.W[i], lam)
                     + np.einsum("spr,sp->sr", cl.D[i], z[k]))
                out[k] = self.probs @ g
            lam = np.einsum("snm,sn->sm", cl.A[i], lam) + np.einsum("spn,sp->sn", cl.C[i], z[k])
        return out

    evaluate = MeanSquareProblem.evaluate
    small_signal_gram = MeanSquareProblem.small_signal_gram


def _game_feasible(cl: ClosedLoopMJLS, gamma: float, n_steps: int, n_inputs: int,
                   reach: np.ndarray) -> bool:
    """The finite-horizon game ``E sum(|z|^2 - gamma^2 |w|^2) <= 0`` for adapted ``w``:
    ``gamma^2 I - W_i' E_i(X(k+1)) W_i - D_i' D_i > 0`` at every reachable (k, i)."""
    r = cl.W.shape[2]
    X = np.zeros_like(cl.A)
    At, Wt, Ct, Dt = (M.transpose(0, 2, 1) for M in (cl.A, cl.W, cl.C, cl.D))
    eye = np.eye(r)
    for k in range(n_steps - 1, -1, -1):
        E = np.tensordot(cl.P, X, axes=(1, 0))
        Xn = Ct @ cl.C + At @ E @ cl.A
        if k < n_inputs:
            R = gamma**2 * eye - Wt @ E @ cl.W - Dt @ cl.D
            R = np.where(reach[k][:, None, None], 0.5 * (R + R.transpose(0, 2, 1)), eye)
            try:
                c = np.linalg.cholesky(R)
            except np.linalg.LinAlgError:
                return False
            Y = np.linalg.solve(c, (At @ E @ cl.W + Ct @ cl.D).transpose(0, 2, 1))
            # an unreachable mode's X never enters a reachable mode's expectation
            Xn = np.where(reach[k][:, None, None], Xn + Y.transpose(0, 2, 1) @ Y, 0.0)
        X = 0.5 * (Xn + Xn.transpose(0, 2, 1))
    return True


def _bisect(ok, rtol: float, what: str) -> float:
    """Smallest gamma with ``ok(gamma)`` (monotone), to ``rtol``; doubling from 1."""
    lo, hi = 0.0, 1.0
    while not ok(hi):
        lo, hi = hi, 2 * hi
        if hi > 1e12:
            raise ValueError(f"{what}: no finite gain found (is the loop stable?)")
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi


def adapted_gain(cl: ClosedLoopMJLS, n_steps: int, n_inputs: int, rtol: float = 1e-6) -> float:
    """Finite-horizon gain over *adapted* ``w`` (``w(k)`` may depend on ``Theta(0..k)``).

    Exact up to ``rtol``: bisection on gamma of the Riccati difference game
    (:func:`_game_feasible`), from ``cl.pi0`` (only modes of positive probability at each
    sample constrain). Increases with the horizon to the norm (40) from ``pi0``.
    """
    reach = _distributions(cl, n_steps) > 0
    return _bisect(lambda g: _game_feasible(cl, g, n_steps, n_inputs, reach), rtol,
                   "adapted_gain")


def closed_loop_norm(cl: ClosedLoopMJLS, rtol: float = 1e-5, tol: float = 1e-10,
                     max_iter: int = 100000) -> float:
    """Infinite-horizon H-infinity norm over adapted ``w`` and every initial mode (40).

    Bisection on gamma of the coupled Riccati equations of
    :func:`replicate.theory.mjls.coupled_riccati` applied to the closed loop (an MJLS
    whose only input is dead: ``B = 0``, ``D = 0``): feasible iff conditions i)-iii) hold.
    """
    from replicate.theory.mjls import MJLS, coupled_riccati

    if np.any(cl.D != 0):
        raise ValueError("closed_loop_norm: the coupled Riccati form needs D = 0 "
                         "(no direct feedthrough of w)")
    n, p = cl.A.shape[1], cl.C.shape[1]
    sys = MJLS(A=cl.A, B=np.zeros((cl.N, n, 1)), W=cl.W, C=cl.C,
               D=np.zeros((cl.N, p, 1)), P=cl.P)

    warm = {"X": None}

    def ok(g):
        # the solution at a feasible larger gamma is a sub-solution: warm start from it
        out = coupled_riccati(sys, g, tol=tol, max_iter=max_iter, X0=warm["X"])
        if out.feasible:
            warm["X"] = out.X
        return out.feasible

    return _bisect(ok, rtol, "closed_loop_norm")
