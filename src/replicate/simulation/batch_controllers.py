"""The three control laws over a batch of plants: one nominal model, N measured states.

Each class wraps the single-plant controller that :func:`controller_from_gains` of its
module builds (so the gains are read and checked in one place) and evaluates the same law
at S states at once. The laws are those of the single controllers, written with a leading
batch axis; ``tests/simulation/test_batch_controllers.py`` checks every law against its single-plant
controller sample by sample:

* :class:`GameTheoryBatch` - eq. (16), (17), (22) / (29)-(34) of
  :class:`replicate.controllers.game_theory.GameTheoryController`;
* :class:`QuasiLPVBatch` - eq. (13) with eq. (4)/(8) of
  :class:`replicate.controllers.quasi_lpv.QuasiLPVController`;
* :class:`MarkovBatch` - ``tau = (F_mode - K_mode) x`` of
  :class:`replicate.controllers.markov.MarkovController`.

A batched law is called as ``law(t, q, dq, qd, dqd, ddqd)`` with (S, 3) arrays and returns
``(tau, outside)``: the (S, 3) torques (zero outside the active joints; NaN rows where the
law cannot be evaluated, e.g. a singular matrix) and an (S,) flag that the state is outside
the region the design covers (A-ROB-12): the quasi-LPV scheduling box (A-QLPV-8), the
Table III workspace of the Markov chain (A-MJ-7); the game-theory law is global (never).

Examples
--------
>>> import numpy as np
>>> from replicate.controllers import game_theory as gt
>>> from replicate.arm.model import nominal_parameters
>>> from replicate.arm.partition import PARTITIONS
>>> d = gt.design(1.0, 2.0, 0.0, 3.5, 1.9, 3)
>>> law = batched(gt.GameTheoryController(d.T0, d.R, PARTITIONS["AAA"], nominal_parameters()))
>>> tau, out = law(0.0, np.zeros((2, 3)), np.zeros((2, 3)), np.full((2, 3), 0.1),
...                np.zeros((2, 3)), np.zeros((2, 3)))
>>> tau.shape, out.tolist()
((2, 3), [False, False])
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from replicate.arm import batch_model as bm

__all__ = ["BatchLaw", "GameTheoryBatch", "QuasiLPVBatch", "MarkovBatch", "batched",
           "markov_workspace"]


class BatchLaw(Protocol):
    """``law(t, q, dq, qd, dqd, ddqd) -> (tau (S, 3), outside (S,))``."""

    def __call__(self, t, q, dq, qd, dqd, ddqd) -> tuple[np.ndarray, np.ndarray]: ...


def _attr(ctrl, name: str):
    """An attribute of a single-plant controller the batched law mirrors (clear error if a
    change of that class removed it: the batched law must then be updated with it)."""
    if not hasattr(ctrl, name):
        raise TypeError(f"{type(ctrl).__name__} has no attribute {name!r}: the batched law "
                        "in replicate.simulation.batch_controllers no longer mirrors it")
    return getattr(ctrl, name)


def _place(S: int, joints, tau_a: np.ndarray, ok: np.ndarray | None = None) -> np.ndarray:
    tau = np.zeros((S, 3))
    tau[:, joints] = tau_a
    if ok is not None:
        tau[~ok] = np.nan
    return tau


class GameTheoryBatch:
    """The game-theory law (Section V) of a :class:`GameTheoryController` over a batch."""

    def __init__(self, ctrl) -> None:
        self.part = _attr(ctrl, "partition")
        self.params = _attr(ctrl, "params")
        self.T11, self.T12 = _attr(ctrl, "T11"), _attr(ctrl, "T12")
        self.T11_inv, self.T11_inv_T12 = _attr(ctrl, "T11_inv"), _attr(ctrl, "T11_inv_T12")
        self.R_inv = _attr(ctrl, "R_inv")
        self.c, self.a, self.locked = (list(_attr(ctrl, k)) for k in ("c", "a", "locked"))

    def __call__(self, t, q, dq, qd, dqd, ddqd):
        c = self.c
        e, e_dot = q[:, c] - qd[:, c], dq[:, c] - dqd[:, c]  # x~ = [q~_c; dq~_c]
        s = e_dot @ self.T11.T + e @ self.T12.T  # B^T T0 x~ of (16)
        u = -(s @ self.R_inv.T)  # (22) / (34)
        dqh = np.array(dq, dtype=float)
        if self.locked:
            dqh[:, self.locked] = 0.0  # a locked joint is modelled at rest
        M = bm.inertia(q, self.params)
        C = bm.coriolis(q, dqh, self.params)
        M_cc, C_cc = M[:, c][:, :, c], C[:, c][:, :, c]
        # eq. (17) / (31): the acceleration the controlled joints need
        ddq_c = (ddqd[:, c] - e_dot @ self.T11_inv_T12.T
                 - bm.solve(M_cc, bm.matvec(C_cc, s) - u) @ self.T11_inv.T)
        red = bm.reduced_dynamics(self.part, q, dqh, self.params, M=M, C=C)
        tau = _place(q.shape[0], self.a, red.active_torque(ddq_c), red.ok)  # eq. (33)
        return tau, np.zeros(q.shape[0], dtype=bool)


class QuasiLPVBatch:
    """The quasi-LPV law (Section IV) of a :class:`QuasiLPVController` over a batch."""

    def __init__(self, ctrl) -> None:
        self.part, self.params = _attr(ctrl, "part"), _attr(ctrl, "params")
        self.Xc, self.B2, self.C2 = _attr(ctrl, "Xc"), _attr(ctrl, "B2"), _attr(ctrl, "C2")
        self.box, self.basis = _attr(ctrl, "box"), _attr(ctrl, "basis")
        self.sched = np.asarray(_attr(ctrl, "sched_state"), dtype=int)
        self.c, self.r, self.a = (list(_attr(ctrl, k)) for k in ("c", "r", "a"))

    def feedback(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``u`` of eq. (13) at states ``x = [dq~_c; q~_c]`` (S, 2n); and the clipped flag."""
        rho_raw = x[:, self.sched]
        rho = np.clip(rho_raw, self.box[:, 0], self.box[:, 1])
        f = self.basis.values(rho)  # f_i(rho) per state
        X = np.zeros((x.shape[0],) + self.Xc.shape[1:])
        for i, Xi in enumerate(self.Xc):
            X += f[:, i, None, None] * Xi  # X(rho) = sum f_i(rho) X_i
        u = -(bm.solve(X, x) @ self.B2 + x @ self.C2.T)
        return u, np.any(rho != rho_raw, axis=1)

    def __call__(self, t, q, dq, qd, dqd, ddqd):
        c = self.c
        # eq. (3) / (6): the paper's velocity-first ordering of the tracking error
        x = np.concatenate((dq[:, c] - dqd[:, c], q[:, c] - qd[:, c]), axis=1)
        u, clipped = self.feedback(x)
        rd = bm.reduced_dynamics(self.part, q, dq, self.params)
        tau_a = (bm.matvec(rd.Mbar, ddqd[:, c] + u) + bm.matvec(rd.Cbar, dqd[:, c]) + rd.Fbar)
        if self.r:
            tau_a = tau_a + bm.matvec(rd.Dbar, dq[:, self.r])  # eq. (8)
        return _place(q.shape[0], self.a, tau_a, rd.ok), clipped


