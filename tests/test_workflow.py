"""The Snakemake workflow: bad configuration, failing rules, interruption, reruns, determinism.

Every test works on a temporary copy of the repository's workflow files (Snakefile,
workflow/, config/, data/, docs/, README.md) *and of the package's sources* (src/), which
the copy's Snakemake and jobs import (``PYTHONPATH``, :mod:`tests.workspace`); a test can
edit a module of the copy and see which jobs rerun. One complete clean run (session
fixture ``clean_run``) is shared by the rerun, report, regression, failure and
interruption tests (and by tests/test_readme.py); the interrupted-and-resumed runs of a few
targets are compared with it (two independent runs of a job give the same results).

The fast tests (bad configurations, in this process and a few through ``snakemake -n``;
``--lint``) need no run; the others are marked ``slow`` (the complete workflow takes about
half a minute on 2 cores).
"""

from __future__ import annotations

import base64
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml

from replicate.core import io
from replicate.core import vocabulary as V
from replicate.core.vocabulary import l2gain_outputs, robustness_outputs
from tests.workspace import copy_workflow, parse_time_error, run_snakemake, workflow_env

ROOT = Path(__file__).resolve().parents[1]
RUN_TIMEOUT = 900  # s, one complete run (about 2 min expected)


# --- helpers -----------------------------------------------------------------------------
def copy_repo(dst: Path) -> Path:
    """Copy the workflow's files (not results, logs, figures or .snakemake) to ``dst``."""
    return copy_workflow(ROOT, dst)


env_for = workflow_env


def smk(repo: Path, *args, timeout: float = RUN_TIMEOUT) -> subprocess.CompletedProcess:
    """Run ``python -m snakemake ARGS`` in ``repo``; stdout and stderr merged in .out."""
    return run_snakemake(repo, *args, timeout=timeout)


def override(tmp_path: Path, cfg: dict, name: str = "override.yaml") -> Path:
    """A config file merged over config/config.yaml by ``--configfile``."""
    path = tmp_path / name
    path.write_text(yaml.safe_dump(cfg))
    return path


JOB = re.compile(r"^(?:local)?rule (\w+):\n((?:    .*\n)*)", re.M)


def planned_jobs(out: str) -> list[tuple[str, tuple[str, ...]]]:
    """(rule, outputs) of each job of a ``snakemake -n`` listing."""
    jobs = []
    for m in JOB.finditer(out):
        outputs: tuple[str, ...] = ()
        for line in m.group(2).splitlines():
            if line.strip().startswith("output:"):
                outputs = tuple(s.strip() for s in line.split(":", 1)[1].split(","))
        jobs.append((m.group(1), outputs))
    return jobs


def planned_outputs(out: str) -> set[str]:
    return {f for _, outs in planned_jobs(out) for f in outs}


def dry_run(repo: Path, *args) -> subprocess.CompletedProcess:
    proc = smk(repo, "-n", "--cores", "2", *args, timeout=300)
    assert proc.returncode == 0, proc.out[-3000:]
    return proc


def result_files(repo: Path) -> set[str]:
    return {str(p.relative_to(repo)) for d in ("results", "figures") if (repo / d).is_dir()
            for p in (repo / d).rglob("*") if p.is_file()}


def leftover_temp_files(repo: Path) -> list[str]:
    """Temporary files of replicate.core.io.atomic_write (``.<name>.<random>.tmp``)."""
    return sorted(str(p.relative_to(repo)) for d in ("results", "figures")
                  if (repo / d).is_dir() for p in (repo / d).rglob(".*.tmp"))


def _close(a, b, what: str, atol: float = 1e-12) -> None:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, f"{what}: shapes {a.shape} != {b.shape}"
    bad = np.abs(a - b) > atol * np.maximum(1.0, np.abs(a))
    assert not bad.any(), f"{what}: {int(bad.sum())} entries differ by more than {atol}"


