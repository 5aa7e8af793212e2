# Helpers shared by the rules. Imported at DAG-build time: keep it light (no cvxpy,
# matplotlib or pandas); replicate.config needs only the standard library and numpy.
import json
import os

from replicate.config import check_config

# Two jobs share two cores: keep BLAS single-threaded in every job (dense eigenvalue
# problems of the Markov check were 10x slower with threads fighting for the cores).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
# The arm parameters of config model.parameters (Table I) are the nominal model of every job
# (replicate.model.nominal_parameters reads REPLICATE_PARAMETERS).
os.environ.update(
    REPLICATE_PARAMETERS=os.path.abspath(
        os.path.join(workflow.basedir, config["model"]["parameters"])
    )
)

# Semantic checks of every configuration value before any rule runs (the schema was
# applied by validate() in the Snakefile). A broken rule stops here with key, value, rule.
check_config(config, workflow.basedir)

PHASES = ["AAA", "APA_u", "APA_l"]
GAIN_DIRS = {"game_theory": "game_theory", "quasi_lpv": "quasi_lpv"}
# experiment -> controllers run in it (mirrors replicate.experiments.CONTROLLERS)
RUNS = {
    "fully_actuated": ["game_theory", "quasi_lpv"],
    "underactuated": ["game_theory", "quasi_lpv"],
    "fault_no_brakes": ["game_theory", "quasi_lpv"],
    "fault_brakes": ["game_theory", "quasi_lpv"],
    "markov_fault": ["markovian"],
}
EXPERIMENT_PHASES = {
    "fully_actuated": ["AAA"],
    "underactuated": ["APA_u", "APA_l"],
    "fault_no_brakes": PHASES,
    "fault_brakes": PHASES,
    "markov_fault": PHASES,
}
FIGURE_NUMBERS = [f"{n:02d}" for n in range(2, 22)]


def gains_path(controller, phase):
    """The gains file a controller needs for one phase."""
    if controller == "markovian":
        return "results/gains/markov/uarm2.parquet"
    return f"results/gains/{GAIN_DIRS[controller]}/{phase}.parquet"


def trajectory_path(experiment, controller):
    return f"results/trajectories/{experiment}/{controller}.parquet"


def all_trajectories():
    return [trajectory_path(e, c) for e, cs in RUNS.items() for c in cs]


def all_gains():
    out = [gains_path(c, p) for c in GAIN_DIRS for p in PHASES]
    return out + [gains_path("markovian", None)]


def simulation_gains(wildcards):
    """Input function of the simulate rule, mapping each phase to its gains file."""
    if wildcards.controller not in RUNS.get(wildcards.experiment, []):
        raise ValueError(
            f"experiment {wildcards.experiment!r} is not run with controller "
            f"{wildcards.controller!r}; valid runs: {RUNS}"
        )
    if wildcards.controller == "markovian":
        return {"markov": gains_path("markovian", None)}
    return {p: gains_path(wildcards.controller, p) for p in EXPERIMENT_PHASES[wildcards.experiment]}


def simulation_params(experiment):
    """The configuration slice a simulation depends on (so only it triggers reruns)."""
    return json.dumps(
        {
            "experiments": {experiment: config["experiments"][experiment]},
            "simulation": config["simulation"],
            "plant": config["plant"],
            "brakes": config["brakes"],
        },
        sort_keys=True,
    )


def final_outputs():
    figs = [f"figures/fig{n}.{ext}" for n in FIGURE_NUMBERS for ext in ("pdf", "png")]
    tables = [f"results/tables/table{i}.{ext}" for i in (1, 2, 3, 4) for ext in ("csv", "md")]
    return figs + tables + [
        "results/comparison.md",
        "results/comparison_headline.md",
        "results/disturbance_ratio.csv",
    ]
