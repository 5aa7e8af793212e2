"""Batched sampled-data simulation: N plants of one run at once.

:func:`simulate_batch` runs the scenario of a :class:`replicate.simulation.simulate.Simulation`
(its phases, end conditions, references, faults, brakes and disturbance, as
:func:`replicate.paper.experiments.build_simulation` builds them) on N true plants
(:class:`replicate.arm.plant.PlantBatch`) with the I/O of
:class:`replicate.simulation.hardware.Hardware`. The plant is the leading axis of every array.
What differs per plant:

* the dynamics (its own ``m, I, lc, F`` and Coulomb friction; RK4 in
  :mod:`replicate.simulation.batch_integrator`);
* the phase: an end condition (``JointSettled``) holds at a different sample per plant,
  so the phase switches, the new references (``Replan`` from the plant's own position) and
  the brakes' lock positions are per plant;
* the measured state the controllers see (:mod:`replicate.simulation.hardware`).

The controllers are the batched laws of :mod:`replicate.simulation.batch_controllers` (the nominal
model for every plant). Faults act at fixed times. A plant that diverges (a non-finite
state or torque, a joint faster than ``max_speed`` or farther than ``max_error`` from its
reference, A-ROB-11) is flagged with the time, the joint and the reason and frozen; the
others go on. With the ideal I/O and one plant the result equals ``Simulation.run`` to
1e-12 (``tests/simulation/test_batch.py``).

Examples
--------
>>> import numpy as np
>>> from replicate.simulation.hardware import Hardware
>>> from replicate.arm.model import nominal_parameters
>>> from replicate.arm.plant import PlantBatch
>>> from replicate.simulation.simulate import Phase, Simulation
>>> def push(t, q, dq, qd, dqd, ddqd):
...     return np.tile([0.05, 0.0, 0.0], (len(q), 1)), np.zeros(len(q), bool)
>>> sim = Simulation(phases=[Phase("AAA", None)], t_end=0.5, Ts=0.005, substeps=5)
>>> res = simulate_batch(sim, PlantBatch.from_arms([nominal_parameters()] * 2),
...                      Hardware.ideal(2.27), Divergence.never(), laws=[push])
>>> res.q.shape, bool(res.q[-1, 0, 0] > 0), res.diverged.tolist()
((101, 2, 3), True, [False, False])
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from replicate.arm import model
from replicate.arm.partition import GENERAL_PARTITIONS
from replicate.arm.plant import PlantBatch
from replicate.arm.trajectory import Quintic
from replicate.simulation.batch_controllers import BatchLaw, batched
from replicate.simulation.batch_integrator import default_engine, integrate, parameter_rows
from replicate.simulation.hardware import Hardware
from replicate.simulation.lock import Unlock
from replicate.simulation.simulate import (
    AfterDuration,
    AtTime,
    FixedReference,
    JointSettled,
    Replan,
    Simulation,
)

__all__ = ["Divergence", "BatchResult", "simulate_batch", "check_step", "RECORD_LEVELS",
           "uncontrolled_joints"]

RECORD_LEVELS = ("metrics", "full")
"""``metrics``: what the metrics need (q, qd, tau, flags); ``full``: also dq, dqd, the
commanded torque and the measured positions."""


@dataclass(frozen=True)
class Divergence:
    """When a plant counts as diverged (A-ROB-11); a non-finite value always does."""

    max_speed: float
    max_error: float
    max_uncontrolled: float = math.inf
    """Bound on the error of an uncontrolled joint (:func:`uncontrolled_joints`), rad
    (A-LOCK-6)."""

    @classmethod
    def from_config(cls, rob: dict) -> Divergence:
        """From ``robustness.divergence`` (deg/s, deg) in rad/s and rad."""
        d = rob["divergence"]
        return cls(math.radians(d["max_speed_deg_s"]), math.radians(d["max_error_deg"]),
                   math.radians(d.get("max_uncontrolled_error_deg", math.inf)))

    @classmethod
    def never(cls) -> Divergence:
        """Only non-finite values count (the single-plant simulator's rule)."""
        return cls(math.inf, math.inf)

    def flags(self, q, dq, qd, uncontrolled) -> list[tuple[np.ndarray, str]]:
        """``[(bad, reason)]``: per row of ``q, dq, qd`` (S, 3) and joint, whether it is
        beyond the ``speed``, ``error`` or ``uncontrolled`` bound; ``uncontrolled`` (S, 3)
        marks the joints of the running phase that nothing controls."""
        return [(np.abs(dq) > self.max_speed, "speed"),
                (np.abs(q - qd) > self.max_error, "error"),
                (uncontrolled & (np.abs(q - qd) > self.max_uncontrolled), "uncontrolled")]


def uncontrolled_joints(phases) -> np.ndarray:
    """(n_phases, 3) bool: the joints of each phase that are neither in its partition's
    ``q_c`` nor locked (joint 1 in APA_u); none for a phase without a partition."""
    out = np.zeros((len(phases), 3), dtype=bool)
    for p, ph in enumerate(phases):
        part = GENERAL_PARTITIONS.get(ph.name)
        if part is not None and ph.controller is not None:
            out[p] = [j not in part.controlled and j not in ph.locked for j in range(3)]
    return out


@dataclass
class BatchResult:
    """Output of :func:`simulate_batch`. Arrays are sample-major: (n_samples, N, ...).

    Attributes
    ----------
    t : ndarray (n,)
        Sample times.
    ids : ndarray (N,)
        Plant ids.
    phases : tuple of str
        Phase names; ``phase`` holds indices into it.
    q, qd, tau : ndarray (n, N, 3)
        True positions, references and applied (saturated, delayed) torques; NaN after a
        plant diverged.
    taud : ndarray (n, 3)
        External disturbance (the same for every plant).
    phase : ndarray of int8 (n, N)
        Phase index per sample.
    outside, saturated : ndarray of bool (n, N)
        The state is outside the controller's design region; the commanded torque exceeds
        the actuator limit on some joint.
    entered : ndarray (N, n_phases)
        Time each plant entered each phase (NaN: never).
    diverged : ndarray of bool (N,)
    diverged_time, diverged_joint, diverged_reason
        Time (s), 1-based joint and reason of the divergence (NaN, 0, "" if none).
    extra : dict
        ``dq``, ``dqd``, ``tau_cmd``, ``q_meas`` (n, N, 3) when recorded ``full``.
    """

    t: np.ndarray
    ids: np.ndarray
    phases: tuple[str, ...]
    Ts: float
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    taud: np.ndarray
    phase: np.ndarray
    outside: np.ndarray
    saturated: np.ndarray
    entered: np.ndarray
    diverged: np.ndarray
    diverged_time: np.ndarray
    diverged_joint: np.ndarray
    diverged_reason: list
    limit: float
    extra: dict = field(default_factory=dict)

    @property
    def size(self) -> int:
        """Number of plants."""
        return len(self.ids)

    def frame(self, i: int):
        """Plant ``i``'s trajectory with the columns of ``Simulation.run`` (the
        :data:`replicate.core.io.TRAJECTORY_COLUMNS`, not the controllers' extra columns); needs
        ``record="full"``."""
        import pandas as pd

        if "dq" not in self.extra:
            raise ValueError("BatchResult.frame needs the trajectories recorded 'full'")
        cols = {"t": self.t}
        sig = {"q": self.q, "dq": self.extra["dq"], "qd": self.qd, "dqd": self.extra["dqd"],
               "tau": self.tau}
        for key, arr in sig.items():
            for j in range(3):
                cols[f"{key}{j + 1}"] = arr[:, i, j]
        for j in range(3):
            cols[f"taud{j + 1}"] = self.taud[:, j]
        df = pd.DataFrame(cols)
        df["phase"] = pd.Series(np.asarray(self.phases, dtype=object)[self.phase[:, i]],
                                dtype="string")
        return df

    def percentiles(self, name: str, pct=(5, 50, 95)) -> np.ndarray:
        """Percentiles over the plants that did not diverge of signal ``name`` (``q``,
        ``qd``, ``tau`` or a recorded extra), shape (len(pct), n, 3)."""
        arr = getattr(self, name) if name in ("q", "qd", "tau") else self.extra[name]
        keep = ~self.diverged
        if not keep.any():
            return np.full((len(pct),) + arr[:, 0].shape, np.nan)
        return np.percentile(arr[:, keep], pct, axis=1)


def check_step(plants: PlantBatch, h: float) -> None:
    """Raise if RK4 at step ``h`` cannot integrate the smooth Coulomb law of ``plants``.

    Near zero velocity the law is a viscous term of slope ``Fc / v_s``; RK4 is stable for
    ``h lambda_max(M^-1 D) < 2.78``. This requires ``h max_j(Fc_j / v_s + F_j) /
    lambda_min(M) <= 2`` with ``lambda_min(M)`` over a grid of ``q2, q3`` (A-ROB-3).
    """
    if not np.any(plants.Fc > 0):
        return
    grid = [np.array([0.0, a, b]) for a in (0.0, 1.6, 3.1, -1.6) for b in (0.0, 1.6, 3.1, -1.6)]
    for i in np.flatnonzero(np.any(plants.Fc > 0, axis=1)):
        arm = plants.arm(i)
        lam = min(np.linalg.eigvalsh(model.inertia(q, arm))[0] for q in grid)
        bound = h * float(np.max(plants.Fc[i] / plants.smoothing + plants.F[i])) / lam
        if bound > 2.0:
            raise ValueError(
                f"robustness.coulomb.smoothing_deg_s = {math.degrees(plants.smoothing):.4g}: "
                f"the smooth Coulomb law of plant {plants.ids[i]} is too stiff for RK4 at "
                f"h = {h:g} s (h max(Fc/v_s + F)/lambda_min(M) = {bound:.3g} > 2); raise the "
                "smoothing or the number of substeps")


def _done(until, t: float, t_start: np.ndarray, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """The end condition of a phase for each plant (the batched ``until.done``)."""
    if isinstance(until, AtTime):
        return np.full(t_start.shape, t >= until.t - 1e-9)
    if isinstance(until, AfterDuration):
        return t - t_start >= until.duration - 1e-9
    if isinstance(until, JointSettled):
        j = until.joint
        return until.rule.reached(t - t_start, until.min_duration, q[:, j] - until.target,
                                  dq[:, j])
    if isinstance(until, Unlock):
        return until.rule.unlock(t - t_start, q[:, until.joint] - until.target)
    raise TypeError(f"end condition {type(until).__name__}: not supported by the batch")


def _quintic(t: float, q0, qf, T, t0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:class:`replicate.arm.trajectory.Quintic` at ``t`` for per-plant q0, qf, T (N, 3),
    t0 (N,)."""
    s = np.clip((t - t0[:, None]) / T, 0.0, 1.0)
    d = qf - q0
    inside = (s > 0.0) & (s < 1.0)
    pos = q0 + d * (10 * s**3 - 15 * s**4 + 6 * s**5)
    vel = np.where(inside, d * (30 * s**2 - 60 * s**3 + 30 * s**4) / T, 0.0)
    acc = np.where(inside, d * (60 * s - 180 * s**2 + 120 * s**3) / T**2, 0.0)
    return pos, vel, acc


def simulate_batch(sim: Simulation, plants: PlantBatch, hardware: Hardware,
                   divergence: Divergence, *, laws: list[BatchLaw | None] | None = None,
                   metas: list[dict | None] | None = None, record: str = "metrics",
                   engine: str | None = None) -> BatchResult:
    """Simulate the scenario ``sim`` on every plant of ``plants``.

    Parameters
    ----------
    sim : Simulation
        The scenario; its ``plant`` is not used (the plants are ``plants``).
    plants : PlantBatch
        The N true plants.
    hardware : Hardware
        Sensors and actuators (:meth:`Hardware.ideal` for exact I/O).
    divergence : Divergence
        When a plant counts as diverged.
    laws : list, optional
        One batched law (or None: no torque) per phase of ``sim``; by default the batched
        laws of the phases' controllers (:func:`replicate.simulation.batch_controllers.batched`,
        with ``metas`` the gains metadata per phase).
    record : str
        One of :data:`RECORD_LEVELS`.
    engine : str, optional
        ``numba`` or ``numpy`` (default: numba when installed).
    """
    if record not in RECORD_LEVELS:
        raise ValueError(f"record = {record!r}: expected one of {', '.join(RECORD_LEVELS)}")
    if getattr(sim, "on_sample", None) is not None:
        raise ValueError("simulate_batch: Simulation.on_sample hooks are not supported")
    if laws is None:
        metas = metas or [None] * len(sim.phases)
        laws = [batched(ph.controller, meta) for ph, meta in zip(sim.phases, metas, strict=True)]
    if len(laws) != len(sim.phases):
        raise ValueError(f"{len(laws)} laws for {len(sim.phases)} phases")
    check_step(plants, sim.Ts / sim.substeps)
    run = _BatchRun(sim, plants, hardware, divergence, laws, record,
                    engine or default_engine())
    return run.run()


class _BatchRun:
    """The state of one batched run (see :func:`simulate_batch`)."""

    def __init__(self, sim, plants, hardware, divergence, laws, record, engine) -> None:
        N, n = plants.size, sim.n_samples + 1
        self.sim, self.plants, self.div, self.laws = sim, plants, divergence, laws
        self.engine, self.record = engine, record
        self.P = parameter_rows(plants)
        self.LK = np.zeros((N, 10))
        self.x = np.tile(np.concatenate((np.asarray(sim.q0, float),
                                         np.asarray(sim.dq0, float))), (N, 1))
        self.io = hardware.start(N, sim.Ts, plants.noise_seed, n)
        self.base_mask = np.array([c == "A" for c in sim.configuration], dtype=float)
        self.phase = np.zeros(N, dtype=np.int8)
        self.t_start = np.zeros(N)
        self.ref = [np.zeros((N, 3)), np.zeros((N, 3)), np.ones((N, 3)), np.zeros(N)]
        self.alive = np.ones(N, dtype=bool)
        self.dv_time, self.dv_joint = np.full(N, np.nan), np.zeros(N, dtype=int)
        self.dv_reason = [""] * N
        self.entered = np.full((N, len(sim.phases)), np.nan)
        names = ("q", "qd", "tau") + (("dq", "dqd", "tau_cmd", "q_meas")
                                       if record == "full" else ())
        self.rec = {k: np.full((n, N, 3), np.nan) for k in names}
        self.flags = {k: np.zeros((n, N), dtype=bool) for k in ("outside", "saturated")}
        self.rec_phase = np.zeros((n, N), dtype=np.int8)
        self.taud = np.zeros((n, 3))
        self.limit = hardware.limit
        self.uncontrolled = uncontrolled_joints(sim.phases)

    # --- events -----------------------------------------------------------------------
    def _flag(self, idx, t: float, joints, reason: str) -> None:
        for i, j in zip(idx, joints, strict=True):
            if self.alive[i]:
                self.alive[i] = False
                self.dv_time[i], self.dv_joint[i], self.dv_reason[i] = t, int(j) + 1, reason

    def _enter(self, p: int, idx: np.ndarray, t: float, qm: np.ndarray) -> None:
        """Plants ``idx`` enter phase ``p`` at ``t``: reference, brakes (``Simulation.run``)."""
        ph = self.sim.phases[p]
        self.entered[idx, p] = t
        self.t_start[idx] = t
        q0, qf, T, t0 = self.ref
        spec = ph.reference
        if isinstance(spec, FixedReference):
            traj = spec.trajectory
            if not isinstance(traj, Quintic):
                raise TypeError(f"phase {ph.name!r}: a batched reference must be a Quintic")
            q0[idx], qf[idx], T[idx], t0[idx] = traj.q0, traj.qf, traj.durations, traj.t0
        elif isinstance(spec, Replan):
            q0[idx], qf[idx] = qm[idx], np.asarray(spec.target, dtype=float)
            if spec.hold:
                qf[np.ix_(idx, list(spec.hold))] = qm[np.ix_(idx, list(spec.hold))]
            T[idx], t0[idx] = np.asarray(spec.durations, dtype=float), t
        elif spec is None:  # hold the position at the phase start
            q0[idx], qf[idx], T[idx], t0[idx] = qm[idx], qm[idx], 1.0, t
        else:
            raise TypeError(f"phase {ph.name!r}: reference {type(spec).__name__} not supported")
        self._lock(ph, idx, t)

    def _lock(self, ph, idx: np.ndarray, t: float) -> None:
        """The brakes of a phase: spring-damper about the true positions at engagement."""
        self.LK[idx] = 0.0
        if not ph.locked:
            return
        b = self.sim.brakes
        mask = np.zeros(3)
        mask[list(ph.locked)] = 1.0
        for i in idx:
            q = self.x[i, :3]
            Mdiag = np.diag(model.inertia(q, self.plants.arm(i)))
            c = 2 * b.damping_ratio * np.sqrt(b.stiffness * Mdiag)
            self.LK[i] = np.concatenate((np.where(mask > 0, q, 0.0), b.stiffness * mask,
                                         c * mask, [t]))

    def _switch(self, t: float, qm: np.ndarray, dqm: np.ndarray) -> None:
        """Advance every plant whose phase has ended (in phase order, as ``Simulation``)."""
        phases = self.sim.phases
        for p in range(len(phases) - 1):
            until = phases[p].until
            sel = np.flatnonzero(self.alive & (self.phase == p))
            if until is None or sel.size == 0:
                continue
            idx = sel[_done(until, t, self.t_start[sel], qm[sel], dqm[sel])]
            if idx.size:
                self.phase[idx] = p + 1
                self._enter(p + 1, idx, t, qm)

    # --- one sample -------------------------------------------------------------------
    def _control(self, t: float, qm, dqm, qd, dqd, ddqd):
        """Commanded torques (zero on passive and faulty joints) and the outside flags."""
        N = self.plants.size
        mask = self.base_mask.copy()
        for f in self.sim.faults:
            if t >= f.time - 1e-9:
                mask[f.joint] = 0.0
        tau, outside = np.zeros((N, 3)), np.zeros(N, dtype=bool)
        for p, law in enumerate(self.laws):
            sel = np.flatnonzero(self.alive & (self.phase == p))
            if law is None or sel.size == 0:
                continue
            tau_p, out_p = law(t, qm[sel], dqm[sel], qd[sel], dqd[sel], ddqd[sel])
            tau[sel] = np.asarray(tau_p, dtype=float) * mask
            outside[sel] = out_p
        bad = np.flatnonzero(self.alive & ~np.all(np.isfinite(tau), axis=1))
        if bad.size:
            self._flag(bad, t, np.argmin(np.isfinite(tau[bad]), axis=1), "non-finite torque")
            tau[bad] = 0.0
        return tau, outside, mask

    def _watch(self, t: float, qd: np.ndarray) -> None:
        """Flag plants beyond the divergence limits at this sample (A-ROB-11)."""
        q, dq = self.x[:, :3], self.x[:, 3:]
        for bad, reason in self.div.flags(q, dq, qd, self.uncontrolled[self.phase]):
            idx = np.flatnonzero((bad & self.alive[:, None]).any(axis=1))
            if idx.size:
                self._flag(idx, t, np.argmax(bad[idx], axis=1), reason)

    def _disturbance(self, t: float, h: float, nsub: int) -> np.ndarray:
        W = np.zeros((nsub, 3, 3))
        d = self.sim.disturbance
        if d is not None:
            for j in range(nsub):
                tj = t + j * h  # the stage times of Simulation._integrate
                W[j, 0], W[j, 1], W[j, 2] = d(tj), d(tj + h / 2), d(tj + h)
        return W

    def _step(self, t: float, tau: np.ndarray) -> None:
        """Integrate one period; flag plants whose state became non-finite."""
        sim = self.sim
        h = sim.Ts / sim.substeps
        new = integrate(self.x, tau, self._disturbance(t, h, sim.substeps), t, h,
                        sim.substeps, self.P, self.LK, sim.brakes.lag, self.alive, self.engine)
        bad = np.flatnonzero(self.alive & ~np.all(np.isfinite(new), axis=1))
        if bad.size:
            fin = np.isfinite(new[bad]).reshape(-1, 2, 3).all(axis=1)
            self._flag(bad, t + sim.Ts, np.argmin(fin, axis=1), "non-finite state")
            new[bad] = self.x[bad]
        self.x = new

    def _store(self, k: int, t: float, sig: dict, outside, tau_cmd) -> None:
        live = self.alive
        for key, val in sig.items():
            if key in self.rec:
                self.rec[key][k, live] = val[live]
        self.rec_phase[k] = self.phase
        self.flags["outside"][k] = outside & live
        self.flags["saturated"][k] = np.any(np.abs(tau_cmd) > self.limit, axis=1) & live
        d = self.sim.disturbance
        self.taud[k] = d(t) if d is not None else 0.0

    def run(self) -> BatchResult:
        sim = self.sim
        n = sim.n_samples + 1
        qm, dqm = self.io.measure(self.x[:, :3], self.x[:, 3:])
        self._enter(0, np.arange(self.plants.size), 0.0, qm)
        for k in range(n):
            t = k * sim.Ts
            if k:
                qm, dqm = self.io.measure(self.x[:, :3], self.x[:, 3:])
            self._switch(t, qm, dqm)
            qd, dqd, ddqd = _quintic(t, *self.ref)
            self._watch(t, qd)
            tau_cmd, outside, mask = self._control(t, qm, dqm, qd, dqd, ddqd)
            tau = self.io.apply(tau_cmd) * mask  # a faulty motor gives no torque
            self._store(k, t, {"q": self.x[:, :3], "qd": qd, "tau": tau, "dq": self.x[:, 3:],
                               "dqd": dqd, "tau_cmd": tau_cmd, "q_meas": qm}, outside, tau_cmd)
            if k == n - 1 or not self.alive.any():
                break
            self._step(t, tau)
        return self._result()

    def _result(self) -> BatchResult:
        sim, rec = self.sim, self.rec
        extra = {k: rec[k] for k in ("dq", "dqd", "tau_cmd", "q_meas") if k in rec}
        return BatchResult(
            t=np.arange(sim.n_samples + 1) * sim.Ts, ids=self.plants.ids,
            phases=tuple(ph.name for ph in sim.phases), Ts=sim.Ts, q=rec["q"], qd=rec["qd"],
            tau=rec["tau"], taud=self.taud, phase=self.rec_phase,
            outside=self.flags["outside"], saturated=self.flags["saturated"],
            entered=self.entered, diverged=~self.alive, diverged_time=self.dv_time,
            diverged_joint=self.dv_joint, diverged_reason=self.dv_reason, limit=self.limit,
            extra=extra)