def assert_same_file(a: Path, b: Path, rel: str) -> None:
    """Byte-identical CSV and Markdown; gains and trajectories within 1e-12 (figures are
    compared by existence only: their files carry a creation date)."""
    if rel.endswith(".csv") or rel.endswith(".md"):
        assert (a / rel).read_bytes() == (b / rel).read_bytes(), f"{rel} differs"
    elif rel.startswith("results/gains/"):
        ga, _ = io.read_gains(a / rel)
        gb, _ = io.read_gains(b / rel)
        assert sorted(ga) == sorted(gb), rel
        for name in ga:
            _close(ga[name], gb[name], f"{rel}:{name}")
    elif rel.startswith("results/trajectories/"):
        fa, ma = io.read_trajectory(a / rel)
        fb, mb = io.read_trajectory(b / rel)
        assert list(fa.columns) == list(fb.columns), rel
        assert len(fa) == len(fb), rel
        for col in fa.columns:
            if fa[col].dtype.kind in "fiub":
                _close(fa[col], fb[col], f"{rel}:{col}")
            else:
                assert fa[col].tolist() == fb[col].tolist(), f"{rel}:{col}"
        assert ma["events"] == mb["events"], rel


def assert_same_subset(full: Path, part: Path) -> None:
    """Every result file of ``part`` exists in ``full`` with the same content."""
    files = result_files(part)
    assert files and files <= result_files(full)
    for rel in sorted(files):
        assert_same_file(full, part, rel)


def final_outputs(repo: Path) -> list[str]:
    """``rule all``'s inputs, from the workflow's own listing of a forced dry run."""
    proc = dry_run(repo, "--forceall")
    m = re.search(r"^(?:local)?rule all:\n    input: (.*)$", proc.out, re.M)
    assert m, proc.out[-2000:]
    return [s.strip() for s in m.group(1).split(",")]


# --- fixtures ----------------------------------------------------------------------------
# --- bad configuration stops the DAG before any job ---------------------------------------
TABLE1 = (ROOT / "data" / "uarm2_parameters.csv").read_text()

BAD_CONFIGS = {
    # unknown configuration strings (schema)
    "plant_kind": ({"plant": {"kind": "rubber"}}, None, ["'rubber' is not one of",
                                                         "nominal", "plant"]),
    "partition_string": ({"quasi_lpv": {"AAA": {"scheduling": ["q4_err", "q3_err"]}}}, None,
                         ["'q4_err' is not one of", "scheduling"]),
    # semantic rules (replicate.config.check_config)
    "negative_inertia": ({"model": {"parameters": "data/bad_table1.csv"}},
                         ("data/bad_table1.csv", TABLE1.replace("0.0153", "-0.0153")),
                         ["config key 'model.parameters' = 'data/bad_table1.csv'",
                          "I[1] = -0.0153: must be > 0"]),
    "negative_mass": ({"model": {"parameters": "data/bad_table1.csv"}},
                      ("data/bad_table1.csv", TABLE1.replace("0.625", "-0.625")),
                      ["'model.parameters'", "m[3] = -0.625: must be > 0"]),
    "non_stochastic_P": ({"markov": {"transition": "data/bad_P.csv"}},
                         ("data/bad_P.csv", "0.5,0.5\n0.3,0.6\n"),
                         ["config key 'markov.transition' row 2 = 0.9",
                          "rule 'each row sums to 1'"]),
    "R_not_below_gamma2": ({"game_theory": {"APA_l": {"R": 3.61}}}, None,
                           ["config key 'game_theory.APA_l.R' = 3.61", "rule 'R < gamma^2 I'",
                            "gamma = 1.9"]),
    "inverted_box": ({"quasi_lpv": {"APA_u": {"box_deg": [[30.0, -30.0], [-30.0, 30.0]]}}},
                     None, ["config key 'quasi_lpv.APA_u.box_deg[0]' = [30.0, -30.0]",
                            "lower bound < upper bound"]),
    "empty_box": ({"quasi_lpv": {"AAA": {"box_deg": []}}}, None,
                  ["box_deg", "[]"]),
    "degenerate_box": ({"quasi_lpv": {"APA_l": {"box_deg": [[-30.0, 30.0], [5.0, 5.0]]}}},
                       None, ["'quasi_lpv.APA_l.box_deg[1]' = [5.0, 5.0]",
                              "the box is empty or inverted"]),
    "L_below_2": ({"quasi_lpv": {"APA_l": {"L": 1}}}, None,
                  [("config key 'quasi_lpv.APA_l.L' = 1: rule 'L >= 2",  # check_config
                    "1 is less than the minimum of 2\n"),  # or the schema
                   ("'quasi_lpv.APA_l.L'", "On instance['quasi_lpv']['APA_l']['L']")]),
    "Ts_not_dividing": ({"experiments": {"underactuated": {"t_end_s": 8.0025}}}, None,
                        ["config key 'simulation.Ts' = 0.005",
                         "divides experiments.underactuated.t_end_s = 8.0025"]),
    "markov_Ts_not_dividing": ({"markov": {"Ts": 0.03}, "experiments": {"markov_fault":
                                                                        {"Ts": 0.03}}}, None,
                               ["'experiments.markov_fault.Ts' = 0.03",
                                "the sampling period divides"]),
    "verdicts_unknown_reading": ({"verdicts": {"quasi_lpv_readings": ["radians"]}}, None,
                                 ["config key 'verdicts.quasi_lpv_readings[0]' = 'radians'",
                                  "one of ['literal'"]),
    "missing_reference_dir": ({"compare": {"reference_dir": "data/no_such_reference"}}, None,
                              ["'compare.reference_dir' = 'data/no_such_reference'",
                               "an existing folder"]),
}


