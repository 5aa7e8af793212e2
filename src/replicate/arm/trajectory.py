"""Fifth-degree polynomial reference trajectories (Sections VI-A, VI-B, VII-C).

Each joint moves from ``q0`` to ``qf`` in its own duration ``T_j`` with zero velocity and
acceleration at both ends, then holds ``qf``:

    s = t / T_j,  q^d = q0 + (qf - q0) (10 s^3 - 15 s^4 + 6 s^5).

Examples
--------
>>> import numpy as np
>>> ref = Quintic(q0=np.zeros(3), qf=np.radians([-20, 30, -30]), durations=[3.4, 4.0, 4.0])
>>> qd, dqd, ddqd = ref(4.0)
>>> bool(np.allclose(np.degrees(qd), [-20, 30, -30])), bool(np.allclose(dqd, 0))
(True, True)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Quintic"]


@dataclass(frozen=True)
class Quintic:
    """Per-joint quintic from ``q0`` to ``qf`` starting at ``t0``.

    Parameters
    ----------
    q0, qf : array_like
        Initial and final positions in rad.
    durations : array_like
        Duration of each joint's motion in s (all > 0).
    t0 : float
        Start time in s; before it the reference holds ``q0``.
    """

    q0: np.ndarray
    qf: np.ndarray
    durations: np.ndarray
    t0: float = 0.0

    def __post_init__(self) -> None:
        q0 = np.asarray(self.q0, dtype=float).reshape(-1)
        qf = np.asarray(self.qf, dtype=float).reshape(-1)
        T = np.asarray(self.durations, dtype=float).reshape(-1)
        if T.size == 1 and q0.size > 1:
            T = np.full(q0.size, T.item())
        if not (q0.shape == qf.shape == T.shape):
            raise ValueError(
                f"trajectory: q0 {q0.shape}, qf {qf.shape} and durations {T.shape} must "
                "have the same length"
            )
        if not np.all(np.isfinite(T)) or np.any(T <= 0):
            raise ValueError(f"trajectory durations = {T.tolist()}: every duration must be > 0")
        if not (np.all(np.isfinite(q0)) and np.all(np.isfinite(qf))):
            raise ValueError("trajectory: q0 and qf must be finite")
        object.__setattr__(self, "q0", q0)
        object.__setattr__(self, "qf", qf)
        object.__setattr__(self, "durations", T)

    @property
    def end_time(self) -> float:
        """Time at which the slowest joint arrives."""
        return self.t0 + float(self.durations.max())

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration of the reference at time ``t``."""
        s = np.clip((t - self.t0) / self.durations, 0.0, 1.0)
        d = self.qf - self.q0
        inside = (s > 0.0) & (s < 1.0)
        pos = self.q0 + d * (10 * s**3 - 15 * s**4 + 6 * s**5)
        vel = np.where(inside, d * (30 * s**2 - 60 * s**3 + 30 * s**4) / self.durations, 0.0)
        acc = np.where(
            inside, d * (60 * s - 180 * s**2 + 120 * s**3) / self.durations**2, 0.0
        )
        return pos, vel, acc
