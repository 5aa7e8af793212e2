"""Sampled-data closed-loop simulation of the UArm II.

The *true plant* is the full three-joint rigid-body model of :mod:`replicate.arm.model`
(optionally with perturbed parameters), plus

* an external disturbance torque ``tau_d(t)`` (Section VI),
* free-torque actuator faults (a joint's motor torque becomes zero from ``t_f``),
* pneumatic brakes, modelled as a stiff torsional spring-damper that engages with a
  first-order pressure lag; this reproduces the oscillation of about 1 s that the paper
  reports when the brakes lock moving joints (Section VI-C).

The controller is sampled with a zero-order hold at period ``Ts``; between samples the
plant is integrated with classical fixed-step Runge-Kutta (RK4) at ``Ts / substeps``. A
run is a sequence of :class:`Phase` objects (``AAA``, a brake phase, ``APA_u``, ``APA_l``),
each with its controller, locked joints, reference and end condition.

Controllers plug in through :class:`Controller`: any callable
``controller(t, q, dq, ref) -> tau`` returning the three joint torques in N m (torques of
passive or faulty joints are zeroed by the simulator).

Examples
--------
>>> import numpy as np
>>> from replicate.arm.trajectory import Quintic
>>> ref = Quintic(np.zeros(3), np.radians([10, 10, 10]), [1.0, 1.0, 1.0])
>>> pd_law = lambda t, q, dq, r: 5.0 * (r.qd - q) + 1.0 * (r.dqd - dq)
>>> sim = Simulation(phases=[Phase("AAA", pd_law, reference=FixedReference(ref))],
...                  t_end=5.0, Ts=0.001, substeps=1)
>>> out = sim.run()
>>> len(out.frame), bool(abs(np.degrees(out.frame["q1"].iloc[-1]) - 10) < 0.5)
(5001, True)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from replicate.arm import model
from replicate.arm.trajectory import Quintic
from replicate.simulation.lock import LockRule, Unlock

__all__ = [
    "ReferenceSample",
    "Controller",
    "FixedReference",
    "Replan",
    "AtTime",
    "AfterDuration",
    "JointSettled",
    "Phase",
    "Disturbance",
    "Fault",
    "Brakes",
    "Simulation",
    "SimulationResult",
    "SampleContext",
    "check_period",
]


@dataclass(frozen=True)
class ReferenceSample:
    """Reference position, velocity and acceleration at one sample (rad, rad/s, rad/s^2)."""

    qd: np.ndarray
    dqd: np.ndarray
    ddqd: np.ndarray


class Controller(Protocol):
    """A sampled controller: ``(t, q, dq, ref) -> tau`` with ``tau`` of shape (3,).

    A controller may expose ``info() -> dict[str, float]``: its entries are recorded as
    extra trajectory columns (the Markov mode, for instance).
    """

    def __call__(
        self, t: float, q: np.ndarray, dq: np.ndarray, ref: ReferenceSample
    ) -> np.ndarray: ...


# --- references -------------------------------------------------------------------
@dataclass(frozen=True)
class FixedReference:
    """Track a trajectory defined in absolute time (it does not restart with the phase)."""

    trajectory: Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]

    def start(self, t0: float, q: np.ndarray, dq: np.ndarray):
        return self.trajectory


@dataclass(frozen=True)
class Replan:
    """Start a new quintic at the phase start, from the current position to ``target``.

    Joints listed in ``hold`` keep their current position as reference.
    """

    target: Sequence[float]
    durations: Sequence[float]
    hold: tuple[int, ...] = ()

    def start(self, t0: float, q: np.ndarray, dq: np.ndarray):
        qf = np.array(self.target, dtype=float)
        if self.hold:
            qf[list(self.hold)] = q[list(self.hold)]
        return Quintic(q0=np.array(q, dtype=float), qf=qf, durations=self.durations, t0=t0)


# --- end conditions ---------------------------------------------------------------
@dataclass(frozen=True)
class AtTime:
    """The phase ends at absolute time ``t`` (e.g. the instant of a detected fault)."""

    t: float

    def done(self, t, t_start, q, dq) -> bool:
        return t >= self.t - 1e-9


@dataclass(frozen=True)
class AfterDuration:
    """The phase ends ``duration`` seconds after it started (e.g. the brake phase t_f)."""

    duration: float

    def done(self, t, t_start, q, dq) -> bool:
        return t - t_start >= self.duration - 1e-9


@dataclass(frozen=True)
class JointSettled:
    """The phase ends once ``joint`` (0-based) has reached ``target`` by ``rule``.

    Parameters
    ----------
    joint : int
        0-based joint index (the passive joint in phase APA_u).
    target : float
        Set point in rad.
    rule : LockRule
        When the joint has reached its set point (:mod:`replicate.simulation.lock`).
    min_duration : float
        The phase lasts at least this long (the duration of its reference).
    """

    joint: int
    target: float
    rule: LockRule
    min_duration: float = 0.0

    def done(self, t, t_start, q, dq) -> bool:
        return bool(self.rule.reached(t - t_start, self.min_duration,
                                      q[self.joint] - self.target, dq[self.joint]))


@dataclass
class Phase:
    """One control phase of a run.

    Parameters
    ----------
    name : str
        Recorded in the ``phase`` column (``AAA``, ``APA_u``, ``APA_l``, ``brake``).
    controller : Controller or None
        ``None`` applies zero motor torque.
    reference : FixedReference or Replan, optional
        Defaults to holding the position at the phase start.
    locked : tuple of int
        0-based joints whose brakes are engaged during the phase.
    until : end condition, optional
        ``None`` lasts until the end of the run.
    """

    name: str
    controller: Controller | None
    reference: FixedReference | Replan | None = None
    locked: tuple[int, ...] = ()
    until: AtTime | AfterDuration | JointSettled | Unlock | None = None


# --- plant inputs -----------------------------------------------------------------
@dataclass(frozen=True)
class Disturbance:
    """External torque ``tau_d,j = a_j exp(-lambda_j s) sin(omega s)`` for ``t >= start``.

    ``s = t`` when ``time_base == "absolute"`` (the exponential is measured from t = 0) or
    ``s = t - start`` when ``time_base == "shifted"``; see docs/assumptions.md (A-EXP-1).
    """

    amplitude: Sequence[float]
    decay: Sequence[float]
    omega: float = 4 * math.pi
    start: float = 0.0
    time_base: str = "absolute"

    def __post_init__(self) -> None:
        if self.time_base not in ("absolute", "shifted"):
            raise ValueError(
                f"disturbance.time_base = {self.time_base!r}: must be 'absolute' or 'shifted'"
            )
        if len(self.amplitude) != 3 or len(self.decay) != 3:
            raise ValueError("disturbance: amplitude and decay need one value per joint (3)")

    def __call__(self, t: float) -> np.ndarray:
        if t < self.start:
            return np.zeros(3)
        s = t if self.time_base == "absolute" else t - self.start
        a, lam = self.amplitude, self.decay
        w = math.sin(self.omega * s)
        return np.array([a[0] * math.exp(-lam[0] * s) * w, a[1] * math.exp(-lam[1] * s) * w,
                         a[2] * math.exp(-lam[2] * s) * w])


@dataclass(frozen=True)
class Fault:
    """Free-torque fault: the motor of ``joint`` (0-based) gives zero torque from ``time``."""

    joint: int
    time: float


@dataclass(frozen=True)
class Brakes:
    """Pneumatic brake model: spring-damper about the position at engagement.

    ``tau_b = -s(t) (k (q - q_lock) + c_j dq)`` with ``s(t) = 1 - exp(-(t - t_on)/lag)``
    and ``c_j = 2 zeta sqrt(k M_jj(q_lock))``.
    """

    stiffness: float = 20.0
    damping_ratio: float = 0.2
    lag: float = 0.02

    def __post_init__(self) -> None:
        for name in ("stiffness", "lag"):
            if not getattr(self, name) > 0:
                raise ValueError(f"brakes.{name} = {getattr(self, name)!r}: must be > 0")
        if not self.damping_ratio >= 0:
            raise ValueError(f"brakes.damping_ratio = {self.damping_ratio!r}: must be >= 0")


def check_period(t_end: float, Ts: float, key: str = "Ts") -> int:
    """Number of samples of a run; raise if ``Ts`` does not divide ``t_end``.

    >>> check_period(8.0, 0.005)
    1600
    """
    if not (Ts > 0 and math.isfinite(Ts)):
        raise ValueError(f"{key} = {Ts!r}: the sampling period must be > 0")
    if not (t_end > 0 and math.isfinite(t_end)):
        raise ValueError(f"t_end = {t_end!r}: the duration must be > 0")
    n = round(t_end / Ts)
    if n < 1 or abs(n * Ts - t_end) > 1e-9 * max(1.0, t_end):
        raise ValueError(
            f"{key} = {Ts!r}: the sampling period must divide the experiment duration "
            f"t_end = {t_end!r} (t_end / Ts = {t_end / Ts:.6g} is not an integer)"
        )
    return n


@dataclass(frozen=True)
class SampleContext:
    """What the simulator uses at one control sample (for step-by-step analyses).

    Passed to :attr:`Simulation.on_sample`. With :meth:`Simulation.advance` it gives the
    closed loop's one-period map at this sample: ``x`` is the plant state ``[q; dq]``,
    ``tau`` the controller's torque after the motor ``mask`` (passive or faulty joints
    0), ``lock`` the engaged brakes (or None) and ``phase`` the :class:`Phase` in force.
    """

    k: int
    t: float
    x: np.ndarray
    phase: Phase
    ref: ReferenceSample
    mask: np.ndarray
    lock: object
    tau: np.ndarray


@dataclass
class SimulationResult:
    """Output of :meth:`Simulation.run`.

    Attributes
    ----------
    frame : pandas.DataFrame
        One row per control sample with :data:`replicate.core.io.TRAJECTORY_COLUMNS` (+ extras).
    events : list of dict
        Phase switches ``{"t": ..., "phase": ...}``.
    """

    frame: object
    events: list = field(default_factory=list)


@dataclass
class Simulation:
    """A closed-loop run: phases, plant parameters, disturbance, faults and brakes."""

    phases: Sequence[Phase]
    t_end: float
    Ts: float
    q0: Sequence[float] = (0.0, 0.0, 0.0)
    dq0: Sequence[float] = (0.0, 0.0, 0.0)
    plant: model.ArmParameters | None = None
    configuration: str = "AAA"
    disturbance: Callable[[float], np.ndarray] | None = None
    faults: Sequence[Fault] = ()
    brakes: Brakes = field(default_factory=Brakes)
    substeps: int = 4
    on_sample: Callable[[SampleContext], np.ndarray | None] | None = None
    """Called at every control sample with its :class:`SampleContext`; it may return an
    extra joint torque (N m, shape (3,)) that is held over the period and added to the
    plant input like an external disturbance (not masked; recorded in ``taud``), or None.
    ``None`` (default): nothing is called."""

    def __post_init__(self) -> None:
        if not self.phases:
            raise ValueError("simulation: at least one phase is needed")
        if not (isinstance(self.substeps, int) and self.substeps >= 1):
            raise ValueError(f"substeps = {self.substeps!r}: must be an integer >= 1")
        self.n_samples = check_period(self.t_end, self.Ts)
        if len(self.configuration) != 3 or set(self.configuration) - {"A", "P"}:
            raise ValueError(f"configuration = {self.configuration!r}: three letters A/P")

    # the plant's right-hand side -----------------------------------------------
    def _rhs(self, t, x, tau_motor, lock: _Lock | None):
        q, dq = x[:3], x[3:]
        tau = tau_motor
        if self.disturbance is not None:
            tau = tau + self.disturbance(t)
        if lock is not None:
            s = 1.0 - math.exp(-max(t - lock.on, 0.0) / self.brakes.lag)
            tau = tau - s * (lock.k * (q - lock.pos) + lock.c * dq)
        out = np.empty(6)
        out[:3] = dq
        out[3:] = model.forward_dynamics(q, dq, tau, self.plant)
        return out

    def _integrate(self, t: float, x: np.ndarray, tau: np.ndarray, lock) -> np.ndarray:
        """One control period: classical RK4 with ``substeps`` steps, torque held (ZOH)."""
        h = self.Ts / self.substeps
        for j in range(self.substeps):
            tj = t + j * h
            k1 = self._rhs(tj, x, tau, lock)
            k2 = self._rhs(tj + h / 2, x + h / 2 * k1, tau, lock)
            k3 = self._rhs(tj + h / 2, x + h / 2 * k2, tau, lock)
            k4 = self._rhs(tj + h, x + h * k3, tau, lock)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return x

    def advance(self, t: float, x: np.ndarray, tau: np.ndarray, lock=None) -> np.ndarray:
        """The plant state one control period after state ``x = [q; dq]`` at time ``t``,
        with the joint torque ``tau`` held (ZOH) and the brakes ``lock`` (a
        :class:`SampleContext`'s); the same RK4 integration as :meth:`run`."""
        return self._integrate(t, np.asarray(x, dtype=float), np.asarray(tau, dtype=float),
                               lock)

    def _lock(self, ph: Phase, t: float, q: np.ndarray) -> _Lock | None:
        """The brakes of a phase: spring-damper about the positions at engagement."""
        if not ph.locked:
            return None
        mask = np.zeros(3)
        mask[list(ph.locked)] = 1.0
        Mdiag = np.diag(model.inertia(q, self.plant))
        c = 2 * self.brakes.damping_ratio * np.sqrt(self.brakes.stiffness * Mdiag)
        return _Lock(pos=np.where(mask > 0, q, 0.0), k=self.brakes.stiffness * mask,
                     c=c * mask, on=t)

    def _torque(self, ph: Phase, t, q, dq, ref, mask, k, extras) -> np.ndarray:
        """The controller's torque at a sample, zeroed on passive and faulty joints."""
        if ph.controller is None:
            return np.zeros(3)
        tau = np.asarray(ph.controller(t, q, dq, ref), dtype=float).reshape(3) * mask
        info = getattr(ph.controller, "info", None)
        if callable(info):
            for key, val in info().items():
                extras.setdefault(key, np.full(self.n_samples + 1, np.nan))[k] = val
        if not np.all(np.isfinite(tau)):
            raise FloatingPointError(
                f"controller of phase {ph.name!r} returned a non-finite torque at t = {t:.4f} s")
        return tau

    def run(self) -> SimulationResult:
        """Simulate from ``t = 0`` to ``t_end``; return one row per control sample."""
        Ts, n = self.Ts, self.n_samples + 1
        x = np.concatenate((np.asarray(self.q0, float), np.asarray(self.dq0, float)))
        base_mask = np.array([c == "A" for c in self.configuration], dtype=float)
        rec = {k: np.zeros((n, 3)) for k in _RECORDED}
        phase_names: list[str] = []
        extras: dict[str, np.ndarray] = {}
        events: list[dict] = []
        phase_idx, t_start = 0, 0.0

        def enter(ph: Phase, t: float):
            q, dq = x[:3], x[3:]
            spec = ph.reference or Replan(target=q.copy(), durations=[1.0, 1.0, 1.0])
            events.append({"t": float(t), "phase": ph.name})
            return spec.start(t, q.copy(), dq.copy()), self._lock(ph, t, q)

        traj, lock = enter(self.phases[0], 0.0)
        for k in range(n):
            t = k * Ts
            q, dq = x[:3].copy(), x[3:].copy()
            while (self.phases[phase_idx].until is not None  # switch at the sample instants
                   and phase_idx + 1 < len(self.phases)
                   and self.phases[phase_idx].until.done(t, t_start, q, dq)):
                phase_idx, t_start = phase_idx + 1, t
                traj, lock = enter(self.phases[phase_idx], t)
            ph = self.phases[phase_idx]
            ref = ReferenceSample(*traj(t))
            mask = base_mask.copy()
            for f in self.faults:
                if t >= f.time - 1e-9:
                    mask[f.joint] = 0.0
            tau = self._torque(ph, t, q, dq, ref, mask, k, extras)
            held = None
            if self.on_sample is not None:
                held = self.on_sample(SampleContext(k, t, x.copy(), ph, ref, mask.copy(),
                                                    lock, tau.copy()))
                if held is not None:
                    held = np.asarray(held, dtype=float).reshape(3)
            rec["q"][k], rec["dq"][k] = q, dq
            rec["qd"][k], rec["dqd"][k], rec["tau"][k] = ref.qd, ref.dqd, tau
            rec["taud"][k] = self.disturbance(t) if self.disturbance is not None else 0.0
            if held is not None:
                rec["taud"][k] = rec["taud"][k] + held
            phase_names.append(ph.name)
            if k == n - 1:
                break
            x = self._integrate(t, x, tau if held is None else tau + held, lock)
            if not np.all(np.isfinite(x)):
                raise FloatingPointError(f"the plant state diverged at t = {t + Ts:.4f} s")
        return SimulationResult(frame=_frame(Ts, rec, phase_names, extras), events=events)


_RECORDED = ("q", "dq", "qd", "dqd", "tau", "taud")


@dataclass(frozen=True)
class _Lock:
    """Engaged brakes: lock positions, stiffness and damping per joint, engagement time."""

    pos: np.ndarray
    k: np.ndarray
    c: np.ndarray
    on: float


def _frame(Ts: float, rec: dict, phase_names: list[str], extras: dict):
    """The trajectory table: one row per control sample (io.TRAJECTORY_COLUMNS + extras)."""
    import pandas as pd

    n = len(phase_names)
    cols = {"t": np.arange(n) * Ts}
    for key in _RECORDED:
        for j in range(3):
            cols[f"{key}{j + 1}"] = rec[key][:, j]
    frame = pd.DataFrame(cols)
    frame["phase"] = pd.Series(phase_names, dtype="string")
    for key, val in extras.items():
        frame[key] = val
    return frame