def _assert_names(out: str, expected) -> None:
    for text in expected:  # a string, or a tuple of alternatives (schema or check_config)
        alternatives = text if isinstance(text, tuple) else (text,)
        assert any(a in out for a in alternatives), f"{text!r} not in:\n{out[-3000:]}"


@pytest.mark.parametrize("case", sorted(BAD_CONFIGS))
def test_bad_config_is_rejected_naming_key_value_and_rule(fresh_copy, case):
    """The parse's two checks (schema, then check_config) reject each bad configuration
    with its key, value and rule (in this process: tests.workspace.parse_time_error)."""
    cfg, data_file, expected = BAD_CONFIGS[case]
    if data_file:
        (fresh_copy / data_file[0]).write_text(data_file[1])
    _assert_names(parse_time_error(fresh_copy, cfg), expected)


THROUGH_SNAKEMAKE = ("plant_kind", "negative_inertia", "Ts_not_dividing")
"""Bad configurations also given to Snakemake itself: one the schema rejects, one that
check_config rejects in the data file it names, one in a relation between two keys (a
Snakemake start costs 1.5 s: the others are checked in this process, as above)."""


@pytest.mark.parametrize("case", THROUGH_SNAKEMAKE)
def test_bad_config_fails_at_dag_build(fresh_copy, tmp_path, case):
    """``snakemake -n`` stops before scheduling any job, naming key, value and rule."""
    cfg, data_file, expected = BAD_CONFIGS[case]
    if data_file:
        (fresh_copy / data_file[0]).write_text(data_file[1])
    proc = smk(fresh_copy, "-n", "--cores", "2", "--configfile", override(tmp_path, cfg),
               timeout=300)
    assert proc.returncode != 0, proc.out[-2000:]
    _assert_names(proc.out, expected)
    assert "Job stats" not in proc.out  # no DAG was built, so nothing ran
    assert not (fresh_copy / "results").exists() and not (fresh_copy / "logs").exists()


def test_missing_reference_table_fails_at_dag_build(tmp_path):
    repo = copy_repo(tmp_path / "repo")
    (repo / "data" / "reference" / "claims.csv").unlink()
    proc = smk(repo, "-n", "--cores", "2", timeout=300)
    assert proc.returncode != 0
    # replicate.config.check_config looks at the reference folder before the DAG is built
    assert "'compare.reference_dir'" in proc.out and "claims.csv" in proc.out
    assert "reference table missing" in proc.out


def test_shipped_config_dry_run_lists_every_rule(fresh_copy):
    """The control case of the tests above: the shipped configuration builds a DAG."""
    proc = dry_run(fresh_copy)
    rules = {r for r, _ in planned_jobs(proc.out)}
    for rule in ("game_theory_gains", "quasi_lpv_gains", "markov_gains", "simulate",
                 "figure", "table1", "table2", "table3", "table4", "compare", "all"):
        assert rule in rules, sorted(rules)


def test_lint_is_clean(fresh_copy):
    """``snakemake --lint`` finds nothing (every rule has a log, named outputs and a
    ``conda:`` environment, workflow/envs/replicate.yaml, used only with --use-conda)."""
    proc = smk(fresh_copy, "--lint", timeout=300)
    assert "Traceback" not in proc.out, proc.out[-3000:]
    lints = re.findall(r"^Lints for (.+?)\):\n    \* (.+?):?$", proc.out, re.M)
    assert lints == [], lints
    assert proc.returncode == 0, proc.out[-2000:]


