"""Empirical L2 gains of sampled closed loops: power iteration, amplitude scaling, floors.

Robot-agnostic. A closed loop simulated sample by sample,

    x_{k+1} = f_k(x_k, w_k),    z_k = h_k(x_k, w_k),    x_0 given,

with the disturbance ``w`` held over each sampling period ``Ts`` (zero-order hold), nonzero
on the first ``n_inputs`` samples and ``z`` recorded on ``n_steps >= n_inputs`` samples,
has on that horizon the empirical L2 gain

    gamma_N = sup_w ||z(w) - z(0)||_2 / ||w||_2,     ||v||_2^2 = Ts sum_k |v_k|^2,

measured on the deviation from the undisturbed response ``z(0)`` (zero for a loop at rest).
Every number this module reports as a gain is the ratio of one actual forward run
(:meth:`GainProblem.evaluate`), so it is a *lower bound* of the true supremum on that
horizon; the methods below only search for a good ``w``:

* **power iteration** (:func:`power_iteration`): ``w <- a T_w^*(z(w) - z(0)) / ||.||``,
  alternating a forward run and an adjoint run of the loop linearized along the trajectory
  of ``w`` (:class:`LTV`; Jacobians analytic or by finite differences, :func:`fd_jacobian`).
  On a linear loop ``T_w = T`` and this is the power method on ``T^* T``: it converges to
  the finite-horizon norm, which tends to the H-infinity norm of a stable LTI system as the
  horizon grows (``tests/theory/test_l2gain.py``); :func:`top_singular` is its Lanczos (ARPACK)
  acceleration on the linearization;
* **amplitude scaling** (:func:`estimate_gain`): the iteration at several levels
  ``||w||_2 = a`` probes the nonlinearity;
* **floors**: a chirp and a seeded random disturbance at every level (:func:`chirp`).

Examples
--------
A first-order lag ``x+ = 0.9 x + w, z = x`` has H-infinity norm ``1 / (1 - 0.9) = 10``:

>>> lti = LTV.lti([[0.9]], [[1.0]], [[1.0]], [[0.0]], n_steps=400, n_inputs=400)
>>> est = estimate_gain(GainProblem(lti, Ts=0.01), [1.0], iterations=30)
>>> bool(9.8 < est.gain <= 10.0)
True
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

__all__ = [
    "LTV",
    "Trace",
    "ClosedLoop",
    "StepMap",
    "fd_jacobian",
    "strided_samples",
    "ltv_from_jacobians",
    "Evaluation",
    "GainProblem",
    "power_iteration",
    "top_singular",
    "chirp",
    "GainEstimate",
    "estimate_gain",
]


def _positive_int(value, key: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ValueError(f"{key} = {value!r}: must be an integer >= 1")
    return int(value)


# --------------------------------------------------------------------------- linear loops
@dataclass
class LTV:
    """A linear time-varying loop ``x+ = A_k x + B_k w_k, z_k = C_k x + D_k w_k, x_0 = 0``.

    Arrays are stacked over the ``n_steps`` samples (leading axis); ``w`` acts on the first
    ``n_inputs`` samples only. :meth:`adjoint` is the exact adjoint of :meth:`forward` for
    the plain inner products ``sum_k v_k' u_k`` (the ``Ts`` of the L2 norms cancels).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    n_inputs: int

    def __post_init__(self) -> None:
        N = self.A.shape[0]
        for key in ("B", "C", "D"):
            if getattr(self, key).shape[0] != N:
                raise ValueError(f"LTV: {key} has {getattr(self, key).shape[0]} samples, "
                                 f"A has {N}")
        if not 1 <= self.n_inputs <= N:
            raise ValueError(f"LTV: n_inputs = {self.n_inputs} must be in 1..{N}")

    @classmethod
    def lti(cls, A, B, C, D, n_steps: int, n_inputs: int) -> LTV:
        """The LTI loop ``(A, B, C, D)`` on a horizon (arrays broadcast, not copied)."""
        n_steps = _positive_int(n_steps, "n_steps")
        n_inputs = _positive_int(n_inputs, "n_inputs")
        mats = [np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C, D)]
        return cls(*(np.broadcast_to(M, (n_steps, *M.shape)) for M in mats),
                   n_inputs=n_inputs)

    @property
    def n_steps(self) -> int:
        return self.A.shape[0]

    @property
    def w_dim(self) -> int:
        return self.B.shape[2]

    def forward(self, w: np.ndarray) -> np.ndarray:
        """``z`` (n_steps, p) of the input ``w`` (n_inputs, m), from ``x_0 = 0``."""
        x = np.zeros(self.A.shape[1])
        z = np.empty((self.n_steps, self.C.shape[1]))
        for k in range(self.n_steps):
            if k < self.n_inputs:
                z[k] = self.C[k] @ x + self.D[k] @ w[k]
                x = self.A[k] @ x + self.B[k] @ w[k]
            else:
                z[k] = self.C[k] @ x
                x = self.A[k] @ x
        return z

    def adjoint(self, v: np.ndarray) -> np.ndarray:
        """``T^* v`` (n_inputs, m) for an output sequence ``v`` (n_steps, p)."""
        lam = np.zeros(self.A.shape[1])  # costate lambda_{k+1}
        g = np.empty((self.n_inputs, self.w_dim))
        for k in range(self.n_steps - 1, -1, -1):
            if k < self.n_inputs:
                g[k] = self.B[k].T @ lam + self.D[k].T @ v[k]
            lam = self.A[k].T @ lam + self.C[k].T @ v[k]
        return g


