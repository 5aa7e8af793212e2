"""The one convention for the tracking-error state: positions first.

For joints ``c`` (the controlled joints q_c, or all three),

    x = [q~_c; dq~_c],   q~ = q - q^d,   dq~ = dq - dq^d,

in rad and rad/s. :func:`error_state` builds it. The linearization (35)-(36)
(:mod:`replicate.arm.linearize`) and the Markov-jump model (joint-indexed, all three joints)
use it as it is. The quasi-LPV design keeps the paper's own ordering
``x = [dq~_c; q~_c]`` of eq. (3) and (6) inside :mod:`replicate.controllers.quasi_lpv`;
:func:`velocity_first` and :func:`position_first` convert, and are the only place where
the two orderings meet.

Examples
--------
>>> import numpy as np
>>> x = error_state([1.0, 2.0, 3.0], [0.1, 0.2, 0.3], np.zeros(3), np.zeros(3), joints=[1, 2])
>>> x.tolist()
[2.0, 3.0, 0.2, 0.3]
>>> velocity_first(x).tolist()
[0.2, 0.3, 2.0, 3.0]
>>> position_first(velocity_first(x)).tolist() == x.tolist()
True
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["error_state", "velocity_first", "position_first", "velocity_first_matrix"]


def error_state(q, dq, qd, dqd, joints: Sequence[int] | None = None) -> np.ndarray:
    """``[q - q^d; dq - dq^d]`` on ``joints`` (0-based; all joints when None)."""
    q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
    qd, dqd = np.asarray(qd, dtype=float), np.asarray(dqd, dtype=float)
    if joints is None:
        return np.concatenate((q - qd, dq - dqd))
    j = list(joints)
    return np.concatenate((q[j] - qd[j], dq[j] - dqd[j]))


def velocity_first_matrix(n: int) -> np.ndarray:
    """Permutation ``T`` with ``velocity_first(x) = T x`` for ``n`` joints (2n states).

    A state-space model in this module's ordering, ``(A, B)``, is ``(T A T', T B)`` in the
    paper's ordering of eq. (3).
    """
    T = np.zeros((2 * n, 2 * n))
    T[np.arange(n), n + np.arange(n)] = 1.0
    T[n + np.arange(n), np.arange(n)] = 1.0
    return T


def velocity_first(x) -> np.ndarray:
    """``[q~; dq~] -> [dq~; q~]`` (the ordering of eq. (3), (6))."""
    x = np.asarray(x, dtype=float)
    n = x.shape[-1] // 2
    return np.concatenate((x[..., n:], x[..., :n]), axis=-1)


def position_first(x) -> np.ndarray:
    """``[dq~; q~] -> [q~; dq~]`` (inverse of :func:`velocity_first`)."""
    return velocity_first(x)