def test_rules_write_key_file_arguments_with_the_one_helper():
    """Every rule passes ``KEY=FILE`` arguments through ``key_file_args`` (shell-quoted, the
    counterpart of ``commands.common.key_files``): no rule file joins ``k=v`` by hand."""
    by_hand = re.compile(r"""f["'][^"']*\{[^}]+\}=\{[^}]+\}""")
    found = {f.name: by_hand.findall(f.read_text(encoding="utf-8"))
             for f in sorted((ROOT / "workflow" / "rules").glob("*.smk"))}
    assert not any(found.values()), found
    assert "key_file_args" in (ROOT / "workflow" / "rules" / "common.smk").read_text()


# --- a complete run ---------------------------------------------------------------------------
@pytest.mark.slow
def test_clean_run_is_complete_and_leaves_no_temp_files(clean_run):
    missing = [f for f in final_outputs(clean_run) if not (clean_run / f).is_file()]
    assert missing == []
    assert leftover_temp_files(clean_run) == []
    for rel in sorted(result_files(clean_run)):
        if rel.endswith(".parquet"):
            reader = io.read_gains if "/gains/" in rel else io.read_trajectory
            if rel.startswith(("results/l2gain/", "results/robustness/")):  # not trajectories
                import pandas as pd

                reader = pd.read_parquet
            reader(clean_run / rel)  # every stored file is complete and readable


@pytest.mark.slow
def test_noop_rerun_schedules_nothing(clean_run):
    proc = dry_run(clean_run)
    assert planned_jobs(proc.out) == []
    assert "Nothing to be done" in proc.out


# --- incremental reruns (issue 6) ---------------------------------------------------------------
def _figs(*numbers: int) -> set[str]:
    return {f"figures/fig{n:02d}.{ext}" for n in numbers for ext in ("pdf", "png")}


@pytest.mark.slow
def test_figure_option_reruns_only_that_figure(clean_run, tmp_path):
    proc = dry_run(clean_run, "--configfile",
                   override(tmp_path, {"figures": {"fig10": {"title": "x"}}}))
    jobs = planned_jobs(proc.out)
    assert sorted(r for r, _ in jobs) == ["all", "figure"]
    assert planned_outputs(proc.out) == _figs(10)
    assert "Params have changed since last execution" in proc.out


@pytest.mark.slow
def test_figure_style_reruns_every_figure_and_nothing_else(clean_run, tmp_path):
    proc = dry_run(clean_run, "--configfile",
                   override(tmp_path, {"figures": {"style": {"dpi": 151}}}))
    l2gain_figure = {p for p in l2gain_outputs() if p.startswith("figures/")}  # same style
    robustness = {p for p in _robustness(clean_run) if p.startswith("figures/")}
    assert planned_outputs(proc.out) == _figs(*range(2, 22)) | l2gain_figure | robustness


@pytest.mark.slow
def test_controller_weight_reruns_its_synthesis_and_downstream_only(clean_run, tmp_path):
    """game_theory.AAA.Q2: the AAA design and everything that reads its gains."""
    proc = dry_run(clean_run, "--configfile",
                   override(tmp_path, {"game_theory": {"AAA": {"Q2": 2.5}}}))
    expected = {
        "results/gains/game_theory/AAA.parquet",
        # experiments whose runs use the AAA phase with the game-theory controller
        "results/trajectories/fully_actuated/game_theory.parquet",
        "results/trajectories/fault_no_brakes/game_theory.parquet",
        "results/trajectories/fault_brakes/game_theory.parquet",
        "results/disturbance_ratio.csv",
        *_figs(4, 5, 12, 13, 16, 17),
        "results/tables/table2.csv", "results/tables/table2.md",
        "results/tables/table4.csv", "results/tables/table4.md",
        # the Markov readings' VII-C claims compare with the fault runs (A-MJ-12)
        "results/tables/markov_readings.csv", "results/tables/markov_readings.md",
        "results/markov_readings/section.md",
        "results/comparison.md", "results/comparison_headline.md",
        *l2gain_outputs("game_theory", "AAA"),  # the L2-gain check of that design
        *_robustness(clean_run),  # the Monte Carlo study runs every design on every plant
    }
    got = planned_outputs(proc.out)
    assert got == expected, (sorted(got - expected), sorted(expected - got))
    reasons = re.findall(r"rule game_theory_gains:\n(?:    .*\n)*?    reason: (.*)", proc.out)
    assert len(reasons) == 1 and reasons[0].startswith("Params have changed since last execution")
    assert '"Q2": 2.0' in reasons[0] and '"Q2": 2.5' in reasons[0]


