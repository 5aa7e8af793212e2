"""The Monte Carlo study through the workflow: its rules, its shards, a cluster executor.

* the default run (the shared ``clean_run``) makes the study: the plants of the fixed seed,
  the contract table, the report section and the figures;
* the default run's study made again in two shards of its plants (not drawn again) through
  ``snakemake-executor-plugin-cluster-generic`` (each job submitted as a job script, run by a
  submit command in a bare environment) equals the default run's one local shard: the shard
  jobs are self-contained, and the results depend neither on the shard size nor on the
  executor (same seed, same plants, same metrics);
* bad input is rejected naming the key and the value, and stops Snakemake before any job;
* the SLURM profile names rules of the workflow and gives every job rule its resources.
"""

from __future__ import annotations

import json
import re

import pandas as pd
import pytest
import yaml

from replicate.arm.plant import sample_plants
from replicate.core.vocabulary import (
    ROBUSTNESS_FIGURES,
    ROBUSTNESS_METRICS,
    ROBUSTNESS_METRICS_TABLE,
    ROBUSTNESS_PLANTS,
    ROBUSTNESS_TABLES,
    RUNS,
    robustness_figure,
)
from replicate.simulation.outcome import OUTCOME_COLUMNS
from replicate.studies.robustness.study import shard_count
from tests.conftest import ROOT
from tests.workspace import copy_workflow, parse_time_error, run_snakemake

SHARDED = {"robustness": {"study": {"shard_size": 2}}}
"""The complete run's study (4 plants, tests.workspace.SMALL_STUDY) in two shards of two
plants, where the complete run made it in one shard of four."""

TARGETS = [ROBUSTNESS_METRICS_TABLE, *ROBUSTNESS_TABLES.values()]


def _tables(repo) -> dict:
    return {p: pd.read_parquet(repo / p) for p in [ROBUSTNESS_PLANTS, *TARGETS]}


@pytest.mark.slow
def test_the_default_run_makes_the_study(clean_run, arm):
    """The complete run's study (its configuration: the tests' run has 4 plants)."""
    from replicate.config import load_config

    config = load_config(clean_run)
    st = config["robustness"]["study"]
    plants = pd.read_parquet(clean_run / ROBUSTNESS_PLANTS)
    # the fixed seed: the rule's plants are the sampler's (same seed, same plants)
    pd.testing.assert_frame_equal(plants, sample_plants(config["robustness"], arm,
                                                        st["plants"], st["seed"]))
    assert plants.columns[0] == "plant"
    m = pd.read_parquet(clean_run / ROBUSTNESS_METRICS_TABLE)
    assert list(m.columns) == ["plant", "experiment", "controller", *ROBUSTNESS_METRICS,
                               *OUTCOME_COLUMNS]
    assert len(m) == st["plants"] * len(RUNS)
    assert set(zip(m["experiment"], m["controller"], strict=True)) == set(RUNS)
    assert m.loc[~m["diverged"], list(ROBUSTNESS_METRICS[1:])].notna().all().all()
    shards = sorted((clean_run / "logs" / "robustness" / "shard").glob("*.log"))
    assert [p.stem for p in shards] == [f"{i}-of-{shard_count(st)}"
                                        for i in range(1, shard_count(st) + 1)]
    report = (clean_run / "results" / "comparison.md").read_text()
    assert re.search(r"^## \d+\. Robustness over uncertain plants", report, re.M)
    assert "### What changes with plant error, and what does not" in report
    for name in ROBUSTNESS_FIGURES:
        assert all((clean_run / p).stat().st_size > 1000 for p in robustness_figure(name))


SUBMIT = """#!/bin/bash
# The cluster's submit command: record the job, start its script in the background in a bare
# environment (only PATH, HOME and the copy's package path) from another directory, and
# print a job id at once, as a batch system's submit command returns before the job runs
# (so that the two shard jobs run side by side); Snakemake sees the job end by the marker
# files that the job script writes.
grep -m1 '^# properties' "$1" >> {log}
(cd / && exec env -i PATH="$PATH" HOME="$HOME" PYTHONPATH="$PYTHONPATH" bash "$1") \\
  </dev/null >/dev/null 2>&1 &
echo "job-$!"
"""


