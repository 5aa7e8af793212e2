"""The experiments of Sections VI and VII, rebuilt as simulations.

========================  =========  ==================================================
experiment                section    scenario
========================  =========  ==================================================
``fully_actuated``        VI-A       AAA, disturbance from 2.0 s (Figs. 2-5)
``underactuated``         VI-B       APA_u then APA_l, disturbance from 0.3 s (6-9)
``fault_no_brakes``       VI-C       AAA, fault of joint 2 at 2.5 s, APA without brakes
``fault_brakes``          VI-C       as above, all joints locked t_f = 1 s first (14-17)
``markov_fault``          VII-C      AAA, fault of joint 2 at 4.0 s, Markovian (19-21)
========================  =========  ==================================================

:func:`build_simulation` turns an experiment's configuration into a
:class:`~replicate.simulation.simulate.Simulation`, given a *controller factory*
``phase -> controller`` so that every controller faces exactly the same scenario.

Examples
--------
>>> from replicate.config import load_config
>>> from replicate.arm.model import nominal_parameters
>>> sim = build_simulation("underactuated", load_config(), lambda phase: None,
...                        nominal_parameters())
>>> [ph.name for ph in sim.phases], sim.configuration
(['APA_u', 'APA_l'], 'APA')
"""

from __future__ import annotations

import importlib
import math
import time
from collections.abc import Callable

import numpy as np

from replicate.arm.faults import FAULT_PHASES
from replicate.arm.model import ArmParameters
from replicate.arm.partition import GENERAL_PARTITIONS
from replicate.arm.plant import plant_parameters
from replicate.arm.trajectory import Quintic
from replicate.core.vocabulary import (
    AAA,
    BRAKE_PHASE,
    CONTROLLER_MODULES,
    EXPERIMENTS,
    RUNS,
)
from replicate.paper.metrics import disturbance_ratio
from replicate.simulation.batch import Divergence
from replicate.simulation.lock import LockRule, Unlock
from replicate.simulation.outcome import run_outcome, with_outcome_columns
from replicate.simulation.simulate import (
    AfterDuration,
    AtTime,
    Brakes,
    Disturbance,
    Fault,
    FixedReference,
    JointSettled,
    Phase,
    Replan,
    Simulation,
)

__all__ = ["build_simulation", "controller_factory", "disturbance", "disturbance_ratios",
           "fault_phases", "outcome_record", "run_experiment"]

TIME_BASES = ("absolute", "shifted")
"""The two readings of the disturbance's time base (A-EXP-1)."""


def _rad(values) -> np.ndarray:
    return np.radians(np.asarray(values, dtype=float))


def disturbance(d: dict, time_base: str | None = None) -> Disturbance:
    """The disturbance of an experiment's ``disturbance`` config section (SI units);
    ``time_base`` overrides the configured reading (A-EXP-1)."""
    return Disturbance(
        amplitude=tuple(d["amplitude_Nm"]),
        decay=tuple(d["decay_per_s"]),
        omega=float(d["omega_rad_s"]),
        start=float(d["start_s"]),
        time_base=time_base or d["time_base"],
    )


def _replan(qf, durations, phase: str) -> Replan:
    """A new quintic for ``phase``: its q_c get ``durations`` in order, the other joint is
    held (and takes the first duration), as the paper's (T, T, T') for APA."""
    part = GENERAL_PARTITIONS[phase]
    dur = [float(durations[0])] * 3
    for k, j in enumerate(part.controlled):
        dur[j] = float(durations[k])
    hold = tuple(j for j in range(3) if j not in part.controlled)
    return Replan(target=qf, durations=tuple(dur), hold=hold)


def _lock_cycles(exp: dict, qf: np.ndarray, ctrl, joint: int, first: tuple, again: tuple,
                 locked_ref) -> list[Phase]:
    """The passive ``joint`` (1-based) unlocked until it has reached its set point by the
    experiment's lock rule (:class:`~replicate.simulation.lock.LockRule`, A-EXP-3,
    A-LOCK-1 to -4), then locked; under ``retry`` the pair repeats while the locked joint
    is off target (VII-A's switching between the sets), at most ``max_cycles`` times.

    ``first`` and ``again`` are ``(reference, min_duration)`` of the first and of a
    repeated unlocked phase; ``locked_ref`` is the locked phase's reference.
    """
    rule = LockRule.from_experiment(exp)
    unl, lck = FAULT_PHASES[joint]
    j0, target = joint - 1, float(qf[joint - 1])
    c_unl, c_lck = ctrl(unl), ctrl(lck)
    out = []
    for k in range(rule.cycles):
        ref, min_duration = first if k == 0 else again
        last = k == rule.cycles - 1
        out += [Phase(unl, c_unl, reference=ref,
                      until=JointSettled(j0, target, rule, min_duration)),
                Phase(lck, c_lck, reference=locked_ref, locked=(j0,),
                      until=None if last else Unlock(j0, target, rule))]
    return out


