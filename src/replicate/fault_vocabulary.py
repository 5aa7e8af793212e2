"""Vocabulary of the general-fault study (issue 15): a free-joint fault in any joint.

The paper's conclusion says the Markovian model "can be easily extended to the general case
where a fault can occur in any joint". This module names that extension once, from the
names of :mod:`replicate.vocabulary` (standard library only, like it; the Snakefile imports
it at DAG-build time):

* the faulty joints 1-3 and, for each, its configuration (``P`` at the joint) and its two
  phases, unlocked (``<conf>_u``) and locked (``<conf>_l``); joint 2 gives the paper's
  ``APA_u`` and ``APA_l``;
* the 56 modes of the general Markov model: AAA (8), then the unlocked and locked sets of
  joint 1, 2 and 3 (16 each);
* the files of the study (gains, trajectories, matrix, section, figures), all outside the
  default run (the separate target ``general_faults``).

Examples
--------
>>> FAULT_PHASES[1], FAULT_PHASES[2] == (APA_U, APA_L)
(('PAA_u', 'PAA_l'), True)
>>> len(GENERAL_PHASES), GENERAL_N_MODES
(7, 56)
>>> general_trajectory_path(3, GENERAL_SCENARIOS[0], "game_theory")
'results/trajectories/fault_joint3_no_brakes/game_theory.parquet'
"""

from __future__ import annotations

from replicate.vocabulary import (
    AAA,
    APA_L,
    APA_U,
    BRAKE_PHASE,
    CONFIGURATIONS,
    CONTROLLERS,
    EXPERIMENTS,
    GAINS_FOLDERS,
    MARKOV_GAINS_STEM,
    MARKOV_READINGS_EXPERIMENT,
    OPERATION_POINTS,
    PHASE_GAINS,
    PHASE_PARTITIONS,
)

__all__ = [
    "FAULT_JOINTS",
    "fault_configuration",
    "FAULT_PHASES",
    "FAULT_PHASE_PARTITIONS",
    "NEW_FAULT_PHASES",
    "GENERAL_PHASES",
    "GENERAL_N_MODES",
    "general_mode",
    "GENERAL_SCENARIOS",
    "SCENARIO_CONTROLLERS",
    "SCENARIO_BASE",
    "NOT_DESIGNED",
    "designed",
    "GENERAL_CASES",
    "GENERAL_RUNS",
    "GENERAL_DIR",
    "GENERAL_MARKOV_GAINS",
    "GENERAL_MARKOV_LMI",
    "general_phase_gains_path",
    "general_trajectory_path",
    "general_run_gains",
    "general_figure_runs",
    "GENERAL_MATRIX",
    "GENERAL_SECTION",
    "general_figure",
    "general_outputs",
    "APA_U",
    "APA_L",
    "BRAKE_PHASE",
]

