"""The project's vocabulary, defined once: phases, controllers, experiments, runs, figures.

Every other module of the package and every rule file of the workflow imports these names
instead of restating them (``tests/core/test_vocabulary.py`` fails if one is restated). The
module uses only the standard library, so the Snakefile can import it at DAG-build time.

Public output paths are built here too (they are a contract with other tools):

* gains ``results/gains/<folder>/<phase>.parquet`` (Markovian: ``markov/uarm2.parquet``),
* trajectories ``results/trajectories/<experiment>/<controller>.parquet``,
* figures ``figures/figNN.{pdf,png}``, tables ``results/tables/tableN.{csv,md}``.

Examples
--------
>>> PHASES
('AAA', 'APA_u', 'APA_l')
>>> RUNS[:2]
(('fully_actuated', 'game_theory'), ('fully_actuated', 'quasi_lpv'))
>>> gains_path("markovian"), gains_path("quasi_lpv", "APA_l")
('results/gains/markov/uarm2.parquet', 'results/gains/quasi_lpv/APA_l.parquet')
>>> FIGURES["10"].input_path
'results/trajectories/fault_no_brakes/quasi_lpv.parquet'
>>> wildcard(PHASES)
'AAA|APA_u|APA_l'
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "PHASES",
    "AAA",
    "APA_U",
    "APA_L",
    "PHASE_PARTITIONS",
    "CONFIGURATIONS",
    "PARTITION_SIZES",
    "OPERATION_POINTS",
    "BRAKE_PHASE",
    "CONTROLLED_JOINTS",
    "CONTROLLERS",
    "CONTROLLER_MODULES",
    "GAINS_FOLDERS",
    "PHASE_GAINS",
    "MARKOV_GAINS_STEM",
    "Experiment",
    "EXPERIMENTS",
    "RUNS",
    "DISTURBANCE_EXPERIMENTS",
    "Figure",
    "FIGURES",
    "figure_paths",
    "TABLES",
    "table_paths",
    "REPORT_SECTIONS",
    "L2GAIN_STORED",
    "L2GAIN_MJLS",
    "L2GAIN_ARM",
    "L2GAIN_ALL_PHASES",
    "L2GAIN_PATTERN",
    "l2gain_path",
    "l2gain_experiment",
    "l2gain_designs",
    "l2gain_outputs",
    "L2GAIN_MODULES",
    "L2GAIN_TABLE",
    "L2GAIN_SECTION",
    "L2GAIN_FIGURE",
    "MARKOV_READINGS_EXPERIMENT",
    "MARKOV_READINGS_DIR",
    "MARKOV_READINGS_TABLE",
    "MARKOV_READINGS_SECTION",
    "markov_reading_gains_path",
    "markov_reading_path",
    "ROBUSTNESS_METRICS",
    "ROBUSTNESS_DIR",
    "ROBUSTNESS_PLANTS",
    "ROBUSTNESS_METRICS_TABLE",
    "ROBUSTNESS_KINDS",
    "ROBUSTNESS_TABLES",
    "ROBUSTNESS_SECTION",
    "ROBUSTNESS_BAND_EXPERIMENTS",
    "ROBUSTNESS_BAND_FIGURE",
    "ROBUSTNESS_METRICS_FIGURE",
    "ROBUSTNESS_FIGURES",
    "robustness_shard_path",
    "robustness_item_plants",
    "robustness_figure",
    "robustness_outputs",
    "QUASI_LPV_VARIANTS",
    "QUASI_LPV_RUNS",
    "quasi_lpv_variant_pattern",
    "quasi_lpv_gains_path",
    "QUASI_LPV_ENVELOPE_TABLE",
    "QUASI_LPV_ENVELOPE_SECTION",
    "COMPARISON",
    "COMPARISON_HEADLINE",
    "DISTURBANCE_TABLE",
    "final_outputs",
    "TABLE2_CONTROLLERS",
    "TABLE4_RUNS",
    "TRAJECTORY_PATTERN",
    "gains_pattern",
    "gains_path",
    "trajectory_path",
    "run_gains",
    "all_gains",
    "wildcard",
]

# --------------------------------------------------------------------------- phases
PHASES = ("AAA", "APA_u", "APA_l")
"""The three control phases of Sections VI-VII, in Markov-mode order (modes 1-8, 9-16,
17-24): fully actuated, APA with the passive joint unlocked, APA with it locked."""

AAA, APA_U, APA_L = PHASES
"""The phases by name, for code that builds one phase's scenario."""

