"""The fault experiments of Sections VI-C and VII-C with the fault in any joint (issue 15).

:func:`build_fault_simulation` is :func:`replicate.paper.experiments.build_simulation` of the
experiments ``fault_no_brakes``, ``fault_brakes`` and ``markov_fault`` with the faulty
joint as its parameter (one scenario builder, :func:`replicate.paper.experiments.fault_phases`):
AAA until the fault, then (VI-C with brakes: all joints locked for ``t_f``) the faulty
joint's unlocked phase until that joint has reached its set point, then its locked phase.
For joint 2 it builds the paper's runs (``tests/studies/general_faults/test_general_faults.py``
compares the trajectories sample by sample).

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

import math
import time

import numpy as np

from replicate.arm.faults import FAULT_PHASES
from replicate.arm.model import ArmParameters
from replicate.paper.experiments import build_simulation, controller_factory, outcome_record
from replicate.simulation.batch import Divergence
from replicate.simulation.outcome import with_outcome_columns
from replicate.simulation.simulate import Simulation
from replicate.studies.general_faults.names import GENERAL_RUNS, SCENARIO_BASE

__all__ = ["build_fault_simulation", "DivergenceGuard",
           "run_fault"]


def build_fault_simulation(joint: int, scenario: str, cfg: dict, ctrl, arm: ArmParameters,
                           guard=None) -> Simulation:
    """The run of ``scenario`` (:data:`~replicate.studies.general_faults.names.GENERAL_SCENARIOS`)
    with a fault of ``joint``: :func:`replicate.paper.experiments.build_simulation` of the
    scenario's base experiment
    (:data:`~replicate.studies.general_faults.names.SCENARIO_BASE`) with ``fault_joint =
    joint``; ``cfg`` holds ``experiments``, ``simulation``, ``plant``, ``brakes``;
    ``ctrl(phase)`` gives each phase's controller (wrapped by ``guard``)."""
    if scenario not in SCENARIO_BASE or joint not in FAULT_PHASES:
        raise ValueError(f"joint {joint!r}, scenario {scenario!r}: expected a joint of "
                         f"{list(FAULT_PHASES)} and a scenario of {list(SCENARIO_BASE)}")
    make = ctrl if guard is None else (lambda ph: guard.wrap(ctrl(ph)))
    return build_simulation(SCENARIO_BASE[scenario], cfg, make, arm, fault_joint=joint)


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


def run_fault(joint: int, scenario: str, controller: str, cfg: dict, gains: dict[str, str],
              arm: ArmParameters, divergence: dict):
    """Simulate one run of the study; return ``(frame, metadata)``; ``divergence`` is
    ``general_faults.divergence`` (``max_error_deg``, ``max_speed_deg_s``)."""
    if (joint, scenario, controller) not in GENERAL_RUNS:
        raise ValueError(f"run {joint}/{scenario}/{controller}: not a run of the study")
    guard = DivergenceGuard(divergence["max_error_deg"], divergence["max_speed_deg_s"])
    sim = build_fault_simulation(joint, scenario, cfg,
                                 controller_factory(controller, gains, arm), arm, guard)
    t0 = time.perf_counter()
    result = sim.run()
    meta = {"fault_joint": joint, "scenario": scenario, "experiment": SCENARIO_BASE[scenario],
            "controller": controller, "events": result.events, "Ts": sim.Ts,
            "substeps": sim.substeps, "simulate_time_s": time.perf_counter() - t0,
            "plant": cfg["plant"], "diverged_at_s": guard.diverged_at}
    # the task outcome (A-LOCK-5) with the study's own limits (A-GF-6) and the box (A-LOCK-6)
    rob = cfg.get("robustness")
    box = rob["divergence"].get("max_uncontrolled_error_deg", math.inf) if rob else math.inf
    div = Divergence(guard.max_speed, guard.max_error, math.radians(box))
    meta.update(outcome_record(sim, result, cfg["experiments"][SCENARIO_BASE[scenario]], rob,
                               div))
    return with_outcome_columns(result.frame, meta), meta