def _robustness(repo: Path) -> set[str]:
    """The Monte Carlo study's files downstream of the designs (its shards as configured)."""
    from replicate.config import load_config
    from replicate.studies.robustness.study import shard_count

    return robustness_outputs(shard_count(load_config(repo)["robustness"]["study"]))


def _markov_readings_outputs(repo: Path, names=None) -> set[str]:
    """Gains, LMI checks and runs of the Markov readings (A-MJ-12; all, or ``names``), and
    the readings table and section that gather them."""
    from replicate.config import load_config
    from replicate.studies.markov_readings import readings as MR

    mk = load_config(repo)["markov"]
    names = MR.reading_names(mk) if names is None else names
    out = {f for r in names for f in (MR.gains_file(mk, r), MR.lmi_file(r),
                                      MR.trajectory_file(mk, r))}
    return out | set(V.MARKOV_READINGS_TABLE) | {V.MARKOV_READINGS_SECTION}


@pytest.mark.slow
def test_markov_setting_reruns_markov_chain_only(clean_run, tmp_path):
    """A base setting of the Markov design reruns every reading that inherits it."""
    proc = dry_run(clean_run, "--configfile",
                   override(tmp_path, {"markov": {"gamma_bisection_tol": 0.02}}))
    expected = _markov_readings_outputs(clean_run) | {"results/gains/markov/uarm2.parquet",
                "results/trajectories/markov_fault/markovian.parquet",
                *_figs(18, 19, 20, 21),
                "results/tables/table3.csv", "results/tables/table3.md",
                "results/tables/table4.csv", "results/tables/table4.md",
                "results/comparison.md", "results/comparison_headline.md",
                *l2gain_outputs("markovian"), *_robustness(clean_run)}
    got = planned_outputs(proc.out)
    assert got == expected, (sorted(got - expected), sorted(expected - got))


@pytest.mark.slow
def test_changed_table_one_data_reruns_everything_that_uses_the_model(done_copy):
    """Table I (data/uarm2_parameters.csv) feeds the plant, every controller model and
    every simulation; only the game-theory gains (closed form in the weights) do not
    depend on it."""
    path = done_copy / "data" / "uarm2_parameters.csv"
    path.write_text(path.read_text().replace("0.28", "0.29"))  # F_1
    got = planned_outputs(dry_run(done_copy).out)
    everything = set(final_outputs(done_copy)) | {
        str(p.relative_to(done_copy)) for p in (done_copy / "results").rglob("*.parquet")}
    everything |= {"results/comparison_headline.md"} if (
        done_copy / "results/comparison_headline.md").exists() else set()
    expected = {f for f in everything if not f.startswith("results/gains/game_theory/")}
    # Markov readings (A-MJ-12): every run uses the plant, but a reading whose design model
    # is another arm file keeps its gains and its LMI check
    from replicate.config import load_config
    from replicate.studies.markov_readings import readings as MR

    cfg = load_config(done_copy)
    mk, arm = cfg["markov"], cfg["model"]["parameters"]
    own = [r for r in MR.reading_names(mk) if MR.resolve(mk, r)["design_parameters"] != arm]
    expected = (expected - {MR.gains_file(mk, r) for r in own}) | _markov_readings_outputs(
        done_copy, [r for r in MR.reading_names(mk) if r not in own])
    expected |= l2gain_outputs()  # every L2-gain check simulates the plant or reads its gains
    # the quasi-LPV envelope check evaluates A(rho) of the model on the runs (A-QLPV-14)
    expected |= {V.QUASI_LPV_ENVELOPE_TABLE, V.QUASI_LPV_ENVELOPE_SECTION}
    assert got == expected, ("not rerun although they use the model: "
                             f"{sorted(expected - got)}; rerun needlessly: "
                             f"{sorted(got - expected)}")


