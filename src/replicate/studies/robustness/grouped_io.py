"""Several I/O models in one batch: every study of a shard simulated in one batched run.

The main study and the item studies of a shard (:mod:`replicate.studies.robustness.study`) differ
in their sensors and actuators (an item study with the I/O items off reads exact positions and
velocities); the batched simulator takes one :class:`replicate.simulation.hardware.Hardware` for
the whole batch, and its cost is mostly per sample, not per plant. :class:`GroupedHardware`
gives each group of rows (plants) its own :class:`~replicate.simulation.hardware.Hardware`: it has
the interface ``simulate_batch`` uses (``limit``, ``start``) and its I/O state
(:class:`GroupedIO`) applies each group's ``measure`` and ``apply`` to that group's rows.
Every operation of :class:`replicate.simulation.hardware.IO` acts row by row (quantization, filter,
delay queue, saturation; noise from each plant's own seed), so a plant's run is the same as
in a batch of its group alone (``tests/studies/robustness/test_robustness_shard.py``).

Examples
--------
>>> import numpy as np
>>> from replicate.simulation.hardware import Hardware
>>> hw = GroupedHardware([(Hardware.ideal(2.0), [0]),
...                       (Hardware(limit=2.0, saturate=True, delay=1), [1])])
>>> io = hw.start(2, 0.005, np.array([0, 1]), 10)
>>> io.apply(np.array([[3.0, 0.0, 0.0], [3.0, 0.0, 0.0]])).tolist()  # row 1: one sample late
[[3.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
>>> io.apply(np.array([[3.0, 0.0, 0.0], [3.0, 0.0, 0.0]])).tolist()  # then saturated
[[3.0, 0.0, 0.0], [2.0, 0.0, 0.0]]
"""

from __future__ import annotations

import numpy as np

__all__ = ["GroupedHardware", "GroupedIO"]


class GroupedHardware:
    """``[(Hardware, rows), ...]``: each Hardware acts on its rows of the batch.

    The rows of the groups must partition ``0..N-1`` and every Hardware must have the same
    actuator ``limit`` (it defines the ``saturated_s`` metric of the whole batch).
    """

    def __init__(self, groups) -> None:
        self.groups = [(hw, np.asarray(rows, dtype=int)) for hw, rows in groups]
        limits = {float(hw.limit) for hw, _ in self.groups}
        if len(limits) != 1:
            raise ValueError(f"grouped hardware: the actuator limits differ ({sorted(limits)})")
        self.limit = limits.pop()
        rows = np.sort(np.concatenate([r for _, r in self.groups]))
        if not np.array_equal(rows, np.arange(rows.size)):
            raise ValueError("grouped hardware: the groups' rows must partition 0..N-1")
        self.size = int(rows.size)

    def start(self, n: int, Ts: float, noise_seeds=None, n_samples: int = 0) -> GroupedIO:
        """The I/O state of the ``n`` plants (``n`` must be the groups' row count)."""
        if n != self.size:
            raise ValueError(f"grouped hardware: {n} plants for groups of {self.size} rows")
        seeds = None if noise_seeds is None else np.asarray(noise_seeds)
        ios = [(hw.start(len(rows), Ts, None if seeds is None else seeds[rows], n_samples),
                rows) for hw, rows in self.groups]
        return GroupedIO(ios)


class GroupedIO:
    """The I/O state of a :class:`GroupedHardware`: each group's ``IO`` on its rows."""

    def __init__(self, ios) -> None:
        self.ios = ios

    def measure(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Measured positions and velocities (each group's :meth:`IO.measure`)."""
        qm, dqm = np.empty_like(q, dtype=float), np.empty_like(dq, dtype=float)
        for io, rows in self.ios:
            qm[rows], dqm[rows] = io.measure(q[rows], dq[rows])
        return qm, dqm

    def apply(self, tau_cmd: np.ndarray) -> np.ndarray:
        """The applied torques (each group's :meth:`IO.apply`)."""
        out = np.empty_like(tau_cmd, dtype=float)
        for io, rows in self.ios:
            out[rows] = io.apply(tau_cmd[rows])
        return out