PHASE_PARTITIONS = {
    "AAA": ("AAA", None, ()),
    "APA_u": ("APA", (2, 3), ()),
    "APA_l": ("APA", (1, 3), (2,)),
}
"""Phase -> (configuration, controlled joints q_c, locked joints), joints 1-based
(Section VI-B; ``None``: all active joints). :data:`replicate.arm.partition.PARTITIONS` builds the
partitions from it."""

OPERATION_POINTS = 8
"""Linearization points per phase (Table III): Markov mode = 8 * phase index + point."""

BRAKE_PHASE = "brake"
"""Name of the simulated phase in which every brake is on (Section VI-C)."""

CONFIGURATIONS = ("AAA", "AAP", "APA", "PAA", "APP", "PAP", "PPA")
"""The seven configurations of the UArm II (Section VI): A active, P passive joint."""


def _active(conf: str, locked) -> tuple[int, ...]:
    return tuple(i for i, a in enumerate(conf) if a == "A" and i + 1 not in locked)


CONTROLLED_JOINTS = {
    **{ph: tuple(j - 1 for j in c) if c is not None else _active(conf, locked)
       for ph, (conf, c, locked) in PHASE_PARTITIONS.items()},
    BRAKE_PHASE: (),
}
"""Phase -> 0-based joints of q_c (none while braking)."""

PARTITION_SIZES = {ph: (len(_active(conf, locked)), len(CONTROLLED_JOINTS[ph]))
                   for ph, (conf, _, locked) in PHASE_PARTITIONS.items()}
"""Phase -> (number of unlocked active joints, number of controlled joints)."""

# --------------------------------------------------------------------------- controllers
CONTROLLERS = ("game_theory", "quasi_lpv", "markovian")
"""Controller names used in file names, metadata and the report."""

CONTROLLER_MODULES = {
    "game_theory": "replicate.controllers.game_theory",
    "quasi_lpv": "replicate.controllers.quasi_lpv",
    "markovian": "replicate.controllers.markov",
}
"""Controller -> the module holding its synthesis and its sampled controller."""

GAINS_FOLDERS = {"game_theory": "game_theory", "quasi_lpv": "quasi_lpv",
                 "markovian": "markov"}
"""Controller -> folder of its gains under ``results/gains/``."""

PHASE_GAINS = ("game_theory", "quasi_lpv")
"""Controllers designed phase by phase (one gains file per phase)."""

MARKOV_GAINS_STEM = "uarm2"
"""The Markovian design is one file for all 24 modes: ``markov/uarm2.parquet``."""


# --------------------------------------------------------------------------- experiments
@dataclass(frozen=True)
class Experiment:
    """One experiment of Sections VI-VII.

    Attributes
    ----------
    section : str
        Section of the paper.
    phases : tuple of str
        Control phases it needs (and so the gains files of a phase-wise controller).
    controllers : tuple of str
        Controllers it is run with, as in the paper.
    disturbance : bool
        Whether an external disturbance torque acts (Sections VI-A, VI-B).
    """

    section: str
    phases: tuple[str, ...]
    controllers: tuple[str, ...]
    disturbance: bool = False


_PHASEWISE = ("game_theory", "quasi_lpv")
EXPERIMENTS = {
    "fully_actuated": Experiment("VI-A", PHASES[:1], _PHASEWISE, disturbance=True),
    "underactuated": Experiment("VI-B", PHASES[1:], _PHASEWISE, disturbance=True),
    "fault_no_brakes": Experiment("VI-C", PHASES, _PHASEWISE),
    "fault_brakes": Experiment("VI-C", PHASES, _PHASEWISE),
    "markov_fault": Experiment("VII-C", PHASES, ("markovian",)),
}
"""Experiment name -> :class:`Experiment`, in the paper's order."""