# --- code-driven reruns and the interpreter -----------------------------------------------------
GAME_THEORY_DOWNSTREAM = {
    *(f"results/gains/game_theory/{p}.parquet" for p in ("AAA", "APA_u", "APA_l")),
    *(f"results/trajectories/{e}/game_theory.parquet"
      for e in ("fully_actuated", "underactuated", "fault_no_brakes", "fault_brakes")),
    "results/disturbance_ratio.csv",
    *_figs(4, 5, 8, 9, 12, 13, 16, 17),
    "results/tables/table2.csv", "results/tables/table2.md",
    "results/tables/table4.csv", "results/tables/table4.md",
    # the Markov readings' VII-C claims compare with the fault runs (A-MJ-12)
    "results/tables/markov_readings.csv", "results/tables/markov_readings.md",
    "results/markov_readings/section.md",
    "results/comparison.md", "results/comparison_headline.md",
    *l2gain_outputs("game_theory"),  # the L2-gain checks of the game-theory designs
}
"""What depends on the game-theory controller module (written out, not derived)."""


@pytest.mark.slow
def test_editing_a_controller_module_reruns_exactly_its_jobs(done_copy):
    """A change to controllers/game_theory.py reruns its syntheses, its runs and what reads
    them -- and nothing of quasi-LPV or Markov (their jobs do not import it)."""
    module = done_copy / "src" / "replicate" / "controllers" / "game_theory.py"
    module.write_text(module.read_text() + "\n# edited by the test\n")
    proc = dry_run(done_copy)
    got = planned_outputs(proc.out)
    expected = GAME_THEORY_DOWNSTREAM | _robustness(done_copy)  # the study runs every design
    assert got == expected, (sorted(got - expected), sorted(expected - got))
    reasons = re.findall(r"rule game_theory_gains:\n(?:    .*\n)*?    reason: (.*)", proc.out)
    assert reasons and all("src/replicate/controllers/game_theory.py" in r for r in reasons)


@pytest.mark.slow
def test_editing_the_report_module_reruns_only_the_report(done_copy):
    module = done_copy / "src" / "replicate" / "paper" / "report.py"
    module.write_text(module.read_text() + "\n# edited by the test\n")
    assert planned_outputs(dry_run(done_copy).out) == {"results/comparison.md",
                                                        "results/comparison_headline.md"}


def test_rules_use_the_interpreter_that_runs_snakemake(tmp_path):
    """The jobs' ``python`` is the interpreter of the Snakemake run (the Quick start's
    virtual environment), even when another ``python`` comes first on the PATH."""
    repo = copy_repo(tmp_path / "repo")
    decoy = tmp_path / "decoy"
    decoy.mkdir()
    (decoy / "python").write_text("#!/bin/sh\necho 'decoy python called' >&2\nexit 3\n")
    (decoy / "python").chmod(0o755)
    env = workflow_env(repo)
    env["PATH"] = os.pathsep.join([str(decoy), "/usr/bin", "/bin"])
    proc = subprocess.run([sys.executable, "-m", "snakemake", "--cores", "1",
                           "results/tables/table1.csv"], cwd=repo, env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-3000:]
    assert "decoy python called" not in (repo / "logs/table1/table1.log").read_text()
    assert (repo / "results/tables/table1.csv").is_file()


# --- failing rules ----------------------------------------------------------------------------
@pytest.mark.slow
def test_failing_synthesis_leaves_no_output_and_keep_going_finishes_the_rest(done_copy,
                                                                             tmp_path):
    """A Riccati iteration cap of 1 fails markov_gains; the independent Table I still runs.

    Setting: the complete run with Tables I and III deleted (Table I is independent work,
    Table III needs the Markov gains) and markov.riccati_max_iter = 1; the run asks for
    the two tables (the whole workflow would also start the Markov readings' four designs,
    which fail in the same way: 5 s more, issue 24).
    """
    tables = [f"results/tables/table{n}.{ext}" for n in (1, 3) for ext in ("csv", "md")]
    for rel in tables:
        (done_copy / rel).unlink()
    cfg = override(tmp_path, {"markov": {"riccati_max_iter": 1}})
    proc = smk(done_copy, *tables, "--cores", "2", "--keep-going", "--configfile", cfg)
    assert proc.returncode != 0
    log = (done_copy / "logs/markov_gains.log").read_text()
    assert "error: Markov H-infinity synthesis: status 'max_iter' after 1 iterations at " \
           "gamma = gamma_max = 1000" in log, log
    assert "'max_iter': 1" in log  # the settings
    assert not (done_copy / "results/gains/markov/uarm2.parquet").exists()
    assert leftover_temp_files(done_copy) == []
    # the independent branch was completed ...
    assert (done_copy / "results/tables/table1.csv").is_file()
    # ... and only the jobs that need the Markov gains are left
    left = planned_outputs(dry_run(done_copy, "--configfile", cfg).out)
    assert left == _markov_readings_outputs(done_copy) | {"results/gains/markov/uarm2.parquet",
                    "results/trajectories/markov_fault/markovian.parquet",
                    *_figs(18, 19, 20, 21),
                    "results/tables/table3.csv", "results/tables/table3.md",
                    "results/tables/table4.csv", "results/tables/table4.md",
                    "results/comparison.md", "results/comparison_headline.md",
                    *l2gain_outputs("markovian"), *_robustness(done_copy)}


