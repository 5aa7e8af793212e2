"""Every run's task outcome: did the passive joint lock, and did the run end on target?

One rule (:func:`replicate.simulation.lock.task_outcome`, A-LOCK-5) for the single-plant
runs (:func:`run_outcome`, from a :class:`~replicate.simulation.simulate.Simulation` and its
result) and the batched ones (:func:`batch_outcomes`, from a
:class:`~replicate.simulation.batch.BatchResult`); the divergence test is
:class:`~replicate.simulation.batch.Divergence`'s in both, so that the two agree sample for
sample (``tests/simulation/test_outcome.py``).

Examples
--------
>>> import numpy as np
>>> from replicate.simulation.simulate import AtTime, Phase, Simulation
>>> sim = Simulation(phases=[Phase("AAA", None, until=AtTime(0.1)), Phase("APA_l", None)],
...                  t_end=0.2, Ts=0.01)
>>> lock_phases(sim.phases)   # no JointSettled phase: nothing to lock
[]
"""

from __future__ import annotations

import math

import numpy as np

from replicate.simulation.batch import Divergence, uncontrolled_joints
from replicate.simulation.lock import task_outcome
from replicate.simulation.simulate import JointSettled

__all__ = ["OUTCOME_COLUMNS", "lock_phases", "run_outcome", "batch_outcomes",
           "with_outcome_columns"]

OUTCOME_COLUMNS = ("outcome", "lock_time_s", "lock_cycles")
"""What a run records beside its metrics: the outcome, the first lock of the passive joint
(NaN if it never locked) and the number of locks (``retry`` may lock more than once)."""


def with_outcome_columns(frame, record: dict):
    """``frame`` with the run's :data:`OUTCOME_COLUMNS` as constant columns (issue 20: a
    trajectory carries its task outcome as columns, not only in the parquet metadata), from
    the ``record`` of :func:`run_outcome`. A frame that already has one of them raises.

    >>> import pandas as pd
    >>> f = with_outcome_columns(pd.DataFrame({"t": [0.0, 0.01]}),
    ...     {"outcome": "never_locked", "lock_time_s": float("nan"), "lock_cycles": 0})
    >>> f.columns.tolist(), f["outcome"].tolist()
    (['t', 'outcome', 'lock_time_s', 'lock_cycles'], ['never_locked', 'never_locked'])
    """
    clash = [c for c in OUTCOME_COLUMNS if c in frame.columns]
    if clash:
        raise ValueError(f"trajectory already has the outcome columns {clash}")
    return frame.assign(outcome=str(record["outcome"]),
                        lock_time_s=float(record["lock_time_s"]),
                        lock_cycles=int(record["lock_cycles"]))


def lock_phases(phases) -> list[int]:
    """Indices of the phases that lock a passive joint: those entered when a
    :class:`~replicate.simulation.simulate.JointSettled` end condition holds."""
    return [p + 1 for p, ph in enumerate(phases[:-1]) if isinstance(ph.until, JointSettled)]


def _final_error(q_end, qf) -> float:
    return float(np.max(np.abs(np.asarray(q_end, dtype=float) - np.asarray(qf, dtype=float))))


def run_outcome(sim, frame, events, qf, band: float,
                divergence: Divergence | None = None) -> dict:
    """The outcome of one single-plant run: ``{outcome, lock_time_s, lock_cycles,
    diverged_time_s, diverged_reason}``.

    ``frame`` and ``events`` are :meth:`Simulation.run`'s; ``qf`` the set point (rad),
    ``band`` the final-error band (rad). ``divergence`` (default: only non-finite values)
    is checked at every sample as the batched simulator checks it, with the running
    phase's uncontrolled joints.
    """
    div = Divergence.never() if divergence is None else divergence
    locks = lock_phases(sim.phases)
    # the phase index of each event: events follow the phase list in order
    entered = [(e["t"], i) for i, e in enumerate(events) if i in locks]
    lock_time = entered[0][0] if entered else math.nan
    cols = [f"{k}{j}" for k in ("q", "dq", "qd") for j in (1, 2, 3)]
    arr = frame[cols].to_numpy(dtype=float)
    q, dq, qd = arr[:, :3], arr[:, 3:6], arr[:, 6:]
    starts = [e["t"] for e in events]
    t = frame["t"].to_numpy(dtype=float)
    idx = np.searchsorted(np.asarray(starts), t + 1e-9, side="right") - 1
    unc = uncontrolled_joints(sim.phases)[idx]
    bad_any = ~np.all(np.isfinite(arr), axis=1)
    reason = np.where(bad_any, "non-finite state", "")
    for bad, why in div.flags(q, dq, qd, unc):
        hit = bad.any(axis=1) & (reason == "")
        reason = np.where(hit, why, reason)
    first = np.flatnonzero(reason != "")
    diverged = first.size > 0
    if diverged and math.isfinite(lock_time) and lock_time > t[first[0]] + 1e-9:
        lock_time = math.nan  # the batch freezes a plant when it diverges
    cycles = sum(1 for tt, _ in entered if not diverged or tt <= t[first[0]] + 1e-9)
    out = task_outcome(diverged, bool(locks), lock_time, _final_error(q[-1], qf), band)
    return {"outcome": out, "lock_time_s": lock_time, "lock_cycles": int(cycles),
            "diverged_time_s": float(t[first[0]]) if diverged else math.nan,
            "diverged_reason": str(reason[first[0]]) if diverged else ""}


def batch_outcomes(sim, res, qf, band: float) -> dict[str, np.ndarray]:
    """:data:`OUTCOME_COLUMNS` of every plant of a batched run ``res`` of ``sim``."""
    locks = lock_phases(sim.phases)
    N = res.size
    if locks:
        ent = res.entered[:, locks]
        has = np.isfinite(ent)
        lock_time = np.where(has.any(axis=1), np.nanmin(np.where(has, ent, np.inf), axis=1),
                             np.nan)
        cycles = has.sum(axis=1)
    else:
        lock_time, cycles = np.full(N, np.nan), np.zeros(N, dtype=int)
    outcome = [task_outcome(bool(res.diverged[i]), bool(locks), float(lock_time[i]),
                            _final_error(res.q[-1, i], qf), band) for i in range(N)]
    return {"outcome": np.asarray(outcome, dtype=object), "lock_time_s": lock_time,
            "lock_cycles": cycles.astype(int)}
