"""The Markov-jump H-infinity design with a fault possible in any joint (issue 15).

The 24-mode model of Section VII-A (:mod:`replicate.controllers.markov`) generalised: the
AAA modes plus, for each faulty joint j, its unlocked and locked sets at the eight points
of Table III, 8 + 3 x 16 = 56 modes in the order of
:data:`replicate.arm.faults.GENERAL_PHASES` (mode = 8 * phase index + point). Each
mode is built exactly as in the 24-mode model (:func:`replicate.controllers.markov._mode`:
linearization, ZOH, preliminary PD, joint-indexed embedding), so the modes of AAA and of
the joint-2 fault are the paper's (``tests/studies/general_faults/test_general_faults.py``). The
transition matrix is (37) generalised (:mod:`replicate.arm.fault_transition`); the synthesis is
the same coupled-Riccati bisection (:func:`replicate.theory.mjls.synthesize`).

The preliminary PD gains of the four new phases are ``general_faults.markov.pd_gains``
(A-GF-3); the other settings are the default reading's (``markov``).

Examples
--------
>>> from replicate.config import load_config, default_markov_settings
>>> from replicate.arm import model
>>> from replicate.arm.fault_transition import general_transition
>>> c = load_config()
>>> cfg = general_params(default_markov_settings(c), c["general_faults"]["markov"])
>>> mm = build_general_model(cfg, general_transition(), model.load_parameters())
>>> mm.system.A.shape, int(mm.phase_index[-1]), int(mm.point[-1])
((56, 6, 6), 6, 8)
"""

from __future__ import annotations

import time

import numpy as np

from replicate.arm import model
from replicate.arm.fault_partition import GENERAL_PARTITIONS
from replicate.arm.faults import GENERAL_N_MODES, GENERAL_PHASES, NEW_FAULT_PHASES
from replicate.controllers import markov
from replicate.core.vocabulary import OPERATION_POINTS
from replicate.theory.mjls import MJLS
from replicate.theory.mjls import synthesize as mjls_synthesize
from replicate.theory.result import SynthesisResult

__all__ = ["general_params", "build_general_model", "synthesize_general",
           "GeneralMarkovController", "general_controller_from_gains"]

N_POINTS = OPERATION_POINTS


def general_params(markov_settings: dict, general_markov: dict) -> dict:
    """The settings of the general design: one reading's ``markov`` settings (resolved by
    the caller, e.g. :func:`replicate.studies.markov_readings.readings.resolve`; checked by
    :func:`markov.check_params`) with the PD gains of every phase, the new ones from
    ``general_markov["pd_gains"]`` (config ``general_faults.markov``).

    Raises
    ------
    ValueError
        Naming the key, the value and the rule (a PD gain of the wrong shape).
    """
    mk = markov.check_params(markov_settings)
    new = general_markov["pd_gains"]
    pd = dict(mk["pd_gains"])
    for ph in NEW_FAULT_PHASES:
        part = GENERAL_PARTITIONS[ph]
        shape = (len(part.active), part.n_controlled)
        entry = new.get(ph)
        if not isinstance(entry, dict):
            raise ValueError(f"general_faults.markov.pd_gains.{ph} = {entry!r}: needs KP, KD")
        pd[ph] = {k: markov._matrix(entry.get(k), f"general_faults.markov.pd_gains.{ph}.{k}",
                                    shape).tolist() for k in ("KP", "KD")}
    mk["pd_gains"] = pd
    return mk


def build_general_model(cfg: dict, P, params: model.ArmParameters) -> markov.MarkovModel:
    """Linearize, discretize and embed the 56 modes (``cfg``: :func:`general_params`)."""
    pts = markov.linearization_points(cfg["points_deg"])
    modes = [markov._mode(GENERAL_PARTITIONS[ph], pts[p], cfg["pd_gains"][ph], cfg, params)
             for ph in GENERAL_PHASES for p in range(N_POINTS)]
    A, B, K, C, D = (np.stack(m) for m in zip(*modes, strict=True))
    system = MJLS(A=A, B=B, W=cfg["disturbance_scale"] * B, C=C, D=D, P=P)
    n_ph = len(GENERAL_PHASES)
    return markov.MarkovModel(system=system, K=K, q_lin=np.tile(pts, (n_ph, 1)),
                              phase_index=np.repeat(np.arange(n_ph), N_POINTS),
                              point=np.tile(np.arange(1, N_POINTS + 1), n_ph),
                              Ts=cfg["Ts"], settings=cfg)


