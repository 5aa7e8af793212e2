"""The bound rule of the weighted quasi-LPV readings, on the design problem at rest (A-QLPV-17).

At rest (``rho = 0``, ``dq = 0``) the design model (11) is three decoupled double
integrators, ``A = [[0, 0], [1, 0]]`` and ``B1 = B2 = [1; 0]`` per joint on the error state
``[de; e]``, with ``z = [v de; w e; u]``. With ``eps = 1 - gamma^-2`` the smallest solution
``P`` of the H-infinity Riccati equation ``A'P + PA + C1'C1 - eps P B B' P = 0`` gives the
central gain ``K = B'P`` of eq. (13) (``X = P^-1``), and LMI (12) with ``X >= I / k_max`` is
feasible at ``gamma`` exactly when ``lambda_max(P(gamma)) <= k_max`` (every feasible ``X^-1``
lies above ``P``). So, at rest, ``gamma(k_max)`` solves ``lambda_max(P(gamma)) = k_max``.

The rule (A-QLPV-17): a weighted reading's ``k_max`` is the largest bound whose at-rest
design has its fastest closed-loop pole within ``|lambda| Ts <= r`` with ``r = 0.1``, the
sampled-data rule of A-QLPV-6; a reading that cannot meet ``r = 0.1`` at any bound (its
fastest pole stays above ``0.1 / Ts`` as ``gamma -> oo``) takes the smallest ``r`` in steps of
0.1 that it can meet, and where the certified design over the velocity box is infeasible
at that bound, the next multiple (the at-rest problem is the easiest point of the box). The
bound is rounded down to four significant digits (a smaller
bound keeps the rule).

Examples
--------
>>> d = at_rest(1.0, 1.0, math.inf)  # LQR limit: K = [sqrt(3), 1]
>>> [round(x, 4) for x in d["K"]], round(d["bound"], 4)
([1.7321, 1.0], 2.7321)
>>> k, g, r = bound_rule(1.0, 180 / math.pi, 0.005)
>>> k, round(g, 3), r
(828.1, 1.216, 0.1)
>>> bound_rule(180 / math.pi, 180 / math.pi, 0.005)[::2]
(3343.0, 0.3)
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import solve_continuous_are

__all__ = ["at_rest", "gamma_at_bound", "bound_at", "bound_rule", "sensitivity"]

_A = np.array([[0.0, 0.0], [1.0, 0.0]])  # [de; e]: d(de)/dt = u + w, de/dt = de
_B = np.array([[1.0], [0.0]])


def at_rest(v: float, w: float, gamma: float) -> dict:
    """The central design at rest of one joint at level ``gamma`` (``inf``: the LQR limit).

    Returns ``P``, ``K = B'P`` (velocity gain, position gain), the closed-loop ``poles``,
    ``bound`` = ``lambda_max(P)`` (the smallest ``k_max`` for this ``gamma``), ``fastest``
    and ``slowest`` (the largest ``|lambda|`` and the smallest decay rate ``-Re lambda``).
    """
    eps = 1.0 if math.isinf(gamma) else 1.0 - gamma**-2
    if not eps > 0:
        raise ValueError(f"gamma = {gamma}: must be > 1 (the infimum of this problem)")
    P = solve_continuous_are(_A, _B, np.diag([v * v, w * w]), np.array([[1.0 / eps]]))
    K = (_B.T @ P).ravel()
    poles = np.linalg.eigvals(_A - _B @ K[None, :])
    return {"P": P, "K": K.tolist(), "poles": poles, "bound": float(np.linalg.eigvalsh(P)[-1]),
            "fastest": float(np.max(np.abs(poles))), "slowest": float(np.min(-poles.real))}


def _solve_gamma(f, target: float, *, increasing: bool) -> float:
    """``gamma`` in (1, oo) where ``f(gamma) = target`` for ``f`` monotone in gamma, by
    bisection on ``log(gamma - 1)``; ``inf`` when ``f(inf)`` is already past the target."""
    lo, hi = math.log(1e-9), math.log(1e6)
    at_inf = f(math.inf)
    if (at_inf >= target) if increasing else (at_inf <= target):
        pass
    else:
        return math.inf
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        val = f(1.0 + math.exp(mid))
        if (val < target) == increasing:
            lo = mid
        else:
            hi = mid
    return 1.0 + math.exp(0.5 * (lo + hi))


def gamma_at_bound(v: float, w: float, k_max: float) -> float:
    """The smallest ``gamma`` of the at-rest problem under ``X >= I / k_max`` (``inf``: no
    finite ``gamma``, the bound is below the LQR limit's ``lambda_max(P)``)."""
    if at_rest(v, w, math.inf)["bound"] >= k_max:
        return math.inf
    return _solve_gamma(lambda g: at_rest(v, w, g)["bound"], k_max, increasing=False)


def bound_at(v: float, w: float, Ts: float, r: float) -> float:
    """The largest ``k_max`` whose at-rest design has ``|lambda|max Ts <= r``, rounded down to
    four significant digits (``nan`` when no bound meets ``r``)."""
    if at_rest(v, w, math.inf)["fastest"] * Ts > r:
        return math.nan
    gamma = _solve_gamma(lambda g: at_rest(v, w, g)["fastest"], r / Ts, increasing=False)
    k = at_rest(v, w, gamma)["bound"]
    digits = 3 - math.floor(math.log10(k))
    return float(math.floor(k * 10**digits) / 10**digits)


def bound_rule(v: float, w: float, Ts: float, ratio: float = 0.1) -> tuple[float, float, float]:
    """``(k_max, gamma at rest, r)`` at the smallest ``r``, a multiple of ``ratio``, that
    the at-rest design can meet (module docstring)."""
    fast_inf = at_rest(v, w, math.inf)["fastest"]
    r = round(max(1, math.ceil(round(fast_inf * Ts / ratio, 9))) * ratio, 10)
    k = bound_at(v, w, Ts, r)
    return k, gamma_at_bound(v, w, k), r


def sensitivity(v: float, w: float, k_max: float, rel=(-0.01, 0.01)) -> dict[str, float]:
    """``gamma`` at rest at ``k_max (1 + rel)`` for each relative change (A-QLPV-17)."""
    return {f"{x:+.0%}": gamma_at_bound(v, w, k_max * (1 + x)) for x in rel}
