# Helpers shared by the rules. Imported at DAG-build time: keep it light (no cvxpy,
# matplotlib or pandas). The vocabulary (phases, experiments, controllers, runs, figures,
# tables and their paths) comes from the package, replicate.core.vocabulary, and nowhere else.
import csv
import json
import os
import re
import shlex
import sys

from snakemake.settings.types import DeploymentMethod

from replicate.studies.markov_readings import readings as MR
from replicate.studies.quasi_lpv_readings import readings as QR
from replicate.studies.sensitivity import registry as S
from replicate.studies.verdicts import grid as VG
from replicate.arm import faults as F
from replicate.core import vocabulary as V
from replicate.cli import command_function
from replicate.commands.common import key_file_args  # KEY=FILE arguments, shell-quoted
from replicate.commands import verdicts as VC
from replicate.commands.verdicts import cell_gains, run_set_gains
from replicate.config import check_config, parse_cache_dir, validate_config
from replicate.paper.reference import REFERENCE_FILES
from replicate.sources import PACKAGE_ROOT, command_sources

# Two jobs share two cores: keep BLAS single-threaded in every job (dense eigenvalue
# problems of the Markov check were 10x slower with threads fighting for the cores).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
# Every rule runs `python -m replicate ...` with the interpreter that runs Snakemake (the
# project's virtual environment of the Quick start), not whatever `python` is first on the
# PATH; with --use-conda the rule's conda environment provides it instead.
if DeploymentMethod.CONDA not in workflow.deployment_settings.deployment_method:
    shell.prefix(
        f"set -euo pipefail; export PATH={shlex.quote(os.path.dirname(sys.executable))}:$PATH; "
    )

ARM = config["model"]["parameters"]  # Table I: the --arm input of every rule that needs it
REFERENCE = config["compare"]["reference_dir"]


def reference(*names):
    """Reference tables of the paper's numbers (data/reference) a rule reads."""
    return [f"{REFERENCE}/{name}" for name in names]


def _path(p):
    """Relative to the working directory when inside it (src/ of an editable install), so
    that a copy of the workflow with its own src/ records the same input paths."""
    rel = os.path.relpath(p)
    return rel if not rel.startswith("..") else str(p)


def _package_digest():
    """SHA-256 of the package's source files (their paths inside the package and bytes)."""
    import hashlib
    from pathlib import Path

    h = hashlib.sha256()
    for path in sorted(Path(PACKAGE_ROOT).rglob("*.py")):
        rel = path.relative_to(PACKAGE_ROOT).as_posix()
        h.update(b"\0".join([b"", rel.encode(), path.read_bytes()]))
    return h.hexdigest()


PACKAGE_DIGEST = _package_digest()
CHECKS_DIR = str(parse_cache_dir())
"""Parse-time results cached on their inputs' hash (issue 24: the no-op rerun parses the
workflow; the static import analysis and the variants' validation were most of it). In
the workspace's .snakemake/ unless REPLICATE_PARSE_CACHE names a folder (the tests share
one between their copies of the workflow; the keys are contents, not locations)."""


def checked_once(name, check, *files):
    """Run ``check()`` unless it passed before on the same inputs: the configuration, the
    given files and the package's sources (a marker named by their SHA-256 in
    .snakemake/replicate/). A parse-time check that is a pure function of those inputs thus
    costs nothing on a no-op rerun, and a changed input checks again before any job runs."""
    import hashlib

    h = hashlib.sha256(json.dumps(config, sort_keys=True, default=str).encode())
    h.update(PACKAGE_DIGEST.encode())
    for path in files:
        with open(path, "rb") as fh:
            h.update(b"\0".join([b"", str(path).encode(), fh.read()]))
    marker = os.path.join(CHECKS_DIR, f"{name}-{h.hexdigest()}")
    if os.path.isfile(marker):
        return
    check()
    os.makedirs(CHECKS_DIR, exist_ok=True)
    with open(marker, "w", encoding="utf-8") as fh:
        fh.write("passed\n")


def _config_files(value):
    """The existing files that configuration values name (data tables, reference folders'
    files), so that a changed file checks the configuration again."""
    if isinstance(value, dict):
        return [f for v in value.values() for f in _config_files(v)]
    if isinstance(value, list):
        return [f for v in value for f in _config_files(v)]
    if isinstance(value, str) and len(value) < 300:
        if os.path.isfile(value):
            return [value]
        if os.path.isdir(value):
            return sorted(os.path.join(d, f) for d, _, fs in os.walk(value) for f in fs)
    return []