RUNS = tuple((e, c) for e, x in EXPERIMENTS.items() for c in x.controllers)
"""Every (experiment, controller) pair that is simulated."""

DISTURBANCE_EXPERIMENTS = tuple(e for e, x in EXPERIMENTS.items() if x.disturbance)
"""Experiments with an external disturbance (their disturbance ratio is reported)."""


# --------------------------------------------------------------------------- paths
TRAJECTORY_PATTERN = "results/trajectories/{experiment}/{controller}.parquet"
"""Path pattern of a run's trajectory (wildcards ``experiment``, ``controller``)."""


def gains_pattern(controller: str) -> str:
    """Path pattern of ``controller``'s gains: wildcard ``{phase}``, or the one Markov file."""
    if controller not in GAINS_FOLDERS:
        raise ValueError(f"controller = {controller!r}: expected one of {', '.join(CONTROLLERS)}")
    stem = "{phase}" if controller in PHASE_GAINS else MARKOV_GAINS_STEM
    return f"results/gains/{GAINS_FOLDERS[controller]}/{stem}.parquet"


def gains_path(controller: str, phase: str | None = None) -> str:
    """The gains file of ``controller`` (and ``phase`` for a phase-wise design)."""
    pattern = gains_pattern(controller)
    if controller not in PHASE_GAINS:
        return pattern
    if phase not in PHASES:
        raise ValueError(f"phase = {phase!r}: expected one of {', '.join(PHASES)}")
    return pattern.format(phase=phase)


def trajectory_path(experiment: str, controller: str) -> str:
    """The trajectory of one run."""
    if (experiment, controller) not in RUNS:
        raise ValueError(f"run {experiment}/{controller}: not a run of the paper; runs: "
                         f"{[f'{e}/{c}' for e, c in RUNS]}")
    return TRAJECTORY_PATTERN.format(experiment=experiment, controller=controller)


def run_gains(experiment: str, controller: str) -> dict[str, str]:
    """``{key: gains file}`` a run needs: one per phase, or ``{"markov": file}``."""
    trajectory_path(experiment, controller)  # checks the run
    if controller not in PHASE_GAINS:
        return {"markov": gains_path(controller)}
    return {p: gains_path(controller, p) for p in EXPERIMENTS[experiment].phases}


def all_gains() -> list[str]:
    """Every gains file of the replication."""
    out = [gains_path(c, p) for c in PHASE_GAINS for p in PHASES]
    return out + [gains_path(c) for c in CONTROLLERS if c not in PHASE_GAINS]


# --------------------------------------------------------------------------- quasi-LPV variants
QUASI_LPV_VARIANTS = ("certified", "zero_velocity")
"""Quasi-LPV designs per phase: ``certified`` -- the default gains files, with the configured
velocity mode (``vertices``: A(rho) over the velocity box, A-QLPV-3) -- and
``zero_velocity`` -- the paper's LMI count, A(rho) at dq = 0, a labelled variant."""

QUASI_LPV_RUNS = tuple((e, c) for e, c in RUNS if c == CONTROLLERS[1])
"""The runs of the quasi-LPV controller (their outside-envelope accounting, A-QLPV-14)."""


def quasi_lpv_variant_pattern(variant: str) -> str:
    """Gains pattern (wildcard ``{phase}``) of a non-default quasi-LPV variant:
    ``results/gains/quasi_lpv/{phase}_<variant>.parquet``."""
    if variant not in QUASI_LPV_VARIANTS[1:]:
        raise ValueError(f"variant = {variant!r}: expected one of "
                         f"{', '.join(QUASI_LPV_VARIANTS[1:])}")
    return gains_pattern(CONTROLLERS[1]).replace("{phase}", "{phase}_" + variant)


