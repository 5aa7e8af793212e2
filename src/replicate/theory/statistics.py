"""Statistics of Monte Carlo studies, robot-agnostic: the interval of a fraction.

Examples
--------
>>> [round(v, 4) for v in wilson(8, 10)]
[0.4902, 0.9433]
"""

from __future__ import annotations

import math

__all__ = ["wilson"]


def wilson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """The Wilson score interval of the fraction ``k / n`` (NaN, NaN for ``n = 0``).

    ``(p + z^2/2n -+ z sqrt(p (1 - p)/n + z^2/4n^2)) / (1 + z^2/n)``, ``p = k/n``, ``z`` the
    normal quantile of ``(1 + confidence)/2``; computed by :func:`scipy.stats.binomtest`.

    >>> [round(v, 4) for v in wilson(0, 64)]
    [0.0, 0.0566]
    """
    from scipy.stats import binomtest

    k, n = int(k), int(n)
    if not 0 <= k <= n:
        raise ValueError(f"wilson: k = {k}, n = {n}; need 0 <= k <= n")
    if n == 0:
        return math.nan, math.nan
    ci = binomtest(k, n).proportion_ci(confidence_level=float(confidence), method="wilson")
    return float(ci.low), float(ci.high)