# Semantic checks of every configuration value before any rule runs (the schema and its
# defaults were applied by validate() in the Snakefile). A broken rule stops here with
# key, value and rule. A pure function of the configuration, the files it names and the
# package: checked once per set of them (issue 24, part 4b: half a second of a no-op rerun).
checked_once("config", lambda: check_config(config, workflow.basedir), "config/schema.yaml",
             *sorted(set(_config_files(config))))

_CODE_FILE = os.path.join(CHECKS_DIR, f"code-{PACKAGE_DIGEST}.json")
try:
    with open(_CODE_FILE, encoding="utf-8") as _fh:
        _CODE = json.load(_fh)
except (OSError, ValueError):
    _CODE = {}
_CODE_KEPT = [_CODE_FILE] if _CODE else []


def code(command, *extra_modules):
    """The package source files that `command` imports (replicate.sources): declared as
    each rule's `code` input, so that editing a module reruns exactly the jobs using it.
    The answer is a function of the package's sources alone, so it is kept (as paths inside
    the package) in CHECKS_DIR/code-<PACKAGE_DIGEST>.json; a changed module gives a new
    digest."""
    key = "\0".join((command, *extra_modules))
    if key not in _CODE:
        _CODE[key] = [os.path.relpath(p, PACKAGE_ROOT) for p in command_sources(
            *command_function(command), *extra_modules)]
        os.makedirs(CHECKS_DIR, exist_ok=True)
        if not _CODE_KEPT and "REPLICATE_PARSE_CACHE" not in os.environ:
            for name in os.listdir(CHECKS_DIR):  # older digests' files of this workspace
                if name.startswith("code-") and name.endswith(".json"):
                    os.remove(os.path.join(CHECKS_DIR, name))
        _CODE_KEPT.append(_CODE_FILE)
        tmp = f"{_CODE_FILE}.{os.getpid()}.tmp"
        with open(tmp, "w", encoding="utf-8") as fh:
            json.dump(_CODE, fh)
        os.replace(tmp, _CODE_FILE)  # atomic: a concurrent parse reads the old or the new
    if key not in _CODE_PATHS:  # (the same lists are asked for many times per parse)
        _CODE_PATHS[key] = [_path(os.path.join(PACKAGE_ROOT, p)) for p in _CODE[key]]
    return list(_CODE_PATHS[key])


_CODE_PATHS = {}


def simulation_gains(wildcards):
    """Input function of the simulate rule: the run's gains files, one per phase."""
    return V.run_gains(wildcards.experiment, wildcards.controller)


def simulation_code(wildcards):
    return code("simulate", V.CONTROLLER_MODULES[wildcards.controller])


def simulation_params(experiment, cfg=config):
    """The configuration slice a simulation depends on (so only it triggers reruns)."""
    return json.dumps(
        {
            "experiments": {experiment: cfg["experiments"][experiment]},
            "simulation": cfg["simulation"],
            "plant": cfg["plant"],
            "brakes": cfg["brakes"],
            # the task outcome's divergence limits and band (A-LOCK-5, A-LOCK-6)
            "robustness": {k: cfg["robustness"][k]
                           for k in ("divergence", "settling_band_deg")},
        },
        sort_keys=True,
    )


def design_params(controller, phase=None, cfg=config):
    """The configuration slice a design depends on: its rule's params (JSON). A phase of a
    fault in joint 1 or 3 (issue 15) has its slice in general_faults.<controller>; every
    quasi-LPV phase, the new ones too, takes the default reading's settings (A-QLPV-17) with
    the shared solver and seed."""
    if controller not in V.PHASE_GAINS:  # the default reading's settings (A-MJ-12)
        return MR.settings_json(cfg["markov"], MR.default_reading(cfg["markov"]))
    part = (cfg if phase in V.PHASES else cfg["general_faults"])[controller][phase]
    if controller == "quasi_lpv":
        qlpv = {**cfg["quasi_lpv"], phase: part}
        return QR.design_json(qlpv, QR.default_reading(qlpv), phase, cfg["seed"])
    return json.dumps(part, sort_keys=True)


def table_outputs(n):
    """Named outputs of Table n: the CSV (in the report) and the Markdown."""
    csv, md = V.table_paths(n)
    return {"csv": report(csv, caption=f"../report/table{n}.rst", category="Tables of the paper",
                          labels={"table": f"Table {'I' * n if n < 4 else 'IV'}"}),
            "md": md}


