"""Free-joint faults of the arm in any joint: the phases and the Markov modes they add.

The paper's conclusion says the Markovian model "can be easily extended to the general case
where a fault can occur in any joint". This module names the arm's side of that extension
once, from the names of :mod:`replicate.core.vocabulary` (standard library only, like it;
the Snakefile imports it at DAG-build time); the study's scenarios and files are in
:mod:`replicate.studies.general_faults.names`:

* the faulty joints 1-3 and, for each, its configuration (``P`` at the joint) and its two
  phases, unlocked (``<conf>_u``) and locked (``<conf>_l``); joint 2 gives the paper's
  ``APA_u`` and ``APA_l``;
* the phases of a Markov model of faults in some joints (:func:`markov_phases`): AAA, then
  the unlocked and locked phase of each faulty joint; the paper's 24 modes, eq. (37), are
  joint 2 alone (:data:`PAPER_FAULT_JOINTS`), the 56 modes of the general model joints 1-3
  (:data:`GENERAL_PHASES`); mode = 8 * phase index + point (:func:`markov_mode`).

Examples
--------
>>> FAULT_PHASES[1], FAULT_PHASES[2] == (APA_U, APA_L)
(('PAA_u', 'PAA_l'), True)
>>> len(GENERAL_PHASES), GENERAL_N_MODES
(7, 56)
>>> markov_phases(PAPER_FAULT_JOINTS)
('AAA', 'APA_u', 'APA_l')
"""

from __future__ import annotations

from replicate.core.vocabulary import (
    AAA,
    APA_L,
    APA_U,
    BRAKE_PHASE,
    CONFIGURATIONS,
    OPERATION_POINTS,
    PHASE_PARTITIONS,
)

__all__ = [
    "FAULT_JOINTS",
    "PAPER_FAULT_JOINTS",
    "markov_phases",
    "markov_mode",
    "fault_configuration",
    "FAULT_PHASES",
    "FAULT_PHASE_PARTITIONS",
    "NEW_FAULT_PHASES",
    "GENERAL_PHASES",
    "GENERAL_N_MODES",
    "general_mode",
    "APA_U",
    "APA_L",
    "BRAKE_PHASE",
]

FAULT_JOINTS = (1, 2, 3)
"""The joints that can fail (1-based, as in the paper)."""

PAPER_FAULT_JOINTS = (2,)
"""The faulty joint of the paper's Markov model (Section VII: 24 modes, eq. (37))."""


def fault_configuration(joint: int) -> str:
    """The configuration after a free-joint fault of ``joint``: ``P`` there, ``A`` elsewhere.

    >>> [fault_configuration(j) for j in FAULT_JOINTS]
    ['PAA', 'APA', 'AAP']
    """
    if joint not in FAULT_JOINTS:
        raise ValueError(f"fault joint = {joint!r}: expected one of {list(FAULT_JOINTS)}")
    conf = "".join("P" if j == joint else "A" for j in FAULT_JOINTS)
    assert conf in CONFIGURATIONS
    return conf


FAULT_PHASES = {j: (f"{fault_configuration(j)}_u", f"{fault_configuration(j)}_l")
                for j in FAULT_JOINTS}
"""Faulty joint -> (unlocked phase, locked phase): the passive joint free, then locked."""
assert FAULT_PHASES[2] == (APA_U, APA_L)  # joint 2 is the paper's case


def _unlocked_spec(joint: int) -> tuple:
    """Section III, possibility 2 (possibility 1 needs n_p >= n_a): q_c holds the passive
    joint and one active joint; the other active joint r drives the passive one through
    ``M_ur``. ``r`` is the active joint with the largest smallest ``|M_{joint,r}|`` over the
    Table III points (A-GF-1; ``tests/studies/general_faults/test_general_faults.py`` recomputes
    it): joint 1 for faults of joints 2 and 3 (the paper's APA_u), joint 2 for a fault of
    joint 1."""
    r = 2 if joint == 1 else 1
    return (fault_configuration(joint), tuple(j for j in FAULT_JOINTS if j != r), ())


FAULT_PHASE_PARTITIONS = {
    **{FAULT_PHASES[j][0]: _unlocked_spec(j) for j in FAULT_JOINTS},
    **{FAULT_PHASES[j][1]: (fault_configuration(j), tuple(i for i in FAULT_JOINTS if i != j),
                            (j,)) for j in FAULT_JOINTS},
}
"""Fault phase -> (configuration, q_c, locked joints), 1-based, the form of
:data:`replicate.core.vocabulary.PHASE_PARTITIONS`. The locked phase controls the two active
joints with the passive one held by its brake (possibility 3)."""
assert all(FAULT_PHASE_PARTITIONS[p] == PHASE_PARTITIONS[p] for p in FAULT_PHASES[2])

NEW_FAULT_PHASES = tuple(p for j in FAULT_JOINTS for p in FAULT_PHASES[j]
                         if p not in PHASE_PARTITIONS)
"""The phases that the paper does not design (faults of joints 1 and 3)."""

def markov_phases(faulty_joints=FAULT_JOINTS) -> tuple[str, ...]:
    """The phases of the Markov model of faults in ``faulty_joints``, in mode order: AAA,
    then the unlocked and locked phase of each faulty joint (in the order given).

    >>> markov_phases((1, 3))
    ('AAA', 'PAA_u', 'PAA_l', 'AAP_u', 'AAP_l')
    """
    joints = tuple(faulty_joints)
    if not joints or len(set(joints)) != len(joints) or any(
            j not in FAULT_JOINTS for j in joints):
        raise ValueError(f"faulty joints = {list(joints)!r}: expected distinct joints of "
                         f"{list(FAULT_JOINTS)}")
    return (AAA, *(p for j in joints for p in FAULT_PHASES[j]))


GENERAL_PHASES = markov_phases(FAULT_JOINTS)
"""The phases of the general Markov model in mode order: AAA, then joint 1, 2, 3."""
assert markov_phases(PAPER_FAULT_JOINTS) == (AAA, APA_U, APA_L)  # the paper's 24 modes

GENERAL_N_MODES = len(GENERAL_PHASES) * OPERATION_POINTS
"""8 + 3 x 16 = 56 modes."""


def markov_mode(phase: str, point: int, phases=GENERAL_PHASES) -> int:
    """Mode (1-based) of a phase and a Table III point (1..8) in the Markov model of the
    phases ``phases`` (:func:`markov_phases`): ``8 * phases.index(phase) + point``.

    >>> markov_mode(APA_U, 6, markov_phases(PAPER_FAULT_JOINTS)), markov_mode(APA_U, 6)
    (14, 30)
    """
    if phase not in phases:
        raise ValueError(f"phase = {phase!r}: expected one of {', '.join(phases)}")
    if not 1 <= int(point) <= OPERATION_POINTS:
        raise ValueError(f"point = {point!r}: operation points are 1..{OPERATION_POINTS}")
    return tuple(phases).index(phase) * OPERATION_POINTS + int(point)


def general_mode(phase: str, point: int) -> int:
    """Mode (1..56) of a phase and a Table III point (1..8) in the general model.

    >>> general_mode(APA_U, 1), general_mode("AAP_l", 8)
    (25, 56)
    """
    return markov_mode(phase, point, GENERAL_PHASES)