def _submitted(log) -> list[tuple[str, str]]:
    out = []
    for line in log.read_text().splitlines():
        props = json.loads(line.split("=", 1)[1])
        out.append((props["rule"], props["wildcards"].get("scatteritem", "")))
    return sorted(out)


@pytest.mark.slow
def test_shards_through_a_cluster_executor_equal_one_local_shard(done_copy, clean_run,
                                                                 tmp_path):
    """The complete run's study, made again in two shards submitted through a cluster
    executor, equals the complete run's own: one local shard of the same four plants."""
    pytest.importorskip("snakemake_executor_plugin_cluster_generic")  # test extras
    sharded = tmp_path / "sharded.yaml"
    sharded.write_text(yaml.safe_dump(SHARDED))
    for path in TARGETS:  # the study's tables: made again, through the executor
        (done_copy / path).unlink()
    log, submit = tmp_path / "submitted.txt", tmp_path / "submit.sh"
    submit.write_text(SUBMIT.replace("{log}", str(log)))
    proc = run_snakemake(done_copy, *TARGETS, "--executor", "cluster-generic",
                         "--cluster-generic-submit-cmd", f"bash {submit}", "--jobs", "2",
                         # the jobs end within seconds: poll each second, not Snakemake's
                         # default 10 s (a 10 s wait at each level of the DAG)
                         "--seconds-between-status-checks", "1", "--configfile", sharded)
    assert proc.returncode == 0, proc.out[-4000:]
    # the same plants, resharded: the shard size is no parameter of the plants' job
    assert _submitted(log) == [("robustness_gather", ""), ("robustness_shard", "1-of-2"),
                               ("robustness_shard", "2-of-2")]
    assert ((done_copy / ROBUSTNESS_PLANTS).stat().st_mtime_ns
            == (clean_run / ROBUSTNESS_PLANTS).stat().st_mtime_ns)
    shard_logs = {p.stem: p.read_text() for p in
                  (done_copy / "logs" / "robustness" / "shard").glob("*-of-2.log")}
    assert "plants 0..1" in shard_logs["1-of-2"] and "plants 2..3" in shard_logs["2-of-2"]
    assert [p.stem for p in (clean_run / "logs" / "robustness" / "shard").glob("*.log")] \
        == ["1-of-1"]
    a, b = _tables(done_copy), _tables(clean_run)
    for path in a:
        pd.testing.assert_frame_equal(a[path], b[path], obj=path)
    assert len(a[ROBUSTNESS_METRICS_TABLE]) == 4 * len(RUNS)


BAD_STUDY_INPUT = {
    "shard_size_0": ({"robustness": {"study": {"shard_size": 0}}}, "shard_size", "0"),
    # zero inertia for a possible draw
    "zero_inertia": ({"robustness": {"parametric": {"I": {"distribution": "uniform",
                                                          "spread": 1.0}}}},
                     "robustness.parametric.I.spread", "1.0"),
    # a -120 % error: a negative mass
    "negative_mass": ({"robustness": {"parametric": {"m": {"distribution": "normal",
                                                           "spread": 0.4}}}},
                      "robustness.parametric.m.spread", "0.4"),
    "negative_payload": ({"robustness": {"payload": {"low_kg": -0.05}}}, "low_kg", "-0.05"),
    # an unknown item in a study
    "unknown_study_item": ({"robustness": {"study": {"item_studies": {"friction": ["colomb"]}}}},
                           "item_studies", "colomb"),
    "unknown_item": ({"robustness": {"gravity": {"enabled": True}}}, "robustness", "gravity"),
}