@pytest.mark.slow
def test_malformed_reference_table_fails_compare_only(done_copy):
    """A broken data/reference table is an input of compare: the rule fails, no report."""
    import csv

    table = done_copy / "data/reference/table4_energy.csv"
    with open(table, newline="") as fh:
        rows = list(csv.reader(fh))
    rows[1][rows[0].index("energy_Nms")] = "lots"
    with open(table, "w", newline="") as fh:
        csv.writer(fh).writerows(rows)
    proc = smk(done_copy, "--cores", "2", "--keep-going")
    assert proc.returncode != 0
    failed = set(re.findall(r"Error in rule (\w+):", proc.out))
    # the Markov readings table compares with Table IV's energy too (A-MJ-12)
    # so does the robustness section (the paper's values beside the plants' ranges)
    assert failed and failed <= {"table4", "compare", "markov_readings_table",
                                 "robustness_report"}, failed
    for rule in failed:
        log = {"table4": "logs/table4/table4.log", "compare": "logs/compare/compare.log",
               "markov_readings_table": "logs/markov_readings_table.log",
               "robustness_report": "logs/robustness/report.log"}[rule]
        text = (done_copy / log).read_text()
        assert "error: " in text and "table4_energy.csv" in text and "'lots'" in text, text
    for rule in failed:
        out = {"table4": "results/tables/table4.csv", "compare": "results/comparison.md",
               "markov_readings_table": "results/tables/markov_readings.csv",
               "robustness_report": "results/robustness/section.md"}[rule]
        assert not (done_copy / out).exists()
    assert leftover_temp_files(done_copy) == []


# --- interruption -------------------------------------------------------------------------------
def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _incomplete_markers(repo: Path) -> list[Path]:
    d = repo / ".snakemake" / "incomplete"
    return list(d.iterdir()) if d.is_dir() else []


# Each signal interrupts a run of a few targets while a job is inside a solve, and a plain
# rerun completes it; the resumed run is a second, independent run of its jobs, so comparing
# it with the clean run also checks that two runs give identical results. SIGINT (a user's
# Ctrl-C) interrupts a run with one job of each kind -- a design of each controller, a
# simulation, a figure and a table -- while the quasi-LPV APA_u design, the longest of these
# jobs, is inside its interior-point solve (the other jobs, which do not need its gains, run
# on the second core meanwhile; the rerun makes those the signal found waiting or running);
# SIGTERM (a batch system's or CI's cancellation) interrupts the same design once the
# game-theory synthesis beside it has ended, when Snakemake has nothing left to schedule
# (SNAKEMAKE_SIGTERM_RACE). Each signal is sent once a job has ended and the set of running
# jobs has not changed for a second. (Interrupting the complete workflow, as before, cost a
# second complete run; the AAA design, three times as long as APA_u's, or targets
# downstream of a design, made the rerun wait for it; signalling later in the design, after
# more jobs beside it, cost its solve time twice: the suite's budget, issue 24.)
SNAKEMAKE_SIGTERM_RACE = (
    "Snakemake 9.27's SIGTERM handler (scheduling/job_scheduler.py, exit_gracefully) takes "
    "the scheduler's non-reentrant lock, which the main thread holds while it registers "
    "finished jobs and selects the next ones: a SIGTERM then hangs Snakemake for good "
    "(benchmarks/snakemake_sigterm_race.py reproduces it; docs/assumptions.md, A-REL-3). "
    "The test signals once the running jobs and the outputs have not changed for a second, "
    "when only a long job runs.")
