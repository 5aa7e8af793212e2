"""The true plants of a batch over one control period: right-hand side and RK4.

N plants, each with its own parameters (:class:`replicate.arm.plant.PlantBatch`), are integrated
over one sampling period with the torque held (zero-order hold), by classical RK4 with
``substeps`` steps, exactly as :class:`replicate.simulation.simulate.Simulation` integrates one
plant: the same forward dynamics (the kernel :func:`replicate.arm.kernel.accelerations`, as
:func:`replicate.arm.model.forward_dynamics`), the external disturbance, the brake
spring-damper (A-SIM-3) and, new here, the smooth Coulomb friction ``Fc_j tanh(dq_j / v_s)``
(A-ROB-3).

The right-hand side is written once, for scalars *or* arrays (:func:`_rhs`), and runs in
one of two engines:

* ``numba``: compiled, one plant at a time in a loop (:func:`_integrate_numba`);
* ``numpy``: interpreted, all plants at once as arrays (:func:`_integrate_numpy`).

``benchmarks/batch.py`` times both. Layouts: a state row is ``[q1 q2 q3 dq1 dq2 dq3]``; a
parameter row is :data:`PARAMETER_LAYOUT`; a brake row is :data:`LOCK_LAYOUT`.

Examples
--------
>>> import numpy as np
>>> from replicate.arm.model import nominal_parameters
>>> from replicate.arm.plant import PlantBatch
>>> P = parameter_rows(PlantBatch.from_arms([nominal_parameters()]))
>>> x = integrate(np.zeros((1, 6)), np.array([[0.1, 0.0, 0.0]]), np.zeros((5, 3, 3)),
...               0.0, 0.001, 5, P, np.zeros((1, 10)), 0.02, np.ones(1, bool), "numpy")
>>> bool(x[0, 3] > 0)           # joint 1 accelerates under a positive torque
True
"""

from __future__ import annotations

import numpy as np

try:  # numba is optional at import time; the numpy engine needs nothing else
    import numba
    from numba.extending import register_jitable
except ImportError:  # pragma: no cover - numba is a declared dependency
    numba = None

    def register_jitable(fn):
        return fn

from replicate.arm.kernel import JITABLE, PARAMETER_ROW, accelerations

for _fn in JITABLE:  # the kernel, callable from compiled code (it does not import numba)
    register_jitable(_fn)

__all__ = ["ENGINES", "PARAMETER_LAYOUT", "LOCK_LAYOUT", "parameter_rows", "integrate",
           "default_engine"]

ENGINES = ("numba", "numpy")

PARAMETER_LAYOUT = PARAMETER_ROW + ("Fc1", "Fc2", "Fc3", "v_s")
"""The columns of a parameter row (SI units; ``v_s`` the Coulomb smoothing, rad/s)."""

LOCK_LAYOUT = ("pos1", "pos2", "pos3", "k1", "k2", "k3", "c1", "c2", "c3", "t_on")
"""The columns of a brake row: lock positions, stiffness and damping per joint (0 where a
joint is free), engagement time."""


def default_engine() -> str:
    """``numba`` when it can be imported, else ``numpy``."""
    return "numba" if numba is not None else "numpy"


def parameter_rows(plants) -> np.ndarray:
    """The (N, 18) parameter rows of a :class:`~replicate.arm.plant.PlantBatch`."""
    n = plants.size
    return np.hstack((plants.m, plants.I, plants.L[:, :2], plants.lc, plants.F, plants.Fc,
                      np.full((n, 1), plants.smoothing)))


@register_jitable
def _accel(q2, q3, d1, d2, d3, t1, t2, t3, p):
    """``M^-1 (tau - C dq - F dq)``: the kernel :func:`replicate.arm.kernel.accelerations`
    (as :func:`replicate.arm.model.forward_dynamics`) with numpy's (or numba's) sine and
    cosine."""
    return accelerations(np.cos(q2), np.cos(q3), np.cos(q2 + q3), np.sin(q2), np.sin(q3),
                         np.sin(q2 + q3), d1, d2, d3, t1, t2, t3, p)


@register_jitable
def _rhs(t, x, u1, u2, u3, w, p, lk, lag):
    """``d/dt [q; dq]`` under motor torque ``u``, disturbance ``w`` (3,), brakes, Coulomb."""
    q1, q2, q3, d1, d2, d3 = x
    s = 1.0 - np.exp(-np.maximum(t - lk[9], 0.0) / lag)  # brake engagement (A-SIM-3)
    v1 = (u1 + w[0]) - s * (lk[3] * (q1 - lk[0]) + lk[6] * d1)
    v2 = (u2 + w[1]) - s * (lk[4] * (q2 - lk[1]) + lk[7] * d2)
    v3 = (u3 + w[2]) - s * (lk[5] * (q3 - lk[2]) + lk[8] * d3)
    v1 = v1 - p[14] * np.tanh(d1 / p[17])  # smooth Coulomb friction (A-ROB-3)
    v2 = v2 - p[15] * np.tanh(d2 / p[17])
    v3 = v3 - p[16] * np.tanh(d3 / p[17])
    a1, a2, a3 = _accel(q2, q3, d1, d2, d3, v1, v2, v3, p)
    return (d1, d2, d3, a1, a2, a3)


