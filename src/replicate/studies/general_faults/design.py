"""The 56-mode Markov-jump design of the general-fault study (issue 15): its settings, the
per-joint submodels and the synthesis times.

The design itself is :func:`replicate.controllers.markov.synthesize` with
``faulty_joints = (1, 2, 3)`` (the same code path as the paper's 24 modes, joint 2 alone):
the AAA modes plus, for each faulty joint j, its unlocked and locked sets at the eight
points of Table III, 8 + 3 x 16 = 56 modes in the order of
:data:`replicate.arm.faults.GENERAL_PHASES`, with the transition matrix of
:func:`replicate.arm.fault_transition.general_transition`. This module adds what only the
study needs:

* :func:`general_params`: the preliminary PD gains of the four new phases
  (``general_faults.markov.pd_gains``, A-GF-3) beside the default reading's settings;
* :func:`joint_submodel`: the 24-mode model of one faulty joint cut from the 56 modes (for
  joint 2 the paper's model, ``tests/studies/general_faults/test_general_faults.py``);
* :func:`synthesis_times`: the coupled-Riccati synthesis of several models, timed in one
  process so that the times compare.

Examples
--------
>>> from replicate.config import load_config, default_markov_settings
>>> from replicate.arm import model
>>> from replicate.arm.fault_transition import general_transition
>>> from replicate.controllers import markov
>>> c = load_config()
>>> cfg = general_params(default_markov_settings(c), c["general_faults"]["markov"])
>>> mm = markov.build_markov_model(cfg, general_transition(), model.load_parameters(),
...                                FAULT_JOINTS)
>>> mm.system.A.shape, int(mm.phase_index[-1]), int(mm.point[-1])
((56, 6, 6), 6, 8)
"""

from __future__ import annotations

import time

import numpy as np

from replicate.arm.fault_transition import fault_transition
from replicate.arm.faults import FAULT_JOINTS, GENERAL_PHASES, NEW_FAULT_PHASES, markov_phases
from replicate.controllers import markov
from replicate.core.vocabulary import OPERATION_POINTS
from replicate.theory.mjls import MJLS
from replicate.theory.mjls import synthesize as mjls_synthesize

__all__ = ["FAULT_JOINTS", "general_params", "joint_submodel", "synthesis_times"]

PD_KEY = "general_faults.markov.pd_gains"


def general_params(markov_settings: dict, general_markov: dict) -> dict:
    """The settings of the general design: one reading's ``markov`` settings (resolved by
    the caller, e.g. :func:`replicate.studies.markov_readings.readings.resolve`; checked by
    :func:`replicate.controllers.markov.check_params`) with the PD gains of every phase, the
    new ones from ``general_markov["pd_gains"]`` (config ``general_faults.markov``).

    Raises
    ------
    ValueError
        Naming the key, the value and the rule (a PD gain of the wrong shape).
    """
    mk = markov.check_params(markov_settings)
    mk["pd_gains"] = {**mk["pd_gains"], **markov.check_pd_gains(
        general_markov["pd_gains"], NEW_FAULT_PHASES, PD_KEY)}
    return mk


def joint_submodel(system: MJLS, joint: int) -> MJLS:
    """The 24-mode model of a fault of ``joint`` alone: the AAA modes and that joint's two
    sets of ``system`` (56 modes) with that joint's transition matrix
    (:func:`replicate.arm.fault_transition.fault_transition` of ``(joint,)``: the paper's
    matrix (37) for each joint). For joint 2 it is the paper's 24-mode model
    (``tests/studies/general_faults/test_general_faults.py``).

    >>> z = np.zeros((56, 1, 1))
    >>> s = MJLS(A=z, B=z, W=z, C=z, D=z, P=np.eye(56))
    >>> joint_submodel(s, 3).N
    24
    """
    n = OPERATION_POINTS
    sub = np.concatenate([np.arange(n) + n * GENERAL_PHASES.index(ph)
                          for ph in markov_phases((joint,))])
    return MJLS(A=system.A[sub], B=system.B[sub], W=system.W[sub], C=system.C[sub],
                D=system.D[sub], P=fault_transition((joint,)))


def synthesis_times(systems: dict, cfg: dict) -> dict:
    """``{name: {gamma, time_s, bisection_steps, iterations}}``: the coupled-Riccati
    synthesis of each MJLS of ``systems`` run again here, one after the other in one
    process, so that their times compare (``cfg``: the bisection settings)."""
    out = {}
    for name, sys in systems.items():
        t0 = time.perf_counter()
        res = mjls_synthesize(sys, gamma_tol=cfg["gamma_bisection_tol"],
                              gamma_max=cfg["gamma_max"], riccati_tol=cfg["riccati_tol"],
                              max_iter=cfg["riccati_max_iter"])
        out[name] = {"modes": sys.N, "gamma": res.gamma, "time_s": time.perf_counter() - t0,
                     "bisection_steps": res.info.extra["bisection_steps"],
                     "iterations": res.info.iterations}
    return out