def quasi_lpv_gains_path(phase: str, variant: str = QUASI_LPV_VARIANTS[0]) -> str:
    """The gains file of a quasi-LPV variant (``certified``: :func:`gains_path`)."""
    if variant == QUASI_LPV_VARIANTS[0]:
        return gains_path(CONTROLLERS[1], phase)
    if phase not in PHASES:
        raise ValueError(f"phase = {phase!r}: expected one of {', '.join(PHASES)}")
    return quasi_lpv_variant_pattern(variant).format(phase=phase)


QUASI_LPV_ENVELOPE_TABLE = "results/quasi_lpv/envelope.csv"
"""Per quasi-LPV run and design: the fraction of samples outside the certified envelope."""

QUASI_LPV_ENVELOPE_SECTION = "results/quasi_lpv/envelope.md"
"""The report section on the certified envelope and the zero-velocity variant."""


# --------------------------------------------------------------------------- Markov readings
MARKOV_READINGS_EXPERIMENT = next(e for e, x in EXPERIMENTS.items()
                                  if x.controllers == ("markovian",))
"""The experiment each reading of the Markov design is run in (VII-C)."""

MARKOV_READINGS_DIR = "results/markov_readings"
"""Folder of the non-default readings' runs and of every reading's LMI check."""

MARKOV_READINGS_TABLE = tuple(f"results/tables/markov_readings.{ext}" for ext in ("csv", "md"))
"""The readings side by side (CSV in the report, Markdown)."""

MARKOV_READINGS_SECTION = f"{MARKOV_READINGS_DIR}/section.md"
"""The report section on the readings and the paper's gamma = 10."""


def markov_reading_gains_path(reading: str) -> str:
    """Gains of a non-default reading: ``results/gains/markov/uarm2_<reading>.parquet``."""
    return f"results/gains/{GAINS_FOLDERS['markovian']}/{MARKOV_GAINS_STEM}_{reading}.parquet"


def markov_reading_path(reading: str, name: str) -> str:
    """A file of one reading under :data:`MARKOV_READINGS_DIR`."""
    return f"{MARKOV_READINGS_DIR}/{reading}/{name}"


def wildcard(values) -> str:
    """A wildcard constraint (regular expression) matching exactly ``values``."""
    return "|".join(values)


# --------------------------------------------------------------------------- figures
@dataclass(frozen=True)
class Figure:
    """A figure of the paper: what it draws and from which parquet file.

    ``quantity`` is ``position`` or ``torque`` (a trajectory), ``chain`` (the ``mode``
    column of a Markovian trajectory) or ``model`` (Fig. 18, from the Markov gains).
    """

    experiment: str | None
    controller: str
    quantity: str
    caption: str

    @property
    def section(self) -> str:
        """Section of the paper the figure belongs to (Fig. 18: the model, VII-A)."""
        return EXPERIMENTS[self.experiment].section if self.experiment else "VII-A"

    @property
    def input_path(self) -> str:
        """The single parquet file the figure reads."""
        if self.quantity == "model":
            return gains_path(self.controller)
        return trajectory_path(self.experiment, self.controller)


def _run_figures(first: int, experiment: str, controller: str, what: str) -> dict:
    names = {"quasi_lpv": "quasi-LPV control", "game_theory": "game theory control",
             "markovian": "H-infinity Markovian control"}
    return {
        f"{first:02d}": Figure(experiment, controller, "position",
                               f"Joint position, {names[controller]}{what}"),
        f"{first + 1:02d}": Figure(experiment, controller, "torque",
                                   f"Applied torque, {names[controller]}{what}"),
    }


FIGURES: dict[str, Figure] = {
    **_run_figures(2, "fully_actuated", "quasi_lpv", ", fully actuated configuration"),
    **_run_figures(4, "fully_actuated", "game_theory", ", fully actuated configuration"),
    **_run_figures(6, "underactuated", "quasi_lpv", ", underactuated configuration"),
    **_run_figures(8, "underactuated", "game_theory", ", underactuated configuration"),
    **_run_figures(10, "fault_no_brakes", "quasi_lpv", ", fault occurrence"),
    **_run_figures(12, "fault_no_brakes", "game_theory", ", fault occurrence"),
    **_run_figures(14, "fault_brakes", "quasi_lpv", ", reconfiguration with brakes"),
    **_run_figures(16, "fault_brakes", "game_theory", ", reconfiguration with brakes"),
    "18": Figure(None, "markovian", "model",
                 "Markovian model of a manipulator with free joint fault"),
    **_run_figures(19, "markov_fault", "markovian", ""),
    "21": Figure("markov_fault", "markovian", "chain",
                 "Markov chain, H-infinity Markovian control"),
}
"""Figure number ('02'..'21') -> :class:`Figure` (Fig. 1 is a photograph)."""