def markov_workspace(meta: dict) -> tuple[float, float]:
    """The joint range (rad) the Table III areas cover, from the Markov gains' metadata:
    each area is centred on its linearization point, ``[2 p1 - b, 2 p2 - b]`` = [0, 20] deg
    for the paper's points 5, 15 deg and boundary 10 deg (A-MJ-7, A-ROB-12).

    >>> [round(math.degrees(v), 6) for v in markov_workspace(
    ...     {"points_deg": [5.0, 15.0], "area_boundary_deg": 10.0})]
    [0.0, 20.0]
    """
    p1, p2 = (float(v) for v in meta["points_deg"])
    b = float(meta["area_boundary_deg"])
    return math.radians(2 * p1 - b), math.radians(2 * p2 - b)


class MarkovBatch:
    """The Markov-jump law (Section VII) of a :class:`MarkovController` over a batch.

    ``workspace`` (rad) is the range of :func:`markov_workspace`; a state with a joint
    outside it counts as outside the design (no workspace: never).
    """

    def __init__(self, ctrl, workspace: tuple[float, float] | None = None) -> None:
        self.total = _attr(ctrl, "_total")
        self.offset = int(_attr(ctrl, "offset"))
        self.boundary = float(_attr(ctrl, "_boundary"))
        self.workspace = workspace

    def __call__(self, t, q, dq, qd, dqd, ddqd):
        b = self.boundary
        point = 1 + (q[:, 0] >= b) + 2 * (q[:, 1] >= b) + 4 * (q[:, 2] >= b)  # Table III
        mode = self.offset + point.astype(int)
        x = np.concatenate((q - qd, dq - dqd), axis=1)  # joint-indexed [e; de] (A-MJ-1)
        tau = (self.total[mode - 1] @ x[:, :, None])[:, :, 0]
        if self.workspace is None:
            return tau, np.zeros(q.shape[0], dtype=bool)
        lo, hi = self.workspace
        return tau, np.any((q < lo) | (q > hi), axis=1)


_BATCHED = {"GameTheoryController": GameTheoryBatch, "QuasiLPVController": QuasiLPVBatch,
            "MarkovController": MarkovBatch}


def batched(ctrl, meta: dict | None = None) -> BatchLaw | None:
    """The batched law of a single-plant controller (``None`` for ``None``: no torque).

    ``meta`` is the gains file's metadata; for a Markov controller its ``points_deg`` and
    ``area_boundary_deg`` give the workspace of ``outside`` (:func:`markov_workspace`).
    """
    if ctrl is None:
        return None
    name = type(ctrl).__name__
    if name not in _BATCHED:
        raise TypeError(f"controller {name}: no batched law (known: {', '.join(_BATCHED)})")
    if name == "MarkovController":
        return MarkovBatch(ctrl, markov_workspace(meta) if meta else None)
    return _BATCHED[name](ctrl)
