"""The transition matrix of the arm's fault chain: eq. (37) and its generalisation.

One builder, :func:`fault_transition`, for the Markov chain of faults in some joints (modes in
the order of :func:`replicate.arm.faults.markov_phases`). The AAA block row has the block
``P_AAA`` on AAA and one fault block ``P_f,j = f_j I`` per faulty joint j, towards that
joint's unlocked set; after a fault the chain stays in the faulty joint's two sets (the
fault is never repaired and a second fault is not modelled), with the paper's post-fault
blocks ``P_APA`` and ``P_s = switch I``.

* Joint 2 alone (:data:`~replicate.arm.faults.PAPER_FAULT_JOINTS`) is the paper's 24x24
  matrix of the block form (37) (:func:`transition_from_blocks`): three 8x8 block rows,
  AAA -> (AAA, APA_u, APA_l), APA_u -> (APA_u, APA_l), APA_l -> (APA_u, APA_l). Defaults:
  the values of the authors' CERob toolbox (replication notes, section 3).
* Joints 1-3 give the 56x56 matrix of the general model (:func:`general_transition`).
  Defaults (A-GF-2): the paper's (toolbox) blocks, and the fault probability of the 24-mode
  model, 0.10 per sample, shared equally by the faulty joints (``f_j = 0.1 / 3``), so that
  the chance of leaving normal operation is the paper's. Stored in
  ``data/markov_transition_general.csv``
  (``tests/studies/general_faults/test_general_faults.py`` rebuilds it).

The check, reading and writing of a stochastic matrix is robot-agnostic:
:mod:`replicate.theory.transition`.

Examples
--------
>>> P = general_transition()
>>> P.shape, bool(np.allclose(P.sum(axis=1), 1.0)), round(float(P[0, 8]), 6)
((56, 56), True, 0.033333)
>>> Q = transition_from_blocks()
>>> Q.shape, float(Q[0, 8]), float(Q[8, 16])
((24, 24), 0.1, 0.2)
"""

from __future__ import annotations

import numpy as np

from replicate.arm.faults import FAULT_JOINTS, FAULT_PHASES, PAPER_FAULT_JOINTS, markov_phases
from replicate.core.vocabulary import OPERATION_POINTS
from replicate.theory.transition import check_transition

__all__ = ["FAULT_PROBABILITY", "DEFAULT_FAULT_PROBABILITIES", "fault_transition",
           "transition_from_blocks", "general_transition", "fault_blocks"]

FAULT_PROBABILITY = 0.10
"""The paper's (toolbox) probability of a fault per sample, ``P_f = 0.10 I`` of (37)."""

DEFAULT_FAULT_PROBABILITIES = tuple(FAULT_PROBABILITY / len(FAULT_JOINTS) for _ in FAULT_JOINTS)
"""``f_j`` of each joint's fault block in the general model (A-GF-2): 0.10 shared equally."""


def _set(phases, phase: str, n_points: int) -> slice:
    k = phases.index(phase) * n_points
    return slice(k, k + n_points)


def fault_blocks(joint: int, faulty_joints=FAULT_JOINTS,
                 n_points: int = OPERATION_POINTS) -> tuple[slice, slice]:
    """Row/column slices of the unlocked and locked sets of ``joint`` (0-based modes) in
    the model of ``faulty_joints`` (default: the general model).

    >>> fault_blocks(2), fault_blocks(2, (2,))
    ((slice(24, 32, None), slice(32, 40, None)), (slice(8, 16, None), slice(16, 24, None)))
    """
    phases = markov_phases(faulty_joints)
    unlocked, locked = FAULT_PHASES[joint]
    return _set(phases, unlocked, n_points), _set(phases, locked, n_points)


def fault_transition(
    faulty_joints=FAULT_JOINTS,
    fault_probabilities=None,
    aaa_diag: float = 0.27,
    aaa_off: float = 0.09,
    apa_diag: float = 0.24,
    apa_off: float = 0.08,
    switch: float = 0.20,
    n_points: int = OPERATION_POINTS,
    key: str = "markov.transition",
) -> np.ndarray:
    """The transition matrix of the chain of faults in ``faulty_joints`` (module docstring).

    ``fault_probabilities`` are the ``f_j`` of the faulty joints, in their order (default:
    :data:`FAULT_PROBABILITY` shared equally); ``aaa_diag + (n_points - 1) aaa_off + sum f_j``
    must be 1 and ``apa_diag + (n_points - 1) apa_off + switch`` too. ``P_AAA`` has
    ``aaa_diag`` on its diagonal and ``aaa_off`` elsewhere, ``P_APA`` (every post-fault set)
    ``apa_diag``/``apa_off``, and ``P_0 = 0``.

    Raises
    ------
    replicate.core.errors.ConfigError
        If a row is not a probability distribution (named ``key``).
    """
    phases = markov_phases(faulty_joints)
    joints = tuple(faulty_joints)
    if fault_probabilities is None:
        fault_probabilities = [FAULT_PROBABILITY / len(joints)] * len(joints)
    f = [float(v) for v in fault_probabilities]
    if len(f) != len(joints):
        raise ValueError(f"fault_probabilities = {f}: one per faulty joint {list(joints)}")
    n = int(n_points)
    eye, full = np.eye(n), np.ones((n, n))
    P = np.zeros((len(phases) * n, len(phases) * n))
    aaa = _set(phases, phases[0], n)
    P[aaa, aaa] = aaa_off * (full - eye) + aaa_diag * eye  # P_AAA
    post = apa_off * (full - eye) + apa_diag * eye  # P_APAu = P_APAl
    for joint, fj in zip(joints, f, strict=True):
        u, lk = fault_blocks(joint, joints, n)
        P[aaa, u] = fj * eye  # P_f,j: the fault keeps the linearization point
        P[u, u] = post
        P[lk, lk] = post
        P[u, lk] = switch * eye  # P_s: unlocked <-> locked at the same point
        P[lk, u] = switch * eye
    return check_transition(P, key=key)


def transition_from_blocks(
    aaa_diag: float = 0.27,
    aaa_off: float = 0.09,
    fault: float = FAULT_PROBABILITY,
    apa_diag: float = 0.24,
    apa_off: float = 0.08,
    switch: float = 0.20,
    n_points: int = OPERATION_POINTS,
) -> np.ndarray:
    """The paper's 24x24 matrix of the block form (37) from its block values:
    :func:`fault_transition` of joint 2 with ``P_f = fault I``."""
    return fault_transition(PAPER_FAULT_JOINTS, (fault,), aaa_diag, aaa_off, apa_diag,
                            apa_off, switch, n_points)


def general_transition(fault_probabilities=DEFAULT_FAULT_PROBABILITIES, aaa_diag: float = 0.27,
                       aaa_off: float = 0.09, apa_diag: float = 0.24, apa_off: float = 0.08,
                       switch: float = 0.20) -> np.ndarray:
    """The 56x56 matrix: :func:`fault_transition` of joints 1-3 (``f_1, f_2, f_3``), key
    ``markov.transition_general``."""
    return fault_transition(FAULT_JOINTS, fault_probabilities, aaa_diag, aaa_off, apa_diag,
                            apa_off, switch, key="markov.transition_general")