def figure_paths(fig: str) -> list[str]:
    """The files of figure ``fig``: ``figures/figNN.pdf`` and ``.png``."""
    return [f"figures/fig{fig}.{ext}" for ext in ("pdf", "png")]


# --------------------------------------------------------------------------- tables
TABLES = (1, 2, 3, 4)
"""Tables I-IV of the paper."""


def table_paths(n: int) -> list[str]:
    """The files of Table ``n``: ``results/tables/tableN.csv`` and ``.md``."""
    return [f"results/tables/table{n}.{ext}" for ext in ("csv", "md")]


REPORT_SECTIONS: tuple[str, ...] = ()
"""Markdown sections that analyses beyond the paper's experiments write (robustness, L2
gains, Markov readings, ...), appended to the comparison report in this order. Each file
starts with a ``## Title`` line; the report numbers them after its own sections."""
# the Markov readings (replicate.studies.markov_readings.readings)
REPORT_SECTIONS += (MARKOV_READINGS_SECTION,)
REPORT_SECTIONS += (QUASI_LPV_ENVELOPE_SECTION,)  # quasi-LPV envelope (quasi_lpv_envelope)

# --------------------------------------------------------------------------- L2 gains
L2GAIN_STORED = "stored"
"""Variant name of a game-theory design (its gains file, :func:`gains_path`)."""

L2GAIN_MJLS, L2GAIN_ARM = "mjls", "arm"
"""Variants of the Markovian rows: on its 24-mode MJLS (VII-B), on the arm (VII-C)."""

L2GAIN_ALL_PHASES = "all"
"""The phase of the Markovian rows (one design for all 24 modes)."""

L2GAIN_PATTERN = "results/l2gain/{controller}/{variant}/{phase}"
"""Stem of one design's check: ``<stem>.json`` (the record), ``<stem>_worst.parquet``."""


def l2gain_path(controller: str, variant: str, phase: str, what: str) -> str:
    """A file of one design's L2-gain check: ``what`` is ``json`` or ``worst``."""
    if what not in ("json", "worst"):
        raise ValueError(f"what = {what!r}: 'json' or 'worst'")
    stem = L2GAIN_PATTERN.format(controller=controller, variant=variant, phase=phase)
    return f"{stem}.json" if what == "json" else f"{stem}_worst.parquet"


def l2gain_experiment(controller: str, phase: str) -> str:
    """The experiment whose reference a design's L2 gain is checked on: the first of the
    paper's runs of ``controller`` in ``phase`` with a disturbance (VI-A for AAA, VI-B for
    APA_u, APA_l); for the Markovian design its own run (VII-C)."""
    if controller not in CONTROLLERS:
        raise ValueError(f"controller = {controller!r}: expected one of {', '.join(CONTROLLERS)}")
    for name, exp in EXPERIMENTS.items():
        if controller in exp.controllers and (controller not in PHASE_GAINS
                                              or (phase in exp.phases and exp.disturbance)):
            return name
    raise ValueError(f"phase = {phase!r}: no experiment runs {controller} in this phase "
                     f"(phases: {', '.join(PHASES)})")


