"""The control computer's input and output: encoders, velocity estimate, noise, DAC, delay.

The paper's arm is driven through a Servo-To-Go board (Section VI): analog outputs to the
amplifiers (``V = alpha tau``, alpha = 4.4 V/N m, range +-10 V) and quadrature encoder
inputs. :class:`Hardware` holds what the ``robustness`` config section says about them
(A-ROB-4..7, -9, -10); :meth:`Hardware.ideal` is the exact I/O of the paper-figure runs.
All functions act on a batch of plants (leading axis), one control sample at a time:

* :func:`quantize` - encoder positions, rounded to the nearest count;
* :func:`output_torque` - saturation at ``voltage_limit / alpha`` and DAC quantization;
* :class:`IO` - the sample-to-sample state: the previous measured positions and the
  velocity filter (:meth:`IO.measure`), and the queue of delayed torques (:meth:`IO.apply`).

Examples
--------
>>> import numpy as np
>>> count = 2 * np.pi / 4000
>>> bool(np.abs(quantize(np.array([[0.0011, -0.3, 1.0]]), count)
...              - [[0.0011, -0.3, 1.0]]).max() <= count / 2)
True
>>> hw = Hardware.ideal(limit=2.27)
>>> io = hw.start(n=1, Ts=0.005)
>>> io.apply(np.array([[3.0, 0.0, -1.0]])).tolist()     # ideal: no saturation, no delay
[[3.0, 0.0, -1.0]]
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["VELOCITY_ESTIMATORS", "Hardware", "IO", "quantize", "output_torque",
           "actuator_limit"]

VELOCITY_ESTIMATORS = ("exact", "difference", "filtered")


def quantize(q: np.ndarray, count: float) -> np.ndarray:
    """Positions rounded to the nearest multiple of ``count`` rad (A-ROB-6).

    An encoder reads whole counts; rounding to the nearest (rather than truncating) is an
    encoder zeroed half a count off, and keeps the error within half a count.
    """
    return count * np.round(q / count)


def actuator_limit(actuator: dict) -> float:
    """``|tau| <= V_max / alpha`` in N m (A-ROB-4): 10 V / 4.4 V/N m = 2.27 N m.

    >>> round(actuator_limit({"alpha_V_per_Nm": 4.4, "voltage_limit_V": 10.0}), 4)
    2.2727
    """
    return float(actuator["voltage_limit_V"]) / float(actuator["alpha_V_per_Nm"])


def output_torque(tau: np.ndarray, limit: float | None, step: float | None) -> np.ndarray:
    """The torque the amplifiers deliver for the commanded ``tau`` (A-ROB-4, A-ROB-5).

    ``limit`` (N m) saturates each joint; ``step`` (N m, one DAC code) rounds the torque to
    the nearest code, within the limit. ``None`` switches either off.

    >>> output_torque(np.array([[3.0, -0.1234, 0.0]]), 2.0, 0.01).round(4).tolist()
    [[2.0, -0.12, 0.0]]
    """
    out = tau
    if limit is not None:
        out = np.clip(out, -limit, limit)
    if step is not None:
        out = step * np.round(out / step)
        if limit is not None:
            out = np.clip(out, -limit, limit)
    return out


@dataclass(frozen=True)
class Hardware:
    """The I/O model: each attribute ``None`` (or 0) switches its effect off.

    Attributes
    ----------
    limit : float
        The actuator limit ``V_max / alpha``, N m; defines the ``saturated_s`` metric
        whether or not ``saturate`` is on.
    saturate : bool
        Clip the applied torque at ``limit``.
    dac_step : float or None
        Torque of one DAC code, N m.
    count : float or None
        Encoder resolution, rad per count.
    estimator : str
        ``exact``, ``difference`` or ``filtered`` (A-ROB-7).
    cutoff_hz : float
        Cut-off of the velocity filter.
    noise_std : float
        Standard deviation of the position noise, rad (0: none).
    delay : int
        Computation delay in samples.
    """

    limit: float
    saturate: bool = False
    dac_step: float | None = None
    count: float | None = None
    estimator: str = "exact"
    cutoff_hz: float = math.inf
    noise_std: float = 0.0
    delay: int = 0

    def __post_init__(self) -> None:
        if self.estimator not in VELOCITY_ESTIMATORS:
            raise ValueError(f"velocity estimator = {self.estimator!r}: expected one of "
                             f"{list(VELOCITY_ESTIMATORS)}")
        if not (isinstance(self.delay, int) and self.delay >= 0):
            raise ValueError(f"delay = {self.delay!r}: an integer number of samples >= 0")

    @classmethod
    def ideal(cls, limit: float) -> Hardware:
        """Exact measurements and outputs (the single-plant simulator's I/O)."""
        return cls(limit=float(limit))

    @classmethod
    def from_config(cls, rob: dict) -> Hardware:
        """The I/O of the validated ``robustness`` section (each item's ``enabled``)."""
        act, dac, enc = rob["actuator"], rob["dac"], rob["encoder"]
        limit = actuator_limit(act)
        count = 2 * math.pi / enc["counts_per_rev"]
        step = 2 * act["voltage_limit_V"] / 2 ** dac["bits"] / act["alpha_V_per_Nm"]
        return cls(limit=limit, saturate=bool(act["enabled"]),
                   dac_step=step if dac["enabled"] else None,
                   count=count if enc["enabled"] else None,
                   estimator=rob["velocity"]["estimator"],
                   cutoff_hz=float(rob["velocity"]["cutoff_hz"]),
                   noise_std=float(rob["noise"]["std_counts"]) * count
                   if rob["noise"]["enabled"] else 0.0,
                   delay=int(rob["delay"]["samples"]) if rob["delay"]["enabled"] else 0)

    @property
    def is_ideal(self) -> bool:
        """True when measurement and output are exact (no effect is on)."""
        return (not self.saturate and self.dac_step is None and self.count is None
                and self.estimator == "exact" and self.noise_std == 0 and self.delay == 0)

    def start(self, n: int, Ts: float, noise_seeds=None, n_samples: int = 0) -> IO:
        """The I/O state of ``n`` plants at ``t = 0`` (at rest), sampled every ``Ts``.

        ``noise_seeds`` (one per plant) and ``n_samples`` are needed when noise is on:
        each plant's noise is drawn up front from its own stream.
        """
        noise = None
        if self.noise_std > 0:
            if noise_seeds is None or len(noise_seeds) != n:
                raise ValueError("hardware: position noise needs one noise seed per plant")
            noise = np.stack([np.random.default_rng(int(s)).standard_normal((n_samples, 3))
                              for s in noise_seeds], axis=1) * self.noise_std
        beta = 1.0 - math.exp(-2 * math.pi * self.cutoff_hz * Ts)
        return IO(self, Ts, n, beta, noise)


class IO:
    """The sample-to-sample state of the I/O of a batch (see :meth:`Hardware.start`)."""

    def __init__(self, hw: Hardware, Ts: float, n: int, beta: float, noise) -> None:
        self.hw, self.Ts, self.beta, self.noise = hw, Ts, beta, noise
        self.q_prev: np.ndarray | None = None
        self.v = np.zeros((n, 3))
        self.queue = [np.zeros((n, 3)) for _ in range(hw.delay)]
        self.k = 0

    def measure(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Measured positions and velocities of the current sample (then advances it).

        Positions: ``q`` plus noise, quantized. Velocities: exact ``dq``, the backward
        difference ``(q_m(k) - q_m(k-1)) / Ts`` (0 at the first sample: the runs start at
        rest) or that difference filtered, ``v(k) = v(k-1) + beta (diff - v(k-1))`` with
        ``beta = 1 - exp(-2 pi f_c Ts)`` (A-ROB-7).
        """
        hw = self.hw
        qm = q if self.noise is None else q + self.noise[self.k]
        if hw.count is not None:
            qm = quantize(qm, hw.count)
        self.k += 1
        if hw.estimator == "exact":
            self.q_prev = qm
            return qm, dq
        diff = np.zeros_like(qm) if self.q_prev is None else (qm - self.q_prev) / self.Ts
        self.q_prev = qm
        if hw.estimator == "difference":
            return qm, diff
        self.v = self.v + self.beta * (diff - self.v)
        return qm, self.v

    def apply(self, tau_cmd: np.ndarray) -> np.ndarray:
        """The torque that acts over the current sample for the command of this sample:
        the command of ``delay`` samples ago, saturated and quantized (A-ROB-4, -5, -10)."""
        hw = self.hw
        if hw.delay:
            self.queue.append(tau_cmd)
            tau_cmd = self.queue.pop(0)
        return output_torque(tau_cmd, hw.limit if hw.saturate else None, hw.dac_step)
