"""Names and files of the general-fault study (issue 15): scenarios, runs, outputs.

The arm's side (faulty joints, their phases, the 56 Markov modes) is
:mod:`replicate.arm.faults`; this module names the study's scenarios and every file it
makes, all outside the default run (the separate target ``general_faults``). Standard
library only: the Snakefile imports it at DAG-build time.

Examples
--------
>>> general_trajectory_path(3, GENERAL_SCENARIOS[0], "game_theory")
'results/trajectories/fault_joint3_no_brakes/game_theory.parquet'
"""

from __future__ import annotations

from replicate.arm.faults import (
    FAULT_JOINTS,
    FAULT_PHASE_PARTITIONS,
    FAULT_PHASES,
    NEW_FAULT_PHASES,
)
from replicate.core.vocabulary import (
    AAA,
    CONTROLLERS,
    EXPERIMENTS,
    GAINS_FOLDERS,
    MARKOV_GAINS_STEM,
    MARKOV_READINGS_EXPERIMENT,
    PHASE_GAINS,
)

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
