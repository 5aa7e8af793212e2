"""The Monte Carlo study through the workflow: its rules, its shards, a cluster executor.

* the default run (the shared ``clean_run``) makes the study: the plants of the fixed seed,
  the contract table, the report section and the figures;
* a small sharded study through ``snakemake-executor-plugin-cluster-generic`` (each job
  submitted as a job script, run by a submit command in a bare environment) equals the same
  study run locally as one shard: the shard jobs are self-contained, and the results depend
  neither on the shard size nor on the executor (same seed, same plants, same metrics);
* bad input stops Snakemake before any job, naming the key and the value;
* the SLURM profile names rules of the workflow and gives every job rule its resources.
"""

from __future__ import annotations

import json
import re
import shutil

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
from tests.batch_gains import SHORT
from tests.conftest import ROOT
from tests.workspace import copy_workflow, run_snakemake

SMALL = {"robustness": {"study": {"plants": 4, "shard_size": 2, "item_plants": 2}},
         "experiments": {"fully_actuated": {"t_end_s": 2.5},
                         "underactuated": SHORT["underactuated"]}}
"""A small study (4 plants, 2 shards) on shorter runs (the fault runs keep the 10 s that the
sensitivity registry, docs/choices.yaml, states as their default)."""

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
# The cluster's submit command: record the job, then run its script now, in a bare
# environment (only PATH, HOME and the copy's package path) from another directory.
grep -m1 '^# properties' "$1" >> {log}
cd / && exec env -i PATH="$PATH" HOME="$HOME" PYTHONPATH="$PYTHONPATH" bash "$1"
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
    pytest.importorskip("snakemake_executor_plugin_cluster_generic")  # test extras
    small = tmp_path / "small.yaml"
    small.write_text(yaml.safe_dump(SMALL))
    log, submit = tmp_path / "submitted.txt", tmp_path / "submit.sh"
    submit.write_text(SUBMIT.replace("{log}", str(log)))
    proc = run_snakemake(done_copy, *TARGETS, "--executor", "cluster-generic",
                         "--cluster-generic-submit-cmd", f"bash {submit}", "--jobs", "2",
                         "--configfile", small)
    assert proc.returncode == 0, proc.out[-4000:]
    assert _submitted(log) == [("robustness_gather", ""), ("robustness_plants", ""),
                               ("robustness_shard", "1-of-2"), ("robustness_shard", "2-of-2")]
    shard_logs = {p.stem: p.read_text() for p in
                  (done_copy / "logs" / "robustness" / "shard").glob("*-of-2.log")}
    assert "plants 0..1" in shard_logs["1-of-2"] and "plants 2..3" in shard_logs["2-of-2"]
    # the same study, one local shard, in another copy of the complete run
    local = tmp_path / "local"
    shutil.copytree(clean_run, local, symlinks=True)
    one = tmp_path / "one.yaml"
    one.write_text(yaml.safe_dump({**SMALL, "robustness": {"study": {
        **SMALL["robustness"]["study"], "shard_size": 4}}}))
    proc = run_snakemake(local, *TARGETS, "--cores", "2", "--configfile", one)
    assert proc.returncode == 0, proc.out[-4000:]
    a, b = _tables(done_copy), _tables(local)
    for path in a:
        pd.testing.assert_frame_equal(a[path], b[path], obj=path)
    assert len(a[ROBUSTNESS_METRICS_TABLE]) == 4 * len(RUNS)


@pytest.mark.slow
@pytest.mark.parametrize("bad, key, value", [
    ({"robustness": {"study": {"shard_size": 0}}}, "shard_size", "0"),
    ({"robustness": {"parametric": {"I": {"distribution": "uniform", "spread": 1.0}}}},
     "robustness.parametric.I.spread", "1.0"),            # zero inertia for a possible draw
    ({"robustness": {"parametric": {"m": {"distribution": "normal", "spread": 0.4}}}},
     "robustness.parametric.m.spread", "0.4"),            # a -120 % error: a negative mass
    ({"robustness": {"payload": {"low_kg": -0.05}}}, "low_kg", "-0.05"),  # negative payload
    ({"robustness": {"study": {"item_studies": {"friction": ["colomb"]}}}},
     "item_studies", "colomb"),                           # an unknown item in a study
    ({"robustness": {"gravity": {"enabled": True}}}, "robustness", "gravity"),  # unknown item
], ids=["shard_size_0", "zero_inertia", "negative_mass", "negative_payload",
        "unknown_study_item", "unknown_item"])
def test_bad_study_input_stops_before_any_job(tmp_path, bad, key, value):
    """The check runs at parse time (common.smk: schema, then check_config): Snakemake
    stops with the key and the value, and no job has run (no results, no logs)."""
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
