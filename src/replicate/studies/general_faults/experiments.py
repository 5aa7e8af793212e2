"""The fault experiments of Sections VI-C and VII-C with the fault in any joint (issue 15).

:func:`build_fault_simulation` is :func:`replicate.paper.experiments.build_simulation` of the
experiments ``fault_no_brakes``, ``fault_brakes`` and ``markov_fault`` with the faulty
joint as a parameter: AAA until the fault, then (VI-C with brakes: all joints locked for
``t_f``) the faulty joint's unlocked phase until that joint has reached its set point, then
its locked phase. For joint 2 it builds the very same phases (the paper's runs,
``tests/studies/general_faults/test_general_faults.py`` compares the trajectories sample by sample).

A run that diverges (an error or a speed beyond ``general_faults.divergence``) has its
torque switched off from then on and is recorded as unstable (A-GF-6), instead of ending
in a non-finite state.

Examples
--------
>>> from replicate.config import load_config
>>> from replicate.arm.model import nominal_parameters
>>> sim = build_fault_simulation(1, "brakes", load_config(), lambda phase: None,
...                              nominal_parameters())
>>> [ph.name for ph in sim.phases], sim.faults[0].joint
(['AAA', 'brake', 'PAA_u', 'PAA_l'], 0)
"""

from __future__ import annotations

import importlib
import math
import time

import numpy as np

from replicate.arm.faults import FAULT_PHASES
from replicate.arm.model import ArmParameters
from replicate.arm.partition import GENERAL_PARTITIONS
from replicate.arm.plant import plant_parameters
from replicate.arm.trajectory import Quintic
from replicate.core.vocabulary import AAA, BRAKE_PHASE, CONTROLLER_MODULES, CONTROLLERS
from replicate.simulation.simulate import (
    AfterDuration,
    AtTime,
    Brakes,
    Fault,
    FixedReference,
    JointSettled,
    Phase,
    Replan,
    Simulation,
)
from replicate.studies.general_faults.names import GENERAL_RUNS, SCENARIO_BASE

__all__ = ["build_fault_simulation", "fault_controller_factory", "DivergenceGuard",
           "run_fault"]


def _settled(exp: dict, qf, joint0: int, min_duration: float) -> JointSettled:
    # A-EXP-3: the passive joint "has reached the set point"
    return JointSettled(joint=joint0, target=float(qf[joint0]),
                        pos_tol=math.radians(exp["settle_tol_deg"]),
                        vel_tol=math.radians(exp["settle_tol_deg_s"]), min_duration=min_duration)


def _replan(qf, durations, phase: str) -> Replan:
    """A new quintic for ``phase``: its q_c get ``durations`` in order, the other joint is
    held (and takes the first duration), as the paper's (T, T, T') for APA."""
    part = GENERAL_PARTITIONS[phase]
    dur = [float(durations[0])] * 3
    for k, j in enumerate(part.controlled):
        dur[j] = float(durations[k])
    hold = tuple(j for j in range(3) if j not in part.controlled)
    return Replan(target=qf, durations=tuple(dur), hold=hold)


def _fault_phases(joint: int, scenario: str, exp: dict, q0, qf, ctrl) -> list[Phase]:
    unl, lck = FAULT_PHASES[joint]
    j0 = joint - 1
    t_fault = float(exp["fault_time_s"])
    ref = FixedReference(Quintic(q0, qf, exp["durations_s"]))
    aaa = Phase(AAA, ctrl(AAA), reference=ref, until=AtTime(t_fault))
    rest = max(0.0, ref.trajectory.end_time - t_fault)
    if scenario == "markov":  # the Markov chain keeps the reference (Section VII-C)
        return [aaa, Phase(unl, ctrl(unl), reference=ref, until=_settled(exp, qf, j0, rest)),
                Phase(lck, ctrl(lck), reference=ref, locked=(j0,))]
    T1, T2 = exp["phase1_durations_s"], exp["phase2_durations_s"]
    locked = Phase(lck, ctrl(lck), reference=_replan(qf, T2, lck), locked=(j0,))
    if scenario == "no_brakes":  # A-EXP-4: the unlocked controller takes the running reference
        return [aaa, Phase(unl, ctrl(unl), reference=ref, until=_settled(exp, qf, j0, rest)),
                locked]
    brake = Phase(BRAKE_PHASE, None, locked=(0, 1, 2), until=AfterDuration(exp["brake_time_s"]))
    return [aaa, brake, Phase(unl, ctrl(unl), reference=_replan(qf, T1, unl),
                              until=_settled(exp, qf, j0, max(T1))), locked]


