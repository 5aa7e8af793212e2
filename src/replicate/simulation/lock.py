"""When the passive joint "has reached" its set point: the lock rule, written once.

Section III's procedure controls the passive joint to its set point (phase ``*_u``), locks
it with its brake, then controls the active joints (phase ``*_l``). The paper does not
state when the joint has reached the set point; the rule is :class:`LockRule` (A-EXP-3).
The single-plant simulator (:class:`replicate.simulation.simulate.JointSettled`), the
batched one (:mod:`replicate.simulation.batch`), the paper's experiments and the
general-fault scenarios all end the unlocked phase through :meth:`LockRule.reached`, which
takes Python floats (one plant) or arrays (a batch) alike.

Examples
--------
>>> import math
>>> rule = LockRule(pos_tol=math.radians(1.0), vel_tol=math.radians(5.0))
>>> bool(rule.reached(1.2, 1.0, math.radians(0.5), 0.0))
True
>>> bool(rule.reached(0.9, 1.0, 0.0, 0.0))   # before the reference has arrived
False
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from replicate.core.errors import ConfigError

__all__ = ["LOCK_RULES", "OUTCOMES", "LockRule", "Unlock", "task_outcome"]

LOCK_RULES = ("tolerance", "timeout", "velocity", "retry")
"""The named lock rules (A-EXP-3, A-LOCK-1 to A-LOCK-4)."""

OUTCOMES = ("completed", "never_locked", "off_target", "diverged")
"""A run's task outcome (A-LOCK-5): :func:`task_outcome`."""

_EPS = 1e-9  # the sample instants are k Ts in floating point


@dataclass(frozen=True)
class LockRule:
    """The passive joint's lock rule.

    Parameters
    ----------
    pos_tol, vel_tol : float
        Tolerances on the passive joint's error (rad) and speed (rad/s).
    name : str
        One of :data:`LOCK_RULES`; every rule waits until the phase's reference has
        arrived (``min_duration``):

        * ``tolerance`` (A-EXP-3): lock once ``|e| <= pos_tol`` and ``|de| <= vel_tol``;
        * ``timeout`` (A-LOCK-2): as ``tolerance``, or at the latest ``margin`` s after the
          reference has arrived;
        * ``velocity`` (A-LOCK-3): lock once the joint is at rest, ``|de| <= vel_tol``;
        * ``retry`` (A-LOCK-4): lock as ``timeout``; after ``margin`` s locked, if
          ``|e| > pos_tol``, unlock and repeat the unlocked and locked phases, at most
          ``max_cycles`` locks in all (:class:`Unlock`, :meth:`cycles`).
    margin : float
        The timeout after the reference has arrived, s (``timeout``, ``retry``).
    max_cycles : int
        The most locks of a ``retry`` run (>= 1).
    """

    pos_tol: float
    vel_tol: float
    name: str = "tolerance"
    margin: float = 1.0
    max_cycles: int = 3

    def __post_init__(self) -> None:
        if self.name not in LOCK_RULES:
            raise ConfigError("lock_rule", self.name, f"one of {', '.join(LOCK_RULES)}")
        for key in ("pos_tol", "vel_tol", "margin"):
            v = getattr(self, key)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"lock.{key}", v, "a finite number >= 0")
        if not (isinstance(self.max_cycles, int) and self.max_cycles >= 1):
            raise ConfigError("lock_max_cycles", self.max_cycles, "an integer >= 1")

    @classmethod
    def from_experiment(cls, exp: dict, name: str | None = None) -> LockRule:
        """The rule of an experiment's config section (``settle_tol_deg``,
        ``settle_tol_deg_s``, ``lock_rule``, ``lock_margin_s``, ``lock_max_cycles``;
        degrees in config, SI here); ``name`` overrides ``lock_rule``."""
        return cls(pos_tol=math.radians(exp["settle_tol_deg"]),
                   vel_tol=math.radians(exp["settle_tol_deg_s"]),
                   name=name or exp.get("lock_rule", "tolerance"),
                   margin=float(exp.get("lock_margin_s", 1.0)),
                   max_cycles=int(exp.get("lock_max_cycles", 3)))

    @property
    def cycles(self) -> int:
        """How many unlocked/locked phase pairs a run gets (1 but for ``retry``)."""
        return self.max_cycles if self.name == "retry" else 1

    def reached(self, elapsed, min_duration: float, error, velocity):
        """Whether the unlocked phase ends: ``elapsed`` s after it started, with the passive
        joint's error ``error`` (rad) and speed ``velocity`` (rad/s); the phase lasts at
        least ``min_duration`` (the rest of its reference). Scalars give a bool, arrays an
        array of bool."""
        arrived = elapsed >= min_duration - _EPS
        at_rest = np.abs(velocity) <= self.vel_tol
        if self.name == "velocity":
            return arrived & at_rest
        settled = arrived & (np.abs(error) <= self.pos_tol) & at_rest
        if self.name == "tolerance":
            return settled
        return settled | (elapsed >= min_duration + self.margin - _EPS)  # timeout, retry

    def unlock(self, elapsed, error):
        """``retry``: whether a locked phase ends (the joint is unlocked again): ``margin``
        s after the lock, the passive joint is off by more than ``pos_tol``."""
        return (elapsed >= self.margin - _EPS) & (np.abs(error) > self.pos_tol)


@dataclass(frozen=True)
class Unlock:
    """End condition of a locked phase under ``retry``: :meth:`LockRule.unlock` of the
    passive ``joint`` (0-based) about ``target`` (rad)."""

    joint: int
    target: float
    rule: LockRule

    def done(self, t, t_start, q, dq) -> bool:
        return bool(self.rule.unlock(t - t_start, q[self.joint] - self.target))


def task_outcome(diverged: bool, needs_lock: bool, lock_time: float, final_error: float,
                 band: float) -> str:
    """A run's task outcome (A-LOCK-5), one of :data:`OUTCOMES`.

    ``diverged`` first (the divergence detector flagged the run); then ``never_locked``
    if the run has a passive joint to lock (``needs_lock``) and ``lock_time`` is NaN; then
    ``off_target`` if ``final_error`` (``max_j |q_j(t_end) - qf_j|``, rad) is beyond
    ``band`` (rad); else ``completed``.

    >>> task_outcome(False, True, float("nan"), 0.0, 0.02)
    'never_locked'
    >>> task_outcome(False, True, 1.1, 0.05, 0.02), task_outcome(False, False, math.nan,
    ...                                                        0.01, 0.02)
    ('off_target', 'completed')
    """
    if diverged:
        return "diverged"
    if needs_lock and not math.isfinite(lock_time):
        return "never_locked"
    if not (final_error <= band):
        return "off_target"
    return "completed"