FAULT_JOINTS = (1, 2, 3)
"""The joints that can fail (1-based, as in the paper)."""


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
    Table III points (A-GF-1; ``tests/test_general_faults.py`` recomputes it): joint 1 for
    faults of joints 2 and 3 (the paper's APA_u), joint 2 for a fault of joint 1."""
    r = 2 if joint == 1 else 1
    return (fault_configuration(joint), tuple(j for j in FAULT_JOINTS if j != r), ())


FAULT_PHASE_PARTITIONS = {
    **{FAULT_PHASES[j][0]: _unlocked_spec(j) for j in FAULT_JOINTS},
    **{FAULT_PHASES[j][1]: (fault_configuration(j), tuple(i for i in FAULT_JOINTS if i != j),
                            (j,)) for j in FAULT_JOINTS},
}
"""Fault phase -> (configuration, q_c, locked joints), 1-based, the form of
:data:`replicate.vocabulary.PHASE_PARTITIONS`. The locked phase controls the two active
joints with the passive one held by its brake (possibility 3)."""
assert all(FAULT_PHASE_PARTITIONS[p] == PHASE_PARTITIONS[p] for p in FAULT_PHASES[2])

NEW_FAULT_PHASES = tuple(p for j in FAULT_JOINTS for p in FAULT_PHASES[j]
                         if p not in PHASE_PARTITIONS)
"""The phases that the paper does not design (faults of joints 1 and 3)."""

GENERAL_PHASES = (AAA, *(p for j in FAULT_JOINTS for p in FAULT_PHASES[j]))
"""The phases of the general Markov model in mode order: AAA, then joint 1, 2, 3."""

GENERAL_N_MODES = len(GENERAL_PHASES) * OPERATION_POINTS
"""8 + 3 x 16 = 56 modes."""


def general_mode(phase: str, point: int) -> int:
    """Mode (1..56) of a phase and a Table III point (1..8) in the general model.

    >>> general_mode(APA_U, 1), general_mode("AAP_l", 8)
    (25, 56)
    """
    if phase not in GENERAL_PHASES:
        raise ValueError(f"phase = {phase!r}: expected one of {', '.join(GENERAL_PHASES)}")
    if not 1 <= int(point) <= OPERATION_POINTS:
        raise ValueError(f"point = {point!r}: operation points are 1..{OPERATION_POINTS}")
    return GENERAL_PHASES.index(phase) * OPERATION_POINTS + int(point)


# --------------------------------------------------------------------------- scenarios
GENERAL_SCENARIOS = ("no_brakes", "brakes", "markov")
"""Per faulty joint: VI-C without and with brakes (fault at 2.5 s), VII-C (fault at 4 s)."""

_GT, _QL, _MK = CONTROLLERS
SCENARIO_CONTROLLERS = {"no_brakes": PHASE_GAINS, "brakes": PHASE_GAINS, "markov": (_MK,)}
"""Scenario -> controllers run in it (game theory and quasi-LPV in VI-C, Markov in VII-C)."""

SCENARIO_BASE = {**{s: f"fault_{s}" for s in GENERAL_SCENARIOS[:2]},
                 GENERAL_SCENARIOS[2]: MARKOV_READINGS_EXPERIMENT}
"""Scenario -> the paper's experiment whose configuration it takes (only the joint differs)."""
assert all(EXPERIMENTS[e].section in ("VI-C", "VII-C") for e in SCENARIO_BASE.values())

NOT_DESIGNED: dict[tuple[str, str], str] = {}
"""(controller, phase) -> why no design of that phase exists (flagged, not dropped). Empty:
game theory and quasi-LPV (A-GF-7) are designed for every new phase; a phase entered here
becomes a flagged row of the matrix and leaves the runs."""


def designed(controller: str, joint: int) -> bool:
    """Whether ``controller`` has designs for both phases of a fault of ``joint`` (the
    Markovian design covers every joint)."""
    return all((controller, p) not in NOT_DESIGNED for p in FAULT_PHASES[joint])


GENERAL_CASES = tuple((j, s, c) for j in FAULT_JOINTS for s in GENERAL_SCENARIOS
                      for c in SCENARIO_CONTROLLERS[s])
"""Every (faulty joint, scenario, controller) case of the matrix, run or not."""

GENERAL_RUNS = tuple(r for r in GENERAL_CASES if designed(r[2], r[0]))
"""The cases that are simulated (those with a design)."""

# --------------------------------------------------------------------------- files
GENERAL_DIR = "results/general_faults"
"""Folder of the study's tables, section and checks."""

GENERAL_MARKOV_GAINS = (f"results/gains/{GAINS_FOLDERS[_MK]}/{MARKOV_GAINS_STEM}"
                        "_general.parquet")
"""The 56-mode Markovian design (tidy gains, k = mode - 1)."""

GENERAL_MARKOV_LMI = f"{GENERAL_DIR}/markov_general_lmi.json"
"""Its independent LMI check and the synthesis times of the 24- and 56-mode models."""


def general_phase_gains_path(controller: str, phase: str) -> str:
    """Gains of a phase-wise design of a fault phase: the paper's file for joint 2's phases,
    ``results/gains/<folder>/<phase>.parquet`` for the new ones."""
    if controller not in PHASE_GAINS:
        raise ValueError(f"controller = {controller!r}: expected one of {PHASE_GAINS}")
    if phase not in (AAA, *FAULT_PHASE_PARTITIONS):
        raise ValueError(f"phase = {phase!r}: not a phase of the general-fault study")
    return f"results/gains/{GAINS_FOLDERS[controller]}/{phase}.parquet"


def general_trajectory_path(joint: int, scenario: str, controller: str) -> str:
    """``results/trajectories/fault_joint<j>_<scenario>/<controller>.parquet``."""
    if (joint, scenario, controller) not in GENERAL_RUNS:
        raise ValueError(f"run joint {joint!r} / {scenario!r} / {controller!r}: not a run of "
                         f"the general-fault study (joints {FAULT_JOINTS}, scenarios "
                         f"{GENERAL_SCENARIOS})")
    return f"results/trajectories/fault_joint{joint}_{scenario}/{controller}.parquet"


GENERAL_MATRIX = tuple(f"{GENERAL_DIR}/matrix.{ext}" for ext in ("csv", "md"))
"""The result matrix: faulty joint x controller x brakes; stable, errors, torque, energy."""

GENERAL_SECTION = f"{GENERAL_DIR}/section.md"
"""The report section (appended by ``optional_sections`` when present)."""


def general_figure(joint: int) -> list[str]:
    """``figures/general_faults/positions_joint<j>.{pdf,png}``."""
    if joint not in FAULT_JOINTS:
        raise ValueError(f"fault joint = {joint!r}: expected one of {list(FAULT_JOINTS)}")
    return [f"figures/general_faults/positions_joint{joint}.{ext}" for ext in ("pdf", "png")]


def general_run_gains(joint: int, scenario: str, controller: str) -> dict[str, str]:
    """``{key: gains file}`` of one run: AAA's and the fault phases' files of a phase-wise
    controller, ``{"markov": the 56-mode file}`` for the Markovian one."""
    general_trajectory_path(joint, scenario, controller)  # checks the run
    if controller not in PHASE_GAINS:
        return {"markov": GENERAL_MARKOV_GAINS}
    return {p: general_phase_gains_path(controller, p) for p in (AAA, *FAULT_PHASES[joint])}


def general_figure_runs(joint: int) -> dict[str, str]:
    """``{"<controller>/<scenario>": trajectory}`` of the runs drawn in joint ``joint``'s
    figure (every run of that fault)."""
    general_figure(joint)  # checks the joint
    return {f"{c}/{s}": general_trajectory_path(j, s, c) for j, s, c in GENERAL_RUNS
            if j == joint}


def general_outputs() -> list[str]:
    """Everything ``snakemake general_faults`` makes: the 56-mode design and its check, the
    game-theory and quasi-LPV designs of the new phases, every run, the matrix, section and
    figures."""
    designs = [general_phase_gains_path(c, p) for c in PHASE_GAINS for p in NEW_FAULT_PHASES
               if (c, p) not in NOT_DESIGNED]
    runs = [general_trajectory_path(*r) for r in GENERAL_RUNS]
    figs = [p for j in FAULT_JOINTS for p in general_figure(j)]
    return [GENERAL_MARKOV_GAINS, GENERAL_MARKOV_LMI, *designs, *runs, *GENERAL_MATRIX,
            GENERAL_SECTION, *figs]