# --- the sensitivity study (workflow/rules/sensitivity.smk) ---------------------------------
SENS = S.SENSITIVITY_DIR
SENS_DEFAULT = S.DEFAULT_VARIANT
SENS_TABLE = S.SENSITIVITY_TABLE
SENS_SECTION = S.SENSITIVITY_SECTION
DESIGNS = [(c, p) for c in V.PHASE_GAINS for p in V.PHASES] + [
    (c, None) for c in V.CONTROLLERS if c not in V.PHASE_GAINS]


def _reference_rows(name):
    with open(os.path.join(REFERENCE, name), newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


SENS_VARIANTS = S.select(
    S.variants(S.load_registry(config["sensitivity"]["registry"]), config,
               {r["id"]: json.loads(r["params"]) for r in _reference_rows("claims.csv")}),
    config["sensitivity"]["choices"])


# Every variant's configuration is validated (schema and check_config, 46 variants: the
# larger part of the parse time) once per set of inputs, before any job runs.
checked_once(
    "sensitivity-variants",
    lambda: S.check_variants(SENS_VARIANTS, config,
                             lambda c: validate_config(c, workflow.basedir)),
    config["sensitivity"]["registry"], "config/schema.yaml",
    *sorted(os.path.join(d, f) for top in ("data", "config")
            for d, _, fs in os.walk(top) for f in fs),
)
SENS_OVERRIDES = {v.name: v.overrides for v in SENS_VARIANTS}
SENS_WILDCARD = "|".join(re.escape(name) for name in [SENS_DEFAULT, *SENS_OVERRIDES])
SENS_HEADLINE = S.headline_quantities(
    [r["id"] for r in _reference_rows("gamma.csv")],
    [r["controller"] for r in _reference_rows("table4_energy.csv")],
    [(r["id"], e, c) for r in _reference_rows("disturbance_ratio.csv")
     for e, c in V.RUNS if e == r["experiment"]])
"""The numbers drawn as tornado figures: gamma of each design, Table IV, the ratios."""


_SENS_CONFIGS = {SENS_DEFAULT: config}


def sens_config(variant):
    """The configuration of a variant (the shipped one for the default); made when a job of
    the variant first asks for it (the default run never does)."""
    if variant not in _SENS_CONFIGS:
        _SENS_CONFIGS[variant] = S.apply(config, SENS_OVERRIDES[variant])
    return _SENS_CONFIGS[variant]


sens_pattern = S.variant_path  # a variant's own copy of a results/ file (wildcard {variant})


def _design_changed(variant, controller, phase):
    return design_params(controller, phase, sens_config(variant)) != design_params(
        controller, phase)


def sens_gains(variant, controller, phase):
    """A variant's gains file: its own where the variant changes the design, else the
    default run's (that job does not run again)."""
    path = V.gains_path(controller, phase)
    if _design_changed(variant, controller, phase):
        return sens_pattern(path).format(variant=variant)
    return path


def sens_simulation_gains(wildcards):
    """The gains files of a variant's run (input function of rule sens_simulate)."""
    phases = {k: (None if k == "markov" else k)
              for k in V.run_gains(wildcards.experiment, wildcards.controller)}
    return {k: sens_gains(wildcards.variant, wildcards.controller, p)
            for k, p in phases.items()}


def sens_trajectory(variant, experiment, controller):
    """A variant's run: its own where the variant changes the run's configuration or one of
    its designs, else the default run's."""
    path = V.trajectory_path(experiment, controller)
    own = simulation_params(experiment, sens_config(variant)) != simulation_params(experiment)
    gains = sens_simulation_gains(type("W", (), {"variant": variant, "experiment": experiment,
                                                 "controller": controller}))
    if own or any(g != V.run_gains(experiment, controller)[k] for k, g in gains.items()):
        return sens_pattern(path).format(variant=variant)
    return path


sens_figure = S.tornado_figure  # the PDF and PNG of a headline number's tornado figure


def optional_sections():
    """Report sections of studies outside the default run (sensitivity, general faults, the
    quasi-LPV readings, the verdicts), when
    their last results exist: ``(paths, digest)``. They are params, not inputs, of the
    report, so the default run never runs those studies; the digest reruns the report when
    a study's results change."""
    import hashlib

    from replicate.studies.general_faults.names import GENERAL_SECTION  # issue 15 (general_faults.smk)

    from replicate.studies.verdicts.grid import SECTION as VERDICTS_SECTION  # issue 21

    paths = [p for p in (SENS_SECTION, GENERAL_SECTION, QR.READINGS_SECTION, VERDICTS_SECTION)
             if os.path.isfile(p)]
    digest = hashlib.sha256(b"".join(open(p, "rb").read() for p in paths)).hexdigest()
    return " ".join(shlex.quote(p) for p in paths), digest


# --- the L2-gain check (workflow/rules/l2gain.smk) -------------------------------------------
L2_ROWS = V.l2gain_designs()
L2_ARM_ROWS = [r for r in L2_ROWS if r[2] != V.L2GAIN_MJLS]
L2_MJLS_ROW = next(r for r in L2_ROWS if r[2] == V.L2GAIN_MJLS)
L2_MJLS_FILES = {what: V.l2gain_path(L2_MJLS_ROW[0], L2_MJLS_ROW[2], L2_MJLS_ROW[1], what)
                 for what in ("json", "worst")}


def l2gain_row(w):
    """The (controller, phase, variant, gains) of the job's wildcards (a listed design)."""
    for row in L2_ARM_ROWS:
        if row[:3] == (w.controller, w.phase, w.variant):
            return row
    raise ValueError(f"l2gain: no design {w.controller}/{w.variant}/{w.phase}; designs: "
                     f"{[f'{c}/{v}/{p}' for c, p, v, _ in L2_ARM_ROWS]}")


def l2gain_design_params(w):
    """The configuration slice one design's check depends on (JSON)."""
    exp = V.l2gain_experiment(w.controller, w.phase)
    return json.dumps(
        {
            "l2gain": {"estimator": config["l2gain"]["estimator"],
                       "arm": config["l2gain"]["arm"]},
            "experiments": {exp: config["experiments"][exp]},
            "simulation": config["simulation"],
            "plant": config["plant"],
            "brakes": config["brakes"],
            "seed": config["seed"],
        },
        sort_keys=True,
    )


def l2gain_design_code(w):
    """Source files of one design's check: the command's, its controller's module and (the
    Markovian design) the module of its own evidence (imported by name)."""
    extra = [V.L2GAIN_MODULES[w.controller]] if w.controller in V.L2GAIN_MODULES else []
    return code("l2gain-design", V.CONTROLLER_MODULES[w.controller], *extra)


# --- the quasi-LPV readings (workflow/rules/quasi_lpv_readings.smk) ------------------------
QLPV = config["quasi_lpv"]
QLPV_READINGS = QR.reading_names(QLPV)
QLPV_OTHERS = QR.other_readings(QLPV)
QLPV_EXPERIMENTS = [e for e, _ in V.QUASI_LPV_RUNS]
QLPV_FRICTION = "friction"  # the item study of robustness.study.item_studies (A-QLPV-16)


def qlpv_reading_gains(reading, experiment=None):
    """``{phase: gains file}`` of a reading (of one experiment's phases when given)."""
    phases = V.PHASES if experiment is None else V.EXPERIMENTS[experiment].phases
    return {p: QR.gains_file(QLPV, reading, p) for p in phases}


def qlpv_friction_params():
    """The slice of the friction runs: VI-A's experiment, the plant and the item study's
    robustness section (only Coulomb friction on)."""
    from replicate.studies.robustness.study import study_sections

    exp = QR.FRICTION_EXPERIMENT
    return json.dumps(
        {"experiments": {exp: config["experiments"][exp]}, "simulation": config["simulation"],
         "plant": config["plant"], "brakes": config["brakes"],
         "robustness": study_sections(config["robustness"])[QLPV_FRICTION]},
        sort_keys=True)


def qlpv_friction_gains(w):
    """The VI-A gains of a friction run: a reading's, or the game-theory designs'."""
    if w.reading == "game_theory":
        return {p: V.gains_path("game_theory", p)
                for p in V.EXPERIMENTS[QR.FRICTION_EXPERIMENT].phases}
    return qlpv_reading_gains(w.reading, QR.FRICTION_EXPERIMENT)


# --- the verdicts study (workflow/rules/verdicts.smk) ---------------------------------------

VER = config["verdicts"]
VER_QLPV = VG.axis_values(config, "reading_quasi_lpv")
VER_BASE = VG.default_combination(config)


def ver_grid(cfg=config):
    """The slice the evaluation and the summary read (a variant's cell: its configuration)."""
    return {"verdicts": VER,
            "quasi_lpv": {k: cfg["quasi_lpv"][k] for k in ("reading", "readings")},
            "markov": {k: cfg["markov"][k] for k in ("reading", "readings")},
            "experiments": cfg["experiments"],
            "compare": {k: cfg["compare"][k] for k in ("claim_params", "energy_method")}}


VER_GRID = json.dumps(ver_grid(), sort_keys=True)


# The fractional axis (A-VER-2): verdicts.sensitivity_variants, `auto` = the variants that
# flip a claim in the sensitivity table when it exists now (read at DAG-build time, never
# made here); each is the default combination with the variant's overrides. Its designs are
# the sensitivity study's own files (sens_gains: rules sens_*_gains), its run sets one per run
# the variant changes (VC.changed_runs), the others the default combination's.
def _ver_variant_names():
    auto = VER["sensitivity_variants"] == "auto"
    flips = (VC.table_flip_variants(SENS_TABLE) if auto and os.path.isfile(SENS_TABLE)
             else None)
    names, left_out = VG.sensitivity_variants(config, flips, SENS_OVERRIDES)
    if left_out:  # a stale table, or a grid without the default combination: said, not fatal
        print(f"verdicts.sensitivity_variants = auto: flip variants of {SENS_TABLE} left out "
              f"(not variants of sensitivity.choices, or the default combination "
              f"{VER_BASE.name} is not in the grid): {left_out}", file=sys.stderr)
    return names


_SENS_CHOICE = {v.name: v.choice for v in SENS_VARIANTS}
VER_VARIANTS = {c.variant: c for c in VG.variant_combinations(
    config, [(n, _SENS_CHOICE[n]) for n in _ver_variant_names()])}
"""The variants' combinations, by variant name."""


def ver_design_file(variant):
    """A variant's design files: the sensitivity study's (its own where it changes them)."""
    return lambda controller, phase: sens_gains(variant, controller, phase)


VER_CHANGED = {v: VC.changed_runs(config, sens_config(v), VER_BASE, ver_design_file(v))
               for v in VER_VARIANTS}
VER_RUN_SETS = {rs.name: rs for rs in VG.run_sets(config)}
VER_RUN_SETS.update({rs.name: rs for v, c in VER_VARIANTS.items()
                     for rs in VG.variant_run_sets(config, c, VER_CHANGED[v])})


def ver_run_set_params(w):
    """The slice a run set depends on: its run's experiment, the plant family's I/O and the
    run set's axes (a variant's run set: the variant's configuration)."""
    rs = VER_RUN_SETS[w.runset]
    cfg = sens_config(rs.variant) if rs.variant else config
    return json.dumps(VG.run_set_slice(cfg, rs), sort_keys=True)


def ver_run_set_gains(w):
    rs = VER_RUN_SETS[w.runset]
    if rs.variant:
        return VC.variant_run_gains(rs.experiment, rs.controller, ver_design_file(rs.variant))
    return run_set_gains(config, rs)


def ver_reading_runs(reading):
    """The run sets of the cells with quasi-LPV reading ``reading``."""
    names = {rs.name for c in VG.combinations(config) if c.reading_quasi_lpv == reading
             for rs in VG.cell_run_sets(config, c).values()}
    return [n for n in VER_RUN_SETS if n in names]


def ver_reading_gains(reading):
    files = {f for c in VG.combinations(config) if c.reading_quasi_lpv == reading
             for f in cell_gains(config, c).values()}
    return sorted(files)


def ver_variant_runs(variant):
    """The run sets of a variant's cell (its own and the default combination's)."""
    sets = VG.cell_run_sets(config, VER_VARIANTS[variant], VER_CHANGED[variant])
    return [rs.name for rs in sets.values()]


def ver_variant_gains(variant):
    """``{gains path of the vocabulary: file}`` of a variant's cell."""
    return VC.variant_cell_gains(ver_design_file(variant))


def ver_variant_params(variant):
    """The evaluation slice of a variant's cell: the variant's configuration, the cell."""
    c = VER_VARIANTS[variant]
    cell = {**{k: getattr(c, k) for k in (*VG.AXES, "variant", "choice")},
            "changed": [f"{e}/{k}" for e, k in VER_CHANGED[variant]]}
    return json.dumps({**ver_grid(sens_config(variant)), "cell": cell}, sort_keys=True)