def synthesize_general(cfg: dict, P, arm: model.ArmParameters, *, transition_source: str = "",
                       arm_source: str = "") -> SynthesisResult:
    """The 56-mode design: coupled Riccati equations with the gamma bisection.

    The gains and metadata have the form of the 24-mode file (k = mode - 1); the metadata
    name the 56-mode phase order.

    Raises
    ------
    SynthesisError
        If ``gamma_max`` is infeasible.
    """
    t0 = time.perf_counter()
    mm = build_general_model(cfg, P, arm)
    t_model = time.perf_counter() - t0
    res = mjls_synthesize(mm.system, gamma_tol=cfg["gamma_bisection_tol"],
                          gamma_max=cfg["gamma_max"], riccati_tol=cfg["riccati_tol"],
                          max_iter=cfg["riccati_max_iter"])
    res.info.setup_time_s = t_model
    gains, meta = markov._gains_and_metadata(mm, res, arm, transition_source, arm_source)
    meta.update({
        "paper": "Siqueira & Terra 2004, Section VII, generalised to a fault in any joint "
                 "(issue 15)",
        "phase_order": list(GENERAL_PHASES),
        "configuration_index": {str(i): ph for i, ph in enumerate(GENERAL_PHASES)},
        "partitions": {ph: GENERAL_PARTITIONS[ph].label for ph in GENERAL_PHASES},
        "k_index": f"k = mode - 1 (mode = {N_POINTS} * phase index + point; phases "
                   f"{', '.join(GENERAL_PHASES)})",
        "n_modes": GENERAL_N_MODES,
    })
    return SynthesisResult("markovian", "general", res.gamma, gains, res.info, meta,
                           design=(mm, res))


class GeneralMarkovController(markov.MarkovController):
    """Sampled controller ``tau = (F_mode - K_mode) x`` of one phase of the 56-mode design.

    As :class:`replicate.controllers.markov.MarkovController`, with the mode ``8 * (index of
    phase in GENERAL_PHASES) + point``.
    """

    PHASES = GENERAL_PHASES


def general_controller_from_gains(path, phase: str, arm=None) -> GeneralMarkovController:
    """The phase's controller from ``results/gains/markov/uarm2_general.parquet``."""
    from replicate.core.io import read_gains

    mats, meta = read_gains(path)
    if meta.get("n_modes") != GENERAL_N_MODES:
        raise ValueError(f"{path}: not a {GENERAL_N_MODES}-mode design (n_modes = "
                         f"{meta.get('n_modes')!r})")
    return GeneralMarkovController(mats["F"], mats["K"], phase,
                                   boundary_deg=float(meta["area_boundary_deg"]))


def general_mode_symmetry() -> list[int]:
    """The q1 symmetry of the 56 modes (0-based): points ``p`` and ``p xor 1`` swapped in
    every phase, as :func:`replicate.controllers.markov.mode_symmetry` for 24 modes.

    >>> general_mode_symmetry()[:4], general_mode_symmetry()[54:]
    ([1, 0, 3, 2], [55, 54])
    """
    return [N_POINTS * (k // N_POINTS) + ((k % N_POINTS) ^ 1) for k in range(GENERAL_N_MODES)]


def lmi_check(system: MJLS, gamma: float, gamma_lower: float, *, lumped: bool) -> dict:
    """The independent check of the 56-mode design: the LMI synthesis optimum
    (:func:`replicate.theory.mjls_lmi.lmi_synthesis`, interior point, no Riccati), on
    the exact lumped 28-mode reduction by :func:`general_mode_symmetry` when ``lumped``.
    ``bracketed`` says whether it lies in the Riccati bisection's final bracket
    ``[gamma_lower, gamma]`` (relative slack 1e-6).

    Raises
    ------
    SynthesisError
        If the LMI problem is not solved (its status in the message).
    """
    from replicate.core.errors import SynthesisError
    from replicate.theory.mjls_lmi import lmi_synthesis

    t0 = time.perf_counter()
    sym = [general_mode_symmetry()] if lumped else []
    lmi = lmi_synthesis(system, symmetries=sym)
    if not lmi["feasible"]:
        raise SynthesisError(f"LMI check of the 56-mode design: status {lmi['status']!r}")
    g = float(lmi["gamma"])
    return {"gamma_lmi": g, "lmi_status": lmi["status"], "lmi_modes_solved": lmi["modes_solved"],
            "lmi_time_s": time.perf_counter() - t0, "lumped": bool(lumped),
            "gamma_riccati": float(gamma), "gamma_lower": float(gamma_lower),
            "bracketed": bool(gamma_lower * (1 - 1e-6) <= g <= gamma * (1 + 1e-6))}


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


def joint_submodel(system: MJLS, joint: int) -> MJLS:
    """The 24-mode model of a fault of ``joint`` alone: the AAA modes and that joint's two
    sets of ``system`` (56 modes) with the paper's matrix (37)
    (:func:`replicate.theory.transition.transition_from_blocks`). For joint 2 it is the paper's
    24-mode model (``tests/studies/general_faults/test_general_faults.py``).

    >>> from replicate.theory.mjls import MJLS
    >>> import numpy as np
    >>> z = np.zeros((56, 1, 1))
    >>> s = MJLS(A=z, B=z, W=z, C=z, D=z, P=np.eye(56))
    >>> joint_submodel(s, 3).N
    24
    """
    from replicate.arm.fault_transition import fault_blocks
    from replicate.theory.transition import transition_from_blocks

    u, lk = fault_blocks(joint)
    sub = np.r_[np.arange(N_POINTS), np.arange(u.start, u.stop), np.arange(lk.start, lk.stop)]
    return MJLS(A=system.A[sub], B=system.B[sub], W=system.W[sub], C=system.C[sub],
                D=system.D[sub], P=transition_from_blocks(n_points=N_POINTS))