def l2gain_designs() -> list[tuple[str, str, str, str]]:
    """``(controller, phase, variant, gains file)`` of every row of the L2-gain table: the
    game-theory designs, every quasi-LPV variant (:data:`QUASI_LPV_VARIANTS`), the
    Markovian design on its MJLS and on the arm."""
    gt, ql, mk = CONTROLLERS
    rows = [(gt, p, L2GAIN_STORED, gains_path(gt, p)) for p in PHASES]
    rows += [(ql, p, v, quasi_lpv_gains_path(p, v)) for v in QUASI_LPV_VARIANTS for p in PHASES]
    return rows + [(mk, L2GAIN_ALL_PHASES, v, gains_path(mk)) for v in (L2GAIN_MJLS, L2GAIN_ARM)]


def l2gain_outputs(controller: str | None = None, phase: str | None = None) -> set[str]:
    """The L2-gain files that depend on the gains of ``controller`` (in ``phase``; every
    design when None): their records and worst disturbances, and the table, report
    section and figure that gather every record."""
    rows = [r for r in l2gain_designs() if controller in (None, r[0]) and phase in (None, r[1])]
    files = {l2gain_path(c, v, p, w) for c, p, v, _ in rows for w in ("json", "worst")}
    return files | set(L2GAIN_TABLE) | {L2GAIN_SECTION} | set(L2GAIN_FIGURE)


L2GAIN_MODULES = {"markovian": "replicate.studies.l2gain.markov"}
"""Controller -> the module of its L2-gain check's own evidence, imported by name (only
its jobs depend on it; the rule adds it to their code inputs)."""

L2GAIN_TABLE = tuple(f"results/tables/l2_gain.{ext}" for ext in ("csv", "md"))
"""Empirical vs certified gamma, one row per design (CSV columns: controller, phase,
variant, gamma_certified, gamma_empirical, ratio, violated; more in the Markdown)."""

L2GAIN_SECTION = "results/l2gain/section.md"
"""The report section on the L2-gain check."""

L2GAIN_FIGURE = tuple(f"figures/l2_gain.{ext}" for ext in ("pdf", "png"))
"""Empirical vs certified gamma per design (not a figure of the paper)."""

REPORT_SECTIONS += (L2GAIN_SECTION,)  # the L2-gain check (replicate.studies.l2gain.report)

ROBUSTNESS_METRICS = ("diverged", "final_error_deg", "rms_error_deg", "settling_time_s",
                      "energy_Nms", "max_torque_Nm", "max_torque_rate_Nm_s", "saturated_s",
                      "outside_box_s")
"""Per-plant metrics of a batched run, in this column order after ``plant, experiment,
controller`` (``results/robustness/metrics.parquet``; definitions:
replicate.studies.robustness.metrics, A-ROB-12)."""

# --------------------------------------------------------------------------- robustness study
ROBUSTNESS_DIR = "results/robustness"
"""Folder of the Monte Carlo study over uncertain plants (issue 11;
replicate.studies.robustness.study*)."""

ROBUSTNESS_PLANTS = f"{ROBUSTNESS_DIR}/plants.parquet"
"""The sampled plants of the main study: one row per plant, ``plant`` then one column per
sampled parameter (:data:`replicate.arm.plant.PLANT_COLUMNS`, ``DRAW_COLUMNS``)."""

ROBUSTNESS_METRICS_TABLE = f"{ROBUSTNESS_DIR}/metrics.parquet"
"""One row per plant x experiment x controller of the main study: ``plant, experiment,
controller`` then :data:`ROBUSTNESS_METRICS`, then the task outcome ``outcome, lock_time_s,
lock_cycles`` (A-LOCK-5), nothing else."""

ROBUSTNESS_KINDS = ("study_metrics", "claims", "numbers", "band")
"""What each shard writes and the gather step concatenates: every study's metrics with the
divergence columns, every claim on every plant, the paper's numbers on every plant, the
positions of the VI-C runs for the band figure."""

ROBUSTNESS_TABLES = {kind: f"{ROBUSTNESS_DIR}/{kind}.parquet" for kind in ROBUSTNESS_KINDS}
"""The gathered tables (besides :data:`ROBUSTNESS_METRICS_TABLE`)."""

ROBUSTNESS_SECTION = f"{ROBUSTNESS_DIR}/section.md"
"""The report section of the study."""

