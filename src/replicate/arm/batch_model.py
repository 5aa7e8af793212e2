"""The arm's model over a batch of states: M, C and the reduced dynamics (nominal model).

The batched controllers (:mod:`replicate.simulation.batch_controllers`) evaluate the nominal model
of Table I at the states of N plants at once. M and C are the dynamics kernel
(:mod:`replicate.arm.kernel`, the same expressions as :func:`replicate.arm.model.inertia`
and :func:`replicate.arm.model.coriolis`) on arrays; :func:`reduced_dynamics` is the
vectorized mirror of :func:`replicate.arm.partition.reduced_dynamics`, written expression
by expression in the same order (``tests/simulation/test_batch_controllers.py`` checks them
against the originals sample by sample). A state batch has the plant as its leading axis:
``q`` and ``dq`` are (S, 3).

Examples
--------
>>> import numpy as np
>>> from replicate.arm import kernel, model
>>> q = np.array([[0.0, 0.3, -0.2], [0.1, -0.5, 0.7]])
>>> M = inertia(q, model.nominal_parameters())
>>> M.shape, bool(np.allclose(M[1], model.inertia(q[1])))
((2, 3, 3), True)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from replicate.arm import kernel, model
from replicate.arm.partition import Partition

__all__ = ["inertia", "coriolis", "matvec", "BatchReduced", "reduced_dynamics", "solve"]


def inertia(q: np.ndarray, p: model.ArmParameters) -> np.ndarray:
    """M(q) of :func:`replicate.arm.model.inertia` at each row of ``q`` (S, 3) -> (S, 3, 3)."""
    m11, m12, m13, m22, m23, m33 = kernel.inertia_entries(
        np.cos(q[:, 1]), np.cos(q[:, 2]), np.cos(q[:, 1] + q[:, 2]), p.row)
    M = np.empty((q.shape[0], 3, 3))
    M[:, 0, 0], M[:, 0, 1], M[:, 0, 2] = m11, m12, m13
    M[:, 1, 0], M[:, 1, 1], M[:, 1, 2] = m12, m22, m23
    M[:, 2, 0], M[:, 2, 1], M[:, 2, 2] = m13, m23, m33
    return M


def coriolis(q: np.ndarray, dq: np.ndarray, p: model.ArmParameters) -> np.ndarray:
    """C(q, dq) of :func:`replicate.arm.model.coriolis` at each row -> (S, 3, 3)."""
    a, b, c = kernel.coriolis_coefficients(np.sin(q[:, 1]), np.sin(q[:, 2]),
                                           np.sin(q[:, 1] + q[:, 2]), p.row)
    C = np.empty((q.shape[0], 3, 3))
    (C[:, 0, 0], C[:, 0, 1], C[:, 0, 2], C[:, 1, 0], C[:, 1, 1], C[:, 1, 2], C[:, 2, 0],
     C[:, 2, 1]) = kernel.coriolis_entries(a, b, c, dq[:, 0], dq[:, 1], dq[:, 2])
    C[:, 2, 2] = 0.0
    return C


def matvec(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Row-wise matrix-vector product: (S, n, m) @ (S, m) -> (S, n)."""
    return (A @ x[:, :, None])[:, :, 0]


def solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise ``solve(A_s, b_s)`` (S, n, n), (S, n) -> (S, n); NaN rows where A_s is
    singular, instead of an exception for the whole batch."""
    try:
        return np.linalg.solve(A, b[:, :, None])[:, :, 0]
    except np.linalg.LinAlgError:
        out = np.full(b.shape, np.nan)
        for s in range(A.shape[0]):
            try:
                out[s] = np.linalg.solve(A[s], b[s])
            except np.linalg.LinAlgError:
                pass
        return out


@dataclass(frozen=True)
class BatchReduced:
    """Eq. (5)-(8), (32)-(33) at S states: as :class:`replicate.arm.partition.ReducedDynamics`,
    each with a leading batch axis; ``ok`` is False where ``M_ur`` is singular (NaN rows)."""

    Mbar: np.ndarray
    Cbar: np.ndarray
    Dbar: np.ndarray
    Fbar: np.ndarray
    bbar: np.ndarray
    ok: np.ndarray

    def active_torque(self, ddq_c: np.ndarray) -> np.ndarray:
        """Active-joint torques of eq. (33) that produce ``ddq_c`` (S, n_c)."""
        return matvec(self.Mbar, ddq_c) + self.bbar


def _coupling(M: np.ndarray, ix: dict) -> tuple[np.ndarray, np.ndarray]:
    """``M_ar M_ur^-1`` per row and the rows where ``M_ur`` is invertible."""
    S = M.shape[0]
    a, u = ix["a"], ix["u"]
    if not u:
        return np.zeros((S, len(a), 0)), np.ones(S, dtype=bool)
    M_ur = M[:, u][:, :, ix["r"]]
    scale = np.maximum(1.0, np.abs(M_ur).max(axis=(1, 2)) ** len(u))
    ok = np.abs(np.linalg.det(M_ur)) >= 1e-12 * scale
    M_ur = np.where(ok[:, None, None], M_ur, np.eye(len(u)))
    coupling = M[:, a][:, :, ix["r"]] @ np.linalg.inv(M_ur)
    coupling[~ok] = np.nan
    return coupling, ok


def reduced_dynamics(part: Partition, q: np.ndarray, dq: np.ndarray,
                     params: model.ArmParameters, *, M: np.ndarray | None = None,
                     C: np.ndarray | None = None) -> BatchReduced:
    """:func:`replicate.arm.partition.reduced_dynamics` at each row of ``q``, ``dq`` (S, 3).

    Locked joints are taken at rest. Where ``M_ur`` is singular the row is NaN and ``ok``
    False (the single-state function raises there).
    """
    dq = np.array(dq, dtype=float)
    if part.locked:
        dq[:, list(part.locked)] = 0.0
    M = inertia(q, params) if M is None else M
    C = coriolis(q, dq, params) if C is None else C
    F = np.asarray(params.F) * dq  # model.friction; G = 0 (A-MODEL-2)
    ix = part.blocks
    a, u, c, r = ix["a"], ix["u"], ix["c"], ix["r"]
    b = matvec(C, dq) + F
    coupling, ok = _coupling(M, ix)
    M_uc = M[:, u][:, :, c]
    Mbar = M[:, a][:, :, c] - coupling @ M_uc
    Cbar = C[:, a][:, :, c] - coupling @ C[:, u][:, :, c]
    Dbar = C[:, a][:, :, r] - coupling @ C[:, u][:, :, r]
    Fbar = F[:, a] - matvec(coupling, F[:, u])
    bbar = b[:, a] - matvec(coupling, b[:, u])
    return BatchReduced(Mbar=Mbar, Cbar=Cbar, Dbar=Dbar, Fbar=Fbar, bbar=bbar, ok=ok)