def build_fault_simulation(joint: int, scenario: str, cfg: dict, ctrl, arm: ArmParameters,
                           guard=None) -> Simulation:
    """The run of ``scenario`` (:data:`~replicate.studies.general_faults.names.GENERAL_SCENARIOS`)
    with a fault of ``joint``; ``cfg`` holds ``experiments`` (the scenario's base experiment,
    :data:`~replicate.studies.general_faults.names.SCENARIO_BASE`), ``simulation``, ``plant``,
    ``brakes``; ``ctrl(phase)`` gives each phase's controller (wrapped by ``guard``)."""
    if scenario not in SCENARIO_BASE or joint not in FAULT_PHASES:
        raise ValueError(f"joint {joint!r}, scenario {scenario!r}: expected a joint of "
                         f"{list(FAULT_PHASES)} and a scenario of {list(SCENARIO_BASE)}")
    exp = cfg["experiments"][SCENARIO_BASE[scenario]]
    sim_cfg, b = cfg["simulation"], cfg["brakes"]
    Ts = float(exp.get("Ts", sim_cfg["Ts"]))
    h = sim_cfg["Ts"] / sim_cfg["substeps"]
    q0, qf = np.radians(exp["q0_deg"]), np.radians(exp["qf_deg"])
    make = ctrl if guard is None else (lambda ph: guard.wrap(ctrl(ph)))
    phases = _fault_phases(joint, scenario, exp, q0, qf, make)
    return Simulation(
        phases=phases, configuration=AAA, faults=(Fault(joint=joint - 1,
                                                        time=float(exp["fault_time_s"])),),
        t_end=float(exp["t_end_s"]), Ts=Ts, q0=tuple(q0), substeps=max(1, round(Ts / h)),
        brakes=Brakes(stiffness=b["stiffness_Nm_per_rad"], damping_ratio=b["damping_ratio"],
                      lag=b["lag_s"]),
        plant=plant_parameters(cfg["plant"], arm))


class DivergenceGuard:
    """Switches every wrapped controller off once an error or a speed exceeds its bound."""

    def __init__(self, max_error_deg: float, max_speed_deg_s: float) -> None:
        self.max_error, self.max_speed = math.radians(max_error_deg), math.radians(
            max_speed_deg_s)
        self.diverged_at: float | None = None

    def wrap(self, controller):
        if controller is None:
            return None
        guard = self

        class _Guarded:
            def __call__(self, t, q, dq, ref):
                if guard.diverged_at is None and (
                        np.max(np.abs(np.asarray(q) - ref.qd)) > guard.max_error
                        or np.max(np.abs(dq)) > guard.max_speed):
                    guard.diverged_at = float(t)
                if guard.diverged_at is not None:
                    return np.zeros(3)
                return controller(t, q, dq, ref)

            def info(self):
                inner = getattr(controller, "info", None)
                return inner() if callable(inner) else {}

        return _Guarded()


def fault_controller_factory(controller: str, gains: dict[str, str], arm: ArmParameters):
    """``phase -> controller`` from gains files: a phase's own file (``{phase: path}``), or
    for ``markovian`` one file (key ``markov``) of the 24-mode design (the paper's
    controller) or of the 56-mode design (the design's phases are its ``phase_order``).
    Each file is read as a :class:`~replicate.core.io.Gains`; every controller module
    takes the phases of :data:`~replicate.arm.partition.GENERAL_PARTITIONS`."""
    from replicate.core.io import load_gains

    mod = importlib.import_module(CONTROLLER_MODULES[controller])
    if controller == CONTROLLERS[2]:
        design = load_gains(gains["markov"])
        return lambda ph: mod.controller_from_gains(design, ph, arm)

    def make(phase: str):
        if phase not in gains:
            raise ValueError(f"controller {controller!r}, phase {phase!r}: no gains file given")
        return mod.controller_from_gains(load_gains(gains[phase]), phase, arm)

    return make


def run_fault(joint: int, scenario: str, controller: str, cfg: dict, gains: dict[str, str],
              arm: ArmParameters, divergence: dict):
    """Simulate one run of the study; return ``(frame, metadata)``; ``divergence`` is
    ``general_faults.divergence`` (``max_error_deg``, ``max_speed_deg_s``)."""
    if (joint, scenario, controller) not in GENERAL_RUNS:
        raise ValueError(f"run {joint}/{scenario}/{controller}: not a run of the study")
    guard = DivergenceGuard(divergence["max_error_deg"], divergence["max_speed_deg_s"])
    sim = build_fault_simulation(joint, scenario, cfg,
                                 fault_controller_factory(controller, gains, arm), arm, guard)
    t0 = time.perf_counter()
    result = sim.run()
    meta = {"fault_joint": joint, "scenario": scenario, "experiment": SCENARIO_BASE[scenario],
            "controller": controller, "events": result.events, "Ts": sim.Ts,
            "substeps": sim.substeps, "simulate_time_s": time.perf_counter() - t0,
            "plant": cfg["plant"], "diverged_at_s": guard.diverged_at}
    return result.frame, meta