ROBUSTNESS_BAND_EXPERIMENTS = tuple(e for e, x in EXPERIMENTS.items() if x.section == "VI-C")
"""The runs drawn as a band over plants beside the nominal run (with and without brakes)."""

ROBUSTNESS_BAND_FIGURE = "band_vi_c"
"""Name of the band figure under ``figures/robustness/``."""

ROBUSTNESS_METRICS_FIGURE = "metrics"
"""Name of the figure of every metric (one panel per metric, one box per run)."""

ROBUSTNESS_FIGURES = (ROBUSTNESS_METRICS_FIGURE, ROBUSTNESS_BAND_FIGURE)
"""The study's figures under ``figures/robustness/``."""


def robustness_shard_path(kind: str) -> str:
    """A shard's file of ``kind`` (wildcard ``{scatteritem}`` of Snakemake's scatter)."""
    if kind not in ROBUSTNESS_KINDS:
        raise ValueError(f"kind = {kind!r}: expected one of {', '.join(ROBUSTNESS_KINDS)}")
    return f"{ROBUSTNESS_DIR}/shards/{{scatteritem}}/{kind}.parquet"


def robustness_item_plants(study: str) -> str:
    """The plant table of an item study (the same plants, only its items on)."""
    return f"{ROBUSTNESS_DIR}/items/{study}/plants.parquet"


def robustness_outputs(shards: int) -> set[str]:
    """The study's files that depend on the designs and the runs (a change of any gains
    file reruns them all: every shard runs every run): each of the ``shards`` shards' files,
    the gathered tables, the section and the figures (not the plant tables)."""
    items = [f"{i}-of-{shards}" for i in range(1, shards + 1)]
    files = {robustness_shard_path(k).format(scatteritem=i) for k in ROBUSTNESS_KINDS
             for i in items}
    return (files | set(ROBUSTNESS_TABLES.values()) | {ROBUSTNESS_METRICS_TABLE,
                                                        ROBUSTNESS_SECTION}
            | {p for n in ROBUSTNESS_FIGURES for p in robustness_figure(n)})


def robustness_figure(name: str) -> list[str]:
    """``figures/robustness/<name>.pdf`` and ``.png``."""
    if name not in ROBUSTNESS_FIGURES:
        raise ValueError(f"robustness figure {name!r}: expected one of {ROBUSTNESS_FIGURES}")
    return [f"figures/robustness/{name}.{ext}" for ext in ("pdf", "png")]


# the Monte Carlo study (replicate.studies.robustness.report)
REPORT_SECTIONS += (ROBUSTNESS_SECTION,)

COMPARISON = "results/comparison.md"
COMPARISON_HEADLINE = "results/comparison_headline.md"
DISTURBANCE_TABLE = "results/disturbance_ratio.csv"


def final_outputs() -> list[str]:
    """Everything ``snakemake --cores 2`` makes: Figs. 2-21, Tables I-IV, the report."""
    figs = [p for f in FIGURES for p in figure_paths(f)]
    tables = [p for n in TABLES for p in table_paths(n)]
    return (figs + tables + [COMPARISON, COMPARISON_HEADLINE, DISTURBANCE_TABLE]
            + list(L2GAIN_TABLE) + list(L2GAIN_FIGURE)
            + [ROBUSTNESS_METRICS_TABLE, ROBUSTNESS_SECTION]
            + [p for n in ROBUSTNESS_FIGURES for p in robustness_figure(n)])

TABLE2_CONTROLLERS = ("quasi_lpv", "game_theory")
"""Controllers of Table II, in its column order."""


def _torque_figure(experiment: str, controller: str) -> str:
    return next(n for n, f in FIGURES.items()
                if (f.experiment, f.controller, f.quantity) == (experiment, controller, "torque"))


TABLE4_RUNS = {c: (e, _torque_figure(e, c)) for e, c in (
    ("fault_brakes", "game_theory"), ("fault_brakes", "quasi_lpv"),
    ("markov_fault", "markovian"))}
"""Controller -> (experiment, torque figure) of the energies of Table IV (Figs. 17, 15, 20)."""