"""Why the interruption test waits before it signals: with a signal 0.2-0.5 s after a job's
output appeared, Snakemake hung in about one SIGTERM run in five (the job's exit and its
registration under the lock take that long on a loaded machine)."""

INTERRUPTED = {signal.SIGINT: ((
    "results/gains/game_theory/AAA.parquet", "results/gains/markov/uarm2.parquet",
    "results/gains/quasi_lpv/APA_u.parquet",
    "results/trajectories/fully_actuated/game_theory.parquet", "figures/fig04.pdf",
    "results/tables/table1.csv"), 1), signal.SIGTERM: ((
    "results/gains/game_theory/AAA.parquet", "results/gains/quasi_lpv/APA_u.parquet"), 1)}
"""Each signal's targets, and how many of their outputs (parquet files) exist when it is
sent (with the quasi-LPV APA_u design still running)."""


@pytest.mark.slow
@pytest.mark.parametrize("sig", list(INTERRUPTED), ids=["SIGINT", "SIGTERM"])
def test_interrupted_run_resumes_with_plain_rerun(clean_run, tmp_path, sig):
    """Kill snakemake (and its jobs) mid-run; a plain ``snakemake --cores 2`` completes."""
    targets, min_done = INTERRUPTED[sig]
    repo = copy_repo(tmp_path / "repo")
    # SIGINT as a terminal's Ctrl-C finds it: a shell that starts pytest in the background
    # (`cmd &` without job control) leaves SIGINT ignored, and an ignored signal is inherited
    # across exec, so snakemake would never see it; the child restores the default first
    proc = subprocess.Popen([sys.executable, "-m", "snakemake", "--cores", "2", *targets],
                            cwd=repo, env=env_for(repo), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True,
                            preexec_fn=_default_sigint)
    try:
        deadline = time.monotonic() + RUN_TIMEOUT
        seen, quiet_since = None, time.monotonic()
        while time.monotonic() < deadline and proc.poll() is None:
            done = [p for p in (repo / "results").rglob("*.parquet")] if (
                repo / "results").is_dir() else []
            state = (len(done), sorted(p.name for p in _incomplete_markers(repo)))
            if state != seen:
                seen, quiet_since = state, time.monotonic()
            # a second after the last output appeared and the last job ended, with the
            # running jobs unchanged since (SNAKEMAKE_SIGTERM_RACE): not while Snakemake
            # registers a job and selects the next
            if (len(done) >= min_done and state[1]
                    and time.monotonic() - quiet_since >= 1.0):
                break
            time.sleep(0.05)
        assert proc.poll() is None, "the run finished before it could be interrupted"
        running = sorted(base64.b64decode(p.name).decode() for p in _incomplete_markers(repo))
        os.killpg(proc.pid, sig)
        t_signal = time.monotonic()
        try:
            out, _ = proc.communicate(timeout=120)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            out, _ = proc.communicate()
            pytest.fail(f"snakemake did not exit within 120 s after {sig.name} "
                        f"(incomplete outputs when signalled: {running}; see "
                        f"SNAKEMAKE_SIGTERM_RACE: {SNAKEMAKE_SIGTERM_RACE}); its output:\n"
                        + out[-4000:])
        print(f"{sig.name}: exited {time.monotonic() - t_signal:.1f} s after the signal; "
              f"incomplete outputs when signalled: {running}")
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode != 0, out[-2000:]
    # what is there is complete (atomic writes), the killed jobs' outputs are gone
    for p in (repo / "results").rglob("*.parquet"):
        if "/gains/" in str(p):
            io.read_gains(p)
        elif "/trajectories/" in str(p):
            io.read_trajectory(p)
        else:  # the studies' tables (robustness, L2 gains): complete parquet files
            pq.ParquetFile(p).read()
    assert leftover_temp_files(repo) == []
    # the Quick start command, with no --rerun-incomplete on the command line
    rerun = smk(repo, "--cores", "2", *targets)
    assert "IncompleteFilesException" not in rerun.out, (
        "a plain `snakemake --cores 2` refuses to resume after the interruption; the "
        "workflow needs `rerun-incomplete: true` in profiles/default/config.yaml\n"
        + rerun.out[-1500:])
    assert rerun.returncode == 0, rerun.out[-5000:]
    assert_same_subset(clean_run, repo)
    assert set(targets) <= result_files(repo)
    assert planned_jobs(dry_run(repo, *targets).out) == []