def _passive_phases(exp: dict, qf: np.ndarray, ctrl, joint: int, first_ref=None,
                    t_start: float = 0.0) -> list[Phase]:
    """The passive ``joint`` (1-based) unlocked, then locked: APA_u (q_c = [q2, q3]) then
    APA_l (q_c = [q1, q3], joint 2 locked) for joint 2, as Section III orders them.

    The unlocked phase lasts at least until its reference has arrived (A-EXP-3): ``T1``
    for a new quintic, or the rest of the running reference ``first_ref`` after
    ``t_start``. The locked phase replans to ``qf`` with ``T2``; a repeated unlocked phase
    (``retry``) replans with ``T1``.
    """
    unl, lck = FAULT_PHASES[joint]
    T1, T2 = exp["phase1_durations_s"], exp["phase2_durations_s"]
    again = (_replan(qf, T1, unl), max(T1))
    first = again if first_ref is None else (
        first_ref, max(0.0, first_ref.trajectory.end_time - t_start))
    return _lock_cycles(exp, qf, ctrl, joint, first, again, _replan(qf, T2, lck))


def fault_phases(name: str, exp: dict, q0, qf, ctrl, joint: int) -> list[Phase]:
    """The phases of fault experiment ``name`` with a fault of ``joint`` (1-based): AAA
    until the fault, then the experiment's reconfiguration (joint 2: the paper's runs).

    ``fault_no_brakes``: the unlocked controller takes over the running reference
    (A-EXP-4); ``fault_brakes``: all joints locked for ``t_f`` first, then new quintics;
    ``markov_fault``: the Markov chain keeps the reference (Section VII-C).
    """
    t_fault = float(exp["fault_time_s"])
    ref = FixedReference(Quintic(q0, qf, exp["durations_s"]))
    aaa = Phase(AAA, ctrl(AAA), reference=ref, until=AtTime(t_fault))
    if name == "fault_no_brakes":
        return [aaa, *_passive_phases(exp, qf, ctrl, joint, first_ref=ref, t_start=t_fault)]
    if name == "fault_brakes":
        brake = Phase(BRAKE_PHASE, None, locked=(0, 1, 2),
                      until=AfterDuration(exp["brake_time_s"]))
        return [aaa, brake, *_passive_phases(exp, qf, ctrl, joint)]
    if name != "markov_fault":
        raise ValueError(f"experiment = {name!r}: not a fault experiment")
    rest = max(0.0, ref.trajectory.end_time - t_fault)
    return [aaa, *_lock_cycles(exp, qf, ctrl, joint, (ref, rest), (ref, 0.0), ref)]


def build_simulation(name: str, cfg: dict, ctrl: Callable[[str], object],
                     arm: ArmParameters, *, fault_joint: int | None = None) -> Simulation:
    """Build the simulation of experiment ``name``.

    Parameters
    ----------
    name : str
        One of :data:`replicate.core.vocabulary.EXPERIMENTS`.
    cfg : dict
        The validated configuration (``experiments``, ``simulation``, ``plant``,
        ``brakes``).
    ctrl : callable
        ``ctrl(phase) -> controller`` for phase in ``AAA``, ``APA_u``, ``APA_l``.
    arm : ArmParameters
        Table I, the controllers' nominal model; the true plant is ``arm`` perturbed by
        the ``plant`` section (:func:`replicate.arm.plant.plant_parameters`).
    fault_joint : int, optional
        The faulty joint (1-based) of a fault experiment; default the experiment's
        ``fault_joint`` (2, the paper's). The general-fault study sets it.
    """
    if name not in EXPERIMENTS:
        raise ValueError(f"experiment = {name!r}: expected one of {', '.join(EXPERIMENTS)}")
    exp = cfg["experiments"][name]
    sim_cfg = cfg["simulation"]
    Ts = float(exp.get("Ts", sim_cfg["Ts"]))
    h = sim_cfg["Ts"] / sim_cfg["substeps"]  # the integration step stays the same
    b = cfg["brakes"]
    brakes = Brakes(stiffness=b["stiffness_Nm_per_rad"], damping_ratio=b["damping_ratio"],
                    lag=b["lag_s"])
    q0, qf = _rad(exp["q0_deg"]), _rad(exp["qf_deg"])
    common = dict(t_end=float(exp["t_end_s"]), Ts=Ts, q0=tuple(q0),
                  substeps=max(1, round(Ts / h)), brakes=brakes,
                  plant=plant_parameters(cfg["plant"], arm))
    if name == "fully_actuated":
        ref = FixedReference(Quintic(q0, qf, exp["durations_s"]))
        return Simulation(phases=[Phase(AAA, ctrl(AAA), reference=ref)], configuration="AAA",
                          disturbance=disturbance(exp["disturbance"]), **common)
    if name == "underactuated":
        return Simulation(phases=_passive_phases(exp, qf, ctrl, 2),
                          configuration="APA", disturbance=disturbance(exp["disturbance"]),
                          **common)
    joint = int(exp["fault_joint"]) if fault_joint is None else int(fault_joint)
    if joint not in FAULT_PHASES:
        raise ValueError(f"fault_joint = {joint!r}: expected one of {list(FAULT_PHASES)}")
    faults = (Fault(joint=joint - 1, time=float(exp["fault_time_s"])),)
    return Simulation(phases=fault_phases(name, exp, q0, qf, ctrl, joint),
                      configuration="AAA", faults=faults, **common)


