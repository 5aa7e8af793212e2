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

__all__ = ["LOCK_RULES", "LockRule"]

LOCK_RULES = ("tolerance",)
"""The named lock rules (A-EXP-3)."""

_EPS = 1e-9  # the sample instants are k Ts in floating point


@dataclass(frozen=True)
class LockRule:
    """The passive joint's lock rule.

    Parameters
    ----------
    pos_tol, vel_tol : float
        Tolerances on the passive joint's error (rad) and speed (rad/s).
    name : str
        One of :data:`LOCK_RULES`. ``tolerance`` (A-EXP-3): the joint has reached its set
        point once its reference has arrived and ``|e| <= pos_tol`` and ``|de| <= vel_tol``.
    """

    pos_tol: float
    vel_tol: float
    name: str = "tolerance"

    def __post_init__(self) -> None:
        if self.name not in LOCK_RULES:
            raise ConfigError("lock.rule", self.name, f"one of {', '.join(LOCK_RULES)}")
        for key in ("pos_tol", "vel_tol"):
            v = getattr(self, key)
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(f"lock.{key}", v, "a finite number >= 0")

    @classmethod
    def from_experiment(cls, exp: dict) -> LockRule:
        """The rule of an experiment's config section (``settle_tol_deg``,
        ``settle_tol_deg_s``; degrees in config, SI here)."""
        return cls(pos_tol=math.radians(exp["settle_tol_deg"]),
                   vel_tol=math.radians(exp["settle_tol_deg_s"]))

    def reached(self, elapsed, min_duration: float, error, velocity):
        """Whether the unlocked phase ends: ``elapsed`` s after it started, with the passive
        joint's error ``error`` (rad) and speed ``velocity`` (rad/s); the phase lasts at
        least ``min_duration`` (the rest of its reference). Scalars give a bool, arrays an
        array of bool."""
        return ((elapsed >= min_duration - _EPS)
                & (np.abs(error) <= self.pos_tol)
                & (np.abs(velocity) <= self.vel_tol))