@register_jitable
def _axpy(x, a, k):
    return (x[0] + a * k[0], x[1] + a * k[1], x[2] + a * k[2],
            x[3] + a * k[3], x[4] + a * k[4], x[5] + a * k[5])


@register_jitable
def _combine(x, h6, k1, k2, k3, k4):
    return (x[0] + h6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]),
            x[1] + h6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]),
            x[2] + h6 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2]),
            x[3] + h6 * (k1[3] + 2 * k2[3] + 2 * k3[3] + k4[3]),
            x[4] + h6 * (k1[4] + 2 * k2[4] + 2 * k3[4] + k4[4]),
            x[5] + h6 * (k1[5] + 2 * k2[5] + 2 * k3[5] + k4[5]))


@register_jitable
def _rk4(x, u1, u2, u3, W, t, h, nsub, p, lk, lag):
    """``nsub`` RK4 steps of size ``h`` from ``t`` (as ``Simulation._integrate``);
    ``W[j, s]`` is the disturbance at ``t + j h`` (s = 0), ``+ h/2`` (1) and ``+ h`` (2)."""
    for j in range(nsub):
        tj = t + j * h
        k1 = _rhs(tj, x, u1, u2, u3, W[j, 0], p, lk, lag)
        k2 = _rhs(tj + h / 2, _axpy(x, h / 2, k1), u1, u2, u3, W[j, 1], p, lk, lag)
        k3 = _rhs(tj + h / 2, _axpy(x, h / 2, k2), u1, u2, u3, W[j, 1], p, lk, lag)
        k4 = _rhs(tj + h, _axpy(x, h, k3), u1, u2, u3, W[j, 2], p, lk, lag)
        x = _combine(x, h / 6, k1, k2, k3, k4)
    return x


def _integrate_numpy(X, TAU, W, t, h, nsub, P, LK, lag, alive):
    idx = np.flatnonzero(alive)
    out = X.copy()
    if idx.size == 0:
        return out
    x = tuple(X[idx, i] for i in range(6))
    with np.errstate(all="ignore"):  # a diverging plant is flagged by the caller
        y = _rk4(x, TAU[idx, 0], TAU[idx, 1], TAU[idx, 2], W, t, h, nsub,
                 P[idx].T, LK[idx].T, lag)
    out[idx] = np.stack(y, axis=1)
    return out


if numba is not None:
    @numba.njit(cache=True)
    def _integrate_numba(X, TAU, W, t, h, nsub, P, LK, lag, alive):  # pragma: no cover
        out = X.copy()
        for b in range(X.shape[0]):
            if alive[b]:
                x = (X[b, 0], X[b, 1], X[b, 2], X[b, 3], X[b, 4], X[b, 5])
                y = _rk4(x, TAU[b, 0], TAU[b, 1], TAU[b, 2], W, t, h, nsub, P[b], LK[b], lag)
                out[b, 0], out[b, 1], out[b, 2] = y[0], y[1], y[2]
                out[b, 3], out[b, 4], out[b, 5] = y[3], y[4], y[5]
        return out


def integrate(X, TAU, W, t: float, h: float, nsub: int, P, LK, lag: float, alive,
              engine: str) -> np.ndarray:
    """The states of the batch after one control period (a new (N, 6) array).

    Parameters
    ----------
    X : ndarray (N, 6)
        States at ``t``.
    TAU : ndarray (N, 3)
        Motor torques held over the period.
    W : ndarray (nsub, 3, 3)
        Disturbance at the RK4 stage times (see :func:`_rk4`).
    t, h, nsub : float, float, int
        Start time, step ``Ts / substeps`` and number of steps.
    P, LK : ndarray (N, 18), (N, 10)
        Parameter rows and brake rows.
    lag : float
        Brake engagement time constant, s.
    alive : ndarray of bool (N,)
        Plants to integrate; the others keep their state.
    engine : str
        ``numba`` or ``numpy``.
    """
    if engine == "numba":
        if numba is None:
            raise ValueError("engine = 'numba': numba is not installed (pip install numba)")
        return _integrate_numba(X, TAU, W, float(t), float(h), int(nsub), P, LK,
                                float(lag), alive)
    if engine == "numpy":
        return _integrate_numpy(X, TAU, W, t, h, nsub, P, LK, lag, alive)
    raise ValueError(f"engine = {engine!r}: expected one of {', '.join(ENGINES)}")