@dataclass
class Trace:
    """A forward run: the output ``z`` (n_steps, p), what :meth:`ClosedLoop.linearize`
    needs (``data``) and scalar diagnostics (``info``)."""

    z: np.ndarray
    data: object = None
    info: dict = field(default_factory=dict)


class ClosedLoop(Protocol):
    """What the estimators need from a closed loop: its horizon, a forward run and the
    linearization along a forward run (an :class:`LTV` on the same horizon)."""

    Ts: float
    n_steps: int
    n_inputs: int
    w_dim: int

    def simulate(self, w: np.ndarray) -> Trace: ...

    def linearize(self, trace: Trace, w: np.ndarray) -> LTV: ...


def fd_jacobian(fun: Callable, x, w, eps: float = 1e-6,
                guard: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians ``(d fun/dx, d fun/dw)`` of ``fun(x, w) -> y`` by finite differences.

    Step ``eps * max(1, |value|)`` per coordinate. ``guard=False``: forward differences
    (for smooth maps; ``1 + dim`` evaluations). ``guard=True``: the forward and the
    backward difference; when they agree (the map is smooth there) their mean, the central
    difference, otherwise the one of smaller norm: for a map smooth on pieces (a mode
    switch at a boundary) that is the derivative of the piece holding the point, not the
    jump.

    >>> Jx, Jw = fd_jacobian(lambda x, w: np.array([x[0] ** 2 + 3 * w[0]]), [2.0], [0.0])
    >>> round(float(Jx[0, 0]), 6), round(float(Jw[0, 0]), 6)
    (4.0, 3.0)
    >>> Jx, _ = fd_jacobian(lambda x, w: np.array([x[0] + (x[0] >= 1.0)]), [1.0], [0.0])
    >>> round(float(Jx[0, 0]), 6)          # the step at 1.0 is not differentiated
    1.0
    """
    x = np.asarray(x, dtype=float)
    w = np.asarray(w, dtype=float)
    y0 = np.asarray(fun(x, w), dtype=float)
    v = np.concatenate((x, w))
    J = np.empty((y0.size, v.size))
    for i in range(v.size):
        h = eps * max(1.0, abs(v[i]))
        vp = v.copy()
        vp[i] += h
        fwd = (np.asarray(fun(vp[: x.size], vp[x.size:]), dtype=float) - y0) / h
        if not guard:
            J[:, i] = fwd
            continue
        vm = v.copy()
        vm[i] -= h
        bwd = (y0 - np.asarray(fun(vm[: x.size], vm[x.size:]), dtype=float)) / h
        big = max(np.abs(fwd).max(initial=0.0), np.abs(bwd).max(initial=0.0))
        if np.abs(fwd - bwd).max(initial=0.0) <= 0.1 * big + 1e-6:
            J[:, i] = 0.5 * (fwd + bwd)
        else:
            J[:, i] = fwd if np.linalg.norm(fwd) <= np.linalg.norm(bwd) else bwd
    return J[:, : x.size], J[:, x.size:]


def _interpolate(ks: list[int], mats: np.ndarray, n: int) -> np.ndarray:
    """Linear interpolation over the samples ``0..n-1`` of matrices known at ``ks``."""
    if len(ks) == n:
        return mats
    out = np.empty((n, *mats.shape[1:]))
    for j in range(len(ks) - 1):
        k0, k1 = ks[j], ks[j + 1]
        s = (np.arange(k0, k1) - k0) / (k1 - k0)
        out[k0:k1] = (1 - s)[:, None, None] * mats[j] + s[:, None, None] * mats[j + 1]
    out[ks[-1]:] = mats[-1]
    return out


def strided_samples(n: int, stride: int, dense=()) -> list[int]:
    """The samples ``0, stride, 2 stride, ..., n - 1`` where Jacobians are evaluated, plus
    every sample in ``dense`` (e.g. just after a switch, where the loop changes fast).

    >>> strided_samples(10, 4), strided_samples(10, 4, dense=range(1, 3))
    ([0, 4, 8, 9], [0, 1, 2, 4, 8, 9])
    """
    ks = set(range(0, n, _positive_int(stride, "stride"))) | {n - 1}
    ks |= {int(k) for k in dense if 0 <= k < n}
    return sorted(ks)


def ltv_from_jacobians(ks: list[int], jacs: list, n_steps: int, n_inputs: int,
                       n_x: int) -> LTV:
    """An :class:`LTV` from Jacobians ``(d[f; h]/dx, d[f; h]/dw)`` at the samples ``ks``
    (interpolated linearly in between)."""
    Jx = np.array([j[0] for j in jacs])
    Jw = np.array([j[1] for j in jacs])
    Jx, Jw = _interpolate(ks, Jx, n_steps), _interpolate(ks, Jw, n_steps)
    return LTV(Jx[:, :n_x], Jw[:, :n_x], Jx[:, n_x:], Jw[:, n_x:], n_inputs)


@dataclass
class StepMap:
    """A closed loop given by its one-step map ``f(k, x, w)`` and output ``h(k, x, w)``.

    ``jacobian(k, x, w) -> (A, B, C, D)`` gives analytic Jacobians; without it they are
    :func:`fd_jacobian` of ``[f; h]`` at every ``stride``-th sample, linearly interpolated.
    """

    f: Callable
    h: Callable
    x0: np.ndarray
    Ts: float
    n_steps: int
    n_inputs: int
    w_dim: int
    jacobian: Callable | None = None
    fd_step: float = 1e-6
    stride: int = 1

    def _w(self, w, k):
        return w[k] if k < self.n_inputs else np.zeros(self.w_dim)

    def simulate(self, w: np.ndarray) -> Trace:
        x = np.asarray(self.x0, dtype=float)
        xs, zs = [], []
        for k in range(self.n_steps):
            xs.append(x)
            zs.append(np.asarray(self.h(k, x, self._w(w, k)), dtype=float))
            x = np.asarray(self.f(k, x, self._w(w, k)), dtype=float)
        return Trace(z=np.array(zs), data=xs)

    def linearize(self, trace: Trace, w: np.ndarray) -> LTV:
        xs = trace.data
        n_x = len(self.x0)
        if self.jacobian is not None:
            mats = [self.jacobian(k, xs[k], self._w(w, k)) for k in range(self.n_steps)]
            A, B, C, D = (np.array(m) for m in zip(*mats, strict=True))
            return LTV(A, B, C, D, self.n_inputs)
        ks = strided_samples(self.n_steps, self.stride)
        jacs = [fd_jacobian(lambda x, wk, k=k: np.concatenate(
            (self.f(k, x, wk), self.h(k, x, wk))), xs[k], self._w(w, k), self.fd_step)
            for k in ks]
        return ltv_from_jacobians(ks, jacs, self.n_steps, self.n_inputs, n_x)


# --------------------------------------------------------------------------- evaluations
@dataclass
class Evaluation:
    """One forward run: the disturbance, its L2 norm, the deviation's, their ratio and
    (if asked) ``gram = T_w^*(z(w) - z(0))``, the direction of the next power step."""

    w: np.ndarray
    norm_w: float
    norm_z: float
    gain: float
    label: str
    gram: np.ndarray | None = None
    info: dict = field(default_factory=dict)
    trace: Trace | None = field(default=None, repr=False)


class GainProblem:
    """A :class:`ClosedLoop` with its undisturbed response: the estimators' interface.

    ``evaluate(w)`` runs the loop and returns the ratio ``||z(w) - z(0)|| / ||w||``;
    ``small_signal_gram(w)`` applies ``T^* T`` of the linearization along the undisturbed
    run (computed once, on first use).
    """

    def __init__(self, loop: ClosedLoop, Ts: float | None = None) -> None:
        self.loop = loop
        self.Ts = float(Ts if Ts is not None else loop.Ts)
        if not (math.isfinite(self.Ts) and self.Ts > 0):
            raise ValueError(f"Ts = {self.Ts!r}: the sampling period must be > 0")
        self.n_inputs, self.w_dim = loop.n_inputs, loop.w_dim
        self.forward_runs = 0
        self.linearizations = 0
        zero = np.zeros((self.n_inputs, self.w_dim))
        if isinstance(loop, LTV):
            self.baseline, self._trace0 = np.zeros((loop.n_steps, loop.C.shape[1])), None
        else:
            self._trace0 = loop.simulate(zero)
            self.forward_runs += 1
            self.baseline = self._trace0.z
        self._ltv0 = None

    @property
    def undisturbed(self) -> Trace | None:
        """The forward run with ``w = 0`` (None for an :class:`LTV`, whose is zero)."""
        return self._trace0

    def _norm(self, v: np.ndarray) -> float:
        return math.sqrt(self.Ts * float(np.sum(v * v)))

    def evaluate(self, w, gradient: bool = False, label: str = "") -> Evaluation:
        """Forward run of ``w``; with ``gradient`` also the adjoint along its trajectory."""
        w = np.asarray(w, dtype=float).reshape(self.n_inputs, self.w_dim)
        loop = self.loop
        if isinstance(loop, LTV):
            trace = Trace(z=loop.forward(w))
        else:
            trace = loop.simulate(w)
        self.forward_runs += 1
        dz = trace.z - self.baseline
        nw, nz = self._norm(w), self._norm(dz)
        gram = None
        if gradient:
            ltv = loop if isinstance(loop, LTV) else loop.linearize(trace, w)
            self.linearizations += 0 if isinstance(loop, LTV) else 1
            gram = ltv.adjoint(dz)
        return Evaluation(w=w, norm_w=nw, norm_z=nz, gain=nz / nw if nw > 0 else 0.0,
                          label=label, gram=gram, info=dict(trace.info), trace=trace)

    def small_signal_gram(self, w) -> np.ndarray:
        """``T^* T w`` of the linearization along the undisturbed run."""
        if self._ltv0 is None:
            if isinstance(self.loop, LTV):
                self._ltv0 = self.loop
            else:
                self._ltv0 = self.loop.linearize(self._trace0,
                                                 np.zeros((self.n_inputs, self.w_dim)))
                self.linearizations += 1
        w = np.asarray(w, dtype=float).reshape(self.n_inputs, self.w_dim)
        return self._ltv0.adjoint(self._ltv0.forward(w))


def power_iteration(problem, w0, iterations: int, rtol: float = 1e-6,
                    label: str = "power") -> list[Evaluation]:
    """The power iteration at the amplitude ``||w0||_2``: ``iterations`` adjoint steps.

    Returns every forward evaluation (``iterations + 1`` at most; it stops early when the
    ratio changes by less than ``rtol`` relative). ``problem`` has ``evaluate`` as
    :class:`GainProblem`.
    """
    if isinstance(iterations, bool) or not isinstance(iterations, int) or iterations < 0:
        raise ValueError(f"iterations = {iterations!r}: must be an integer >= 0")
    w = np.asarray(w0, dtype=float)
    amp = math.sqrt(float(np.sum(w * w)))
    if amp == 0:
        raise ValueError("power_iteration: the starting disturbance is zero")
    out: list[Evaluation] = []
    for i in range(iterations + 1):
        ev = problem.evaluate(w, gradient=i < iterations, label=f"{label} {i}")
        out.append(ev)
        if i == iterations or (i > 0 and abs(ev.gain - out[-2].gain) <= rtol * ev.gain):
            break
        gn = math.sqrt(float(np.sum(ev.gram * ev.gram)))
        if gn == 0:
            break
        w = ev.gram * (amp / gn)
    return out


def top_singular(gram: Callable, shape: tuple[int, int], start=None, maxiter: int = 40,
                 tol: float = 1e-7) -> tuple[float, np.ndarray]:
    """Largest singular value of ``T`` and its input direction, from ``gram(w) = T^* T w``.

    The power iteration accelerated by Lanczos: the same forward/adjoint products, but the
    top Ritz pair of the Krylov space they span (full reorthogonalization), which on long
    horizons (clustered singular values) needs far fewer products than the plain
    iteration. At most ``maxiter`` products; stops when the Ritz value changes by less
    than ``tol`` (relative). Returns ``(sigma, w)`` with ``w`` of unit Euclidean norm.

    >>> M = np.diag([1.0, 4.0, 9.0])
    >>> sigma, w = top_singular(lambda v: M @ v, (3, 1), start=np.ones(3))
    >>> round(sigma, 9), np.abs(w.ravel()).round(6).tolist()
    (3.0, [0.0, 0.0, 1.0])
    """
    maxiter = _positive_int(maxiter, "maxiter")
    size = shape[0] * shape[1]
    v = np.ones(size) if start is None else np.asarray(start, dtype=float).ravel().copy()
    Q = np.zeros((min(maxiter, size) + 1, size))
    Q[0] = v / np.linalg.norm(v)
    alpha, beta, top = [], [], None
    for j in range(min(maxiter, size)):
        r = np.asarray(gram(Q[j].reshape(shape)), dtype=float).ravel()
        alpha.append(float(Q[j] @ r))
        for _ in range(2):  # full reorthogonalization, twice is enough
            r -= Q[: j + 1].T @ (Q[: j + 1] @ r)
        vals, vecs = np.linalg.eigh(np.diag(alpha) + np.diag(beta, 1) + np.diag(beta, -1))
        b = float(np.linalg.norm(r))
        done = top is not None and abs(vals[-1] - top) <= tol * abs(vals[-1])
        top = float(vals[-1])
        if done or b <= 1e-13 * max(1.0, abs(top)) or j + 1 == min(maxiter, size):
            break
        beta.append(b)
        Q[j + 1] = r / b
    w = Q[: len(alpha)].T @ vecs[:, -1]
    return math.sqrt(max(top, 0.0)), (w / np.linalg.norm(w)).reshape(shape)


def chirp(n: int, Ts: float, m: int, band_hz: tuple[float, float], rng=None) -> np.ndarray:
    """A logarithmic chirp from ``band_hz[0]`` to ``band_hz[1]`` over ``n`` samples, on a
    unit direction of the ``m`` channels (seeded random if ``rng``, else equal); unit
    Euclidean norm.

    >>> c = chirp(100, 0.01, 2, (0.1, 10.0))
    >>> c.shape, round(float(np.linalg.norm(c)), 12)
    ((100, 2), 1.0)
    """
    f0, f1 = (float(v) for v in band_hz)
    if not 0 < f0 < f1:
        raise ValueError(f"band_hz = {list(band_hz)}: needs 0 < low < high")
    t = np.arange(n) * Ts
    T = max(n * Ts, Ts)
    phase = 2 * math.pi * f0 * T / math.log(f1 / f0) * ((f1 / f0) ** (t / T) - 1.0)
    d = rng.standard_normal(m) if rng is not None else np.ones(m)
    out = np.sin(phase)[:, None] * (d / np.linalg.norm(d))[None, :]
    return out / np.linalg.norm(out)


@dataclass
class GainEstimate:
    """Outcome of :func:`estimate_gain`.

    ``gain`` is the largest ratio of any forward run (``worst`` is that run);
    ``small_signal_gain`` the largest singular value of the linearization along the
    undisturbed run (not a forward ratio); ``levels`` one record per amplitude.
    """

    gain: float
    worst: Evaluation
    small_signal_gain: float
    levels: list
    forward_runs: int
    linearizations: int
    time_s: float


def _unit(v: np.ndarray) -> np.ndarray:
    return v / math.sqrt(float(np.sum(v * v)))


# long: one loop over the amplitudes with the power iteration and the two floors, recorded
# per level; splitting it would only pass the same eight locals around
def estimate_gain(problem, amplitudes, *, iterations: int = 3, linear_maxiter: int = 40,
                  rtol: float = 1e-6, band_hz: tuple[float, float] = (0.05, 20.0),
                  seed: int = 0, scale: Callable | None = None,
                  floors: str = "largest", search: str = "largest") -> GainEstimate:
    """Empirical L2 gain: small-signal direction, then power iteration and floors per level.

    1. the input direction ``d`` of the largest singular value of the linearization along
       the undisturbed run (:func:`top_singular`, started from a chirp);
    2. for each amplitude ``a``: the run of ``a d``; at the largest amplitude (with
       ``search="all"``: at every one) :func:`power_iteration` from it, ``iterations``
       adjoint steps (in the small-signal limit ``d`` is already the optimum), and the
       floors ``a chirp`` and ``a random`` (forward runs only; ``floors="all"``: at every
       amplitude).

    ``amplitudes`` are L2 norms of ``w``; ``scale(level, d) -> a`` converts them first when
    the levels are in other units. Returns the largest ratio of all forward runs.
    """
    t0 = time.perf_counter()
    levels_in = list(amplitudes)
    if not levels_in or not all(math.isfinite(a) and a > 0 for a in levels_in):
        raise ValueError(f"amplitudes = {levels_in}: need at least one, all > 0")
    for key, val in (("floors", floors), ("search", search)):
        if val not in ("largest", "all"):
            raise ValueError(f"{key} = {val!r}: 'largest' or 'all'")
    iterations = int(iterations)
    shape = (problem.n_inputs, problem.w_dim)
    rng = np.random.default_rng(seed)
    c = chirp(shape[0], problem.Ts, shape[1], band_hz, rng)
    sigma, d = top_singular(problem.small_signal_gram, shape, start=c, maxiter=linear_maxiter)
    if float(np.sum(d * c)) < 0:
        d = -d
    r = _unit(rng.standard_normal(shape))
    levels, best = [], None
    for level in levels_in:
        a = float(scale(level, d)) if scale is not None else float(level)
        wn = a / math.sqrt(problem.Ts)  # ||a v||_2 = a for a unit Euclidean v
        n_it = iterations if search == "all" or level == max(levels_in) else 0
        evs = power_iteration(problem, wn * d, n_it, rtol, label="power")
        fl = []
        if floors == "all" or level == max(levels_in):
            fl = [problem.evaluate(wn * c, label="chirp"),
                  problem.evaluate(wn * r, label="random")]
        top = max(evs + fl, key=lambda e: e.gain)
        best = top if best is None or top.gain > best.gain else best
        for e in evs + fl:
            if e is not best:
                e.trace = None
        levels.append({"level": float(level), "norm_w": a,
                       "power": [e.gain for e in evs],
                       "chirp": fl[0].gain if fl else float("nan"),
                       "random": fl[1].gain if fl else float("nan"),
                       "best": top.gain, "best_label": top.label, "info": top.info})
    return GainEstimate(gain=best.gain, worst=best, small_signal_gain=sigma, levels=levels,
                        forward_runs=problem.forward_runs,
                        linearizations=problem.linearizations,
                        time_s=time.perf_counter() - t0)