def controller_factory(controller: str, gains: dict[str, str],
                       arm: ArmParameters) -> Callable[[str], object]:
    """``phase -> controller`` built from gain files (``{phase: path}``), each read as a
    :class:`~replicate.core.io.Gains` for the controller's ``controller_from_gains``.

    The controller's module is :data:`replicate.core.vocabulary.CONTROLLER_MODULES`
    ``[controller]``; it is imported here, by name, so that a run imports only its own
    controller (the workflow's code-driven reruns rely on it, :mod:`replicate.sources`).
    For ``markovian`` a single file (key ``markov``) serves every phase. ``arm`` is the
    controllers' nominal model (Table I).
    """
    if controller not in CONTROLLER_MODULES:
        raise ValueError(f"controller = {controller!r}: expected one of "
                         f"{', '.join(CONTROLLER_MODULES)}")
    from replicate.core.io import load_gains

    mod = importlib.import_module(CONTROLLER_MODULES[controller])

    def make(phase: str):
        key = phase if phase in gains else "markov"
        if key not in gains:
            raise ValueError(f"controller {controller!r}, phase {phase!r}: no gains file given")
        return mod.controller_from_gains(load_gains(gains[key]), phase, arm)

    return make


def disturbance_ratios(frame, dist_cfg: dict) -> dict:
    """The disturbance ratio of a run under both readings of the time base (A-EXP-1).

    Section VI says the peak of ``tau_d`` is about 40 % (VI-A) or 30 % (VI-B) of "the
    torque value" at the start. The torque at the start is the same under both readings
    (the disturbance has not acted yet); the peak of each reading is taken over the run's
    samples (:func:`replicate.paper.metrics.disturbance_ratio`). ``ratio`` is
    ``max_j peak_j / max_j |tau_j(t_s)|`` over the joints the disturbance acts on.
    """
    t = frame["t"].to_numpy(dtype=float)
    start = float(dist_cfg["start_s"])
    out = {"start_s": start}
    for base in TIME_BASES:
        d = disturbance(dist_cfg, base)
        r = disturbance_ratio(frame, start, taud=np.array([d(tk) for tk in t]))
        out["torque_at_start_Nm"] = r["torque_at_start_Nm"]
        out[base] = {"peak_Nm": r["peak_Nm"],
                     "ratio_per_joint": [None if math.isnan(v) else v for v in r["per_joint"]],
                     "ratio": None if math.isnan(r["ratio_of_maxima"]) else r["ratio_of_maxima"]}
    return out


def outcome_record(sim: Simulation, result, exp: dict, rob: dict | None,
                   divergence: Divergence | None = None) -> dict:
    """The run's task outcome (A-LOCK-5) with the robustness study's divergence limits and
    settling band (``robustness.divergence``, ``robustness.settling_band_deg``), so that a
    nominal run and a batched plant are judged alike; without them only a non-finite state
    diverges and the band is the lock tolerance. ``divergence`` overrides the limits."""
    if rob is None:
        div, band = None, math.radians(exp.get("settle_tol_deg", 1.0))
    else:
        div, band = Divergence.from_config(rob), math.radians(rob["settling_band_deg"])
    div = divergence or div
    out = run_outcome(sim, result.frame, result.events, _rad(exp["qf_deg"]), band, div)
    out["lock_rule"] = exp.get("lock_rule", "tolerance")
    return out


def run_experiment(name: str, controller: str, cfg: dict, gains: dict[str, str],
                   arm: ArmParameters):
    """Simulate ``name`` with ``controller``; return ``(frame, metadata)``.

    ``cfg`` is the validated configuration, ``gains`` the run's gains files
    (:func:`replicate.core.vocabulary.run_gains`) and ``arm`` Table I.
    """
    if (name, controller) not in RUNS:
        raise ValueError(f"experiment {name!r} is not run with controller {controller!r} "
                         f"(runs: {[f'{e}/{c}' for e, c in RUNS]})")
    sim = build_simulation(name, cfg, controller_factory(controller, gains, arm), arm)
    t0 = time.perf_counter()
    result = sim.run()
    elapsed = time.perf_counter() - t0
    frame = result.frame
    meta = {"experiment": name, "controller": controller, "events": result.events,
            "Ts": sim.Ts, "substeps": sim.substeps, "simulate_time_s": elapsed,
            "plant": cfg["plant"]}
    exp = cfg["experiments"][name]
    meta.update(outcome_record(sim, result, exp, cfg.get("robustness")))
    frame = with_outcome_columns(frame, meta)  # outcome, lock_time_s, lock_cycles (issue 20)
    if EXPERIMENTS[name].disturbance:
        meta["disturbance"] = exp["disturbance"]
        meta["disturbance_ratio"] = disturbance_ratios(frame, exp["disturbance"])
    return frame, meta
