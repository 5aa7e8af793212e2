"""Linearization of the reduced arm model, eq. (35)-(36) of Section VII-A.

Eq. (35) writes the fully actuated arm (``q_c = q``) and each underactuated phase of
eq. (33) in one form,

    tau_a = Mbar(q) ddq_c + bbar(q, dq) + deltabar,

and its linearization about an operation point ``(q0, dq0)`` in the state
``x_c = [q_c; dq_c]`` (deviation variables) is

    A = [[0, I], [-d/dq (Mbar^-1 bbar), -Mbar^-1 d bbar/d dq]],   B = [[0], [Mbar^-1]].

This module evaluates that linearization at the Table III points, where ``dq0 = 0``.
There, with the horizontal-plane arm (``G = 0``), ``bbar(q, 0) = 0`` for every ``q``,
so the position Jacobian ``d/dq (Mbar^-1 bbar)`` vanishes, and the Coriolis term
``C(q, dq) dq`` -- quadratic in ``dq`` -- does not contribute to ``d bbar / d dq``:
only the viscous friction does (``Fbar_c = F_ac - M_ar M_ur^-1 F_uc``).

The linearized model describes the controlled joints only ("M_cc in terms of controlled
positions", Section V-A): the remaining joints ``q_r`` are frozen at ``q0`` and their
velocity is taken as zero, so their friction coupling (for APA_u the ``F_1 dq_1`` term of
the active joint 1) is dropped. See docs/assumptions.md (A-MJ-4).

Examples
--------
>>> import numpy as np
>>> from replicate.arm.partition import PARTITIONS
>>> lin = linearize(PARTITIONS["APA_u"], np.radians([5.0, 5.0, 5.0]))
>>> lin.A.shape, lin.B.shape
((4, 4), (4, 2))
>>> bool(np.allclose(lin.A[:2, 2:], np.eye(2)))
True
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from replicate.arm import model
from replicate.arm.partition import Partition, reduced_dynamics

__all__ = ["ContinuousModel", "linearize", "reduced_acceleration", "full_state"]


@dataclass(frozen=True)
class ContinuousModel:
    """Continuous-time linearization of eq. (35) about ``(q0, 0)`` (eq. (36)).

    Attributes
    ----------
    A : ndarray, shape (2 n_c, 2 n_c)
        State matrix in ``x_c = [q_c; dq_c]``.
    B : ndarray, shape (2 n_c, n_a)
        Input matrix of the active torques ``tau_a``.
    Mbar : ndarray, shape (n_a, n_c)
        Reduced inertia of eq. (35) at ``q0``.
    Fbar : ndarray, shape (n_a, n_c)
        ``d bbar / d dq_c`` at ``(q0, 0)`` (viscous friction only).
    q0 : ndarray, shape (3,)
        Operation point in rad.
    controlled, active : tuple of int
        0-based joints of ``q_c`` and of ``tau_a``.
    """

    A: np.ndarray
    B: np.ndarray
    Mbar: np.ndarray
    Fbar: np.ndarray
    q0: np.ndarray
    controlled: tuple[int, ...]
    active: tuple[int, ...]


def full_state(part: Partition, q0, x_c) -> tuple[np.ndarray, np.ndarray]:
    """Joint positions and velocities with ``q_c, dq_c`` from ``x_c`` and ``q_r`` frozen.

    The remaining and locked joints keep their ``q0`` position and have zero velocity.
    """
    c = list(part.controlled)
    nc = len(c)
    x_c = np.asarray(x_c, dtype=float)
    q = np.array(q0, dtype=float)
    dq = np.zeros(part.n)
    q[c] = x_c[:nc]
    dq[c] = x_c[nc:]
    return q, dq


def reduced_acceleration(
    part: Partition, q0, x_c, tau_a, params: model.ArmParameters | None = None
) -> np.ndarray:
    """Nonlinear ``ddq_c`` of eq. (35) with ``q_r`` frozen at ``q0`` and ``dq_r = 0``.

    ``ddq_c = Mbar(q)^-1 (tau_a - bbar(q, dq))`` with deltabar = 0; includes the Coriolis
    terms, so it is the reference for finite-difference checks of :func:`linearize`.

    >>> import numpy as np
    >>> from replicate.arm.partition import PARTITIONS
    >>> acc = reduced_acceleration(PARTITIONS["AAA"], np.zeros(3), np.zeros(6), np.zeros(3))
    >>> bool(np.allclose(acc, 0.0))
    True
    """
    q, dq = full_state(part, q0, x_c)
    rd = reduced_dynamics(part, q, dq, params)
    if rd.Mbar.shape[0] != rd.Mbar.shape[1]:
        raise ValueError(f"partition {part.label}: Mbar is not square")
    return np.linalg.solve(rd.Mbar, np.asarray(tau_a, dtype=float) - rd.bbar)


def linearize(part: Partition, q0, params: model.ArmParameters | None = None) -> ContinuousModel:
    """Linearize eq. (35) about ``(q0, dq0 = 0)`` in the controlled coordinates (eq. (36)).

    Parameters
    ----------
    part : Partition
        The phase (``replicate.arm.partition.PARTITIONS[...]``).
    q0 : array_like, shape (3,)
        Operation point in rad (velocities are zero, as in Table III).
    params : ArmParameters, optional
        Defaults to Table I.

    Returns
    -------
    ContinuousModel

    Raises
    ------
    ValueError
        If ``q0`` is not three finite numbers, ``Mbar`` is singular, or the model has a
        nonzero static torque ``bbar(q0, 0)`` (gravity), which this zero-velocity
        formula does not cover.
    """
    q0 = np.asarray(q0, dtype=float).reshape(-1)
    if q0.shape != (part.n,) or not np.all(np.isfinite(q0)):
        raise ValueError(f"q0 = {q0.tolist()!r}: needs {part.n} finite joint positions in rad")
    zero = np.zeros(part.n)
    rd = reduced_dynamics(part, q0, zero, params)
    if np.any(np.abs(rd.bbar) > 1e-12):
        raise ValueError(
            f"partition {part.label}: bbar(q0, 0) = {rd.bbar.tolist()} is not zero; the "
            "zero-velocity linearization assumes G = 0 (horizontal arm)"
        )
    a, u, c = list(part.active), list(part.unlocked_passive), list(part.controlled)
    Mbar = rd.Mbar
    if Mbar.shape[0] != Mbar.shape[1] or abs(np.linalg.det(Mbar)) < 1e-14:
        raise ValueError(f"partition {part.label}: Mbar is singular at q0 = {q0.tolist()} rad")
    arm = model.nominal_parameters() if params is None else params
    Fdiag = np.diag(arm.F)
    # d bbar / d dq_c at dq = 0: b = C(q, dq) dq + F dq, and C dq is quadratic in dq.
    Fbar = Fdiag[np.ix_(a, c)] - rd.coupling @ Fdiag[np.ix_(u, c)]
    Minv = np.linalg.inv(Mbar)
    nc = len(c)
    A = np.zeros((2 * nc, 2 * nc))
    A[:nc, nc:] = np.eye(nc)
    # eq. (36): -d/dq (Mbar^-1 bbar) = 0 at dq0 = 0 with G = 0
    A[nc:, nc:] = -Minv @ Fbar
    B = np.vstack((np.zeros((nc, len(a))), Minv))
    return ContinuousModel(
        A=A, B=B, Mbar=Mbar, Fbar=Fbar, q0=q0, controlled=tuple(c), active=tuple(a)
    )