@pytest.mark.parametrize("case", sorted(BAD_STUDY_INPUT))
def test_bad_study_input_is_rejected_naming_key_and_value(fresh_copy, case):
    """The parse's checks (schema, then check_config) reject each bad study input with its
    key and value (in this process: tests.workspace.parse_time_error)."""
    bad, key, value = BAD_STUDY_INPUT[case]
    out = parse_time_error(fresh_copy, bad)
    assert key in out and value in out, out


@pytest.mark.slow
def test_bad_study_input_stops_before_any_job(tmp_path):
    """The check runs at parse time (common.smk: schema, then check_config): Snakemake
    stops with the key and the value, and no job has run (no results, no logs). One case
    through Snakemake (a start costs 1.5 s); every case in this process above."""
    bad, key, value = BAD_STUDY_INPUT["negative_mass"]
    repo = copy_workflow(ROOT, tmp_path / "repo")
    cfg = tmp_path / "bad.yaml"
    cfg.write_text(yaml.safe_dump(bad))
    proc = run_snakemake(repo, ROBUSTNESS_METRICS_TABLE, "--cores", "1", "--configfile", cfg)
    assert proc.returncode != 0
    assert key in proc.out and value in proc.out, proc.out[-3000:]
    assert not (repo / "results").exists() and not (repo / "logs").exists()
    assert "rule robustness_plants" not in proc.out


def _rules() -> tuple[set[str], set[str]]:
    """Every rule of the workflow, and the targets among them (rules without a job: no
    ``shell:``, ``run:`` or ``script:``, nothing but inputs)."""
    text = "\n".join(p.read_text() for p in sorted((ROOT / "workflow" / "rules").glob("*.smk")))
    text += "\n" + (ROOT / "Snakefile").read_text()
    rules = (set(re.findall(r"^rule (\w+):", text, re.M))
             | set(re.findall(r"^use rule \w+ as (\w+)", text, re.M)))
    bodies = re.split(r"^(?=rule \w+:|use rule |\S)", text, flags=re.M)
    targets = {m.group(1) for b in bodies if (m := re.match(r"rule (\w+):", b))
               and not re.search(r"^\s+(shell|run|script|notebook|wrapper):", b, re.M)}
    return rules, targets


def test_the_slurm_profile_gives_every_job_rule_its_resources():
    prof = yaml.safe_load((ROOT / "profiles" / "slurm" / "config.yaml").read_text())
    assert prof["executor"] == "slurm"
    rules, targets = _rules()
    assert {"all", "all_figures", "sensitivity"} <= targets  # rules without a job of their own
    assert not targets & {"robustness_shard", "simulate", "sens_simulate", "l2gain_design"}
    assert set(prof["set-resources"]) == rules - targets
    known = {"runtime", "mem_mb", "cpus_per_task", "slurm_partition", "slurm_account"}
    for rule, res in prof["set-resources"].items():
        assert set(res) <= known and res["runtime"] > 0 and res["mem_mb"] > 0, rule
    large = yaml.safe_load((ROOT / "profiles" / "slurm" / "large_study.yaml").read_text())
    assert 10_000 <= large["robustness"]["study"]["plants"] <= 100_000


@pytest.mark.slow
def test_the_large_study_plans_its_shards(fresh_copy):
    """A dry run of the large study with the SLURM profile: one job per shard."""
    pytest.importorskip("snakemake_executor_plugin_slurm")
    large = yaml.safe_load((ROOT / "profiles" / "slurm" / "large_study.yaml").read_text())
    proc = run_snakemake(fresh_copy, ROBUSTNESS_METRICS_TABLE, "-n", "--profile",
                         "profiles/slurm", "--configfile", "profiles/slurm/large_study.yaml")
    assert proc.returncode == 0, proc.out[-3000:]
    n = shard_count(large["robustness"]["study"])
    assert re.search(rf"^robustness_shard\s+{n}$", proc.out, re.M), proc.out[-3000:]
