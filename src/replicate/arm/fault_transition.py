"""The transition matrix of the general fault model: eq. (37) generalised to any joint.

The paper's matrix (37) has three 8x8 block rows, AAA -> (AAA, APA_u, APA_l), APA_u ->
(APA_u, APA_l), APA_l -> (APA_u, APA_l). With a fault possible in each joint j the AAA row
gets one fault block ``P_f,j = f_j I`` per joint, towards that joint's unlocked set; after a
fault the chain stays in the faulty joint's two sets (the fault is never repaired and a
second fault is not modelled), with the paper's post-fault blocks. Mode order:
:data:`replicate.arm.faults.GENERAL_PHASES`.

Defaults (A-GF-2): the paper's (toolbox) blocks, and the fault probability of the 24-mode
model, 0.10 per sample, shared equally by the three joints (``f_j = 0.1 / 3``), so that the
chance of leaving normal operation is the paper's. Stored in
``data/markov_transition_general.csv``
(``tests/studies/general_faults/test_general_faults.py`` rebuilds it).

Examples
--------
>>> P = general_transition()
>>> P.shape, bool(np.allclose(P.sum(axis=1), 1.0)), round(float(P[0, 8]), 6)
((56, 56), True, 0.033333)
"""

from __future__ import annotations

import numpy as np

from replicate.arm.faults import FAULT_JOINTS, FAULT_PHASES, GENERAL_PHASES
from replicate.core.vocabulary import OPERATION_POINTS
from replicate.theory.transition import check_transition

__all__ = ["DEFAULT_FAULT_PROBABILITIES", "general_transition", "fault_blocks"]

DEFAULT_FAULT_PROBABILITIES = tuple(0.10 / len(FAULT_JOINTS) for _ in FAULT_JOINTS)
"""``f_j`` of each joint's fault block (A-GF-2): the paper's 0.10 shared equally."""


def _set(phase: str) -> slice:
    k = GENERAL_PHASES.index(phase) * OPERATION_POINTS
    return slice(k, k + OPERATION_POINTS)


def fault_blocks(joint: int) -> tuple[slice, slice]:
    """Row/column slices of the unlocked and locked sets of ``joint`` (0-based modes).

    >>> fault_blocks(2)
    (slice(24, 32, None), slice(32, 40, None))
    """
    unlocked, locked = FAULT_PHASES[joint]
    return _set(unlocked), _set(locked)


def general_transition(
    fault_probabilities=DEFAULT_FAULT_PROBABILITIES,
    aaa_diag: float = 0.27,
    aaa_off: float = 0.09,
    apa_diag: float = 0.24,
    apa_off: float = 0.08,
    switch: float = 0.20,
) -> np.ndarray:
    """The 56x56 matrix: (37) with one fault block per joint (see the module docstring).

    ``fault_probabilities`` are ``f_1, f_2, f_3``; ``aaa_diag + 7 aaa_off + sum f_j`` must be 1
    and ``apa_diag + 7 apa_off + switch`` too (checked: every row sums to 1).

    Raises
    ------
    replicate.core.errors.ConfigError
        If a row is not a probability distribution (key ``markov.transition_general``).
    """
    f = [float(v) for v in fault_probabilities]
    if len(f) != len(FAULT_JOINTS):
        raise ValueError(f"fault_probabilities = {f}: one per joint {FAULT_JOINTS}")
    n = OPERATION_POINTS
    eye, full = np.eye(n), np.ones((n, n))
    P = np.zeros((len(GENERAL_PHASES) * n, len(GENERAL_PHASES) * n))
    aaa = _set(GENERAL_PHASES[0])
    P[aaa, aaa] = aaa_off * (full - eye) + aaa_diag * eye
    post = apa_off * (full - eye) + apa_diag * eye
    for joint, fj in zip(FAULT_JOINTS, f, strict=True):
        u, lk = fault_blocks(joint)
        P[aaa, u] = fj * eye  # P_f,j: the fault keeps the linearization point
        P[u, u] = post
        P[lk, lk] = post
        P[u, lk] = switch * eye  # P_s: unlocked <-> locked at the same point
        P[lk, u] = switch * eye
    return check_transition(P, key="markov.transition_general")
