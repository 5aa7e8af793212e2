"""The sensitivity study in the workflow: exact job sets, bad input, one small study.

Uses the shared complete run (fixture ``done_copy``): a variant must run only the jobs whose
configuration slice (or an input) it changes, and read every other file from the default run.
"""

from __future__ import annotations

import pandas as pd
import pytest
import yaml

from tests.test_workflow import dry_run, planned_jobs, planned_outputs, smk

SENS = "results/sensitivity"
RUNS = [("fully_actuated", "game_theory"), ("fully_actuated", "quasi_lpv"),
        ("underactuated", "game_theory"), ("underactuated", "quasi_lpv"),
        ("fault_no_brakes", "game_theory"), ("fault_no_brakes", "quasi_lpv"),
        ("fault_brakes", "game_theory"), ("fault_brakes", "quasi_lpv"),
        ("markov_fault", "markovian")]
"""The nine runs, written out (not derived from the code under test)."""


def _choices(tmp_path, *choices, registry=None):
    cfg = {"sensitivity": {"choices": list(choices)}}
    if registry:
        cfg["sensitivity"]["registry"] = str(registry)
    path = tmp_path / f"sens_{'_'.join(choices)}.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def _study_outputs(variants):
    return {f"{SENS}/variants/{v}/numbers.parquet" for v in ["default", *variants]} | {
        f"{SENS}/table.parquet", f"{SENS}/report.md"}


def _without_figures(outputs):
    return {o for o in outputs if not o.startswith("figures/sensitivity/")}


@pytest.mark.slow
def test_a_brake_variant_reruns_the_runs_and_no_design(done_copy, tmp_path):
    """The brakes enter every run's slice (each APA_l phase locks joint 2), no design's."""
    proc = dry_run(done_copy, "sensitivity", "--configfile", _choices(tmp_path, "brake_lag"))
    variants = ["brake_lag__0.01", "brake_lag__0.05"]
    expected = _study_outputs(variants) | {
        f"{SENS}/variants/{v}/trajectories/{e}/{c}.parquet" for v in variants for e, c in RUNS}
    assert _without_figures(planned_outputs(proc.out)) == expected
    assert {r for r, _ in planned_jobs(proc.out)} == {
        "sens_simulate", "sens_evaluate", "sens_gather", "sens_plot", "sens_report",
        "sensitivity"}


@pytest.mark.slow
def test_a_markov_variant_reruns_its_design_and_its_run_only(done_copy, tmp_path):
    proc = dry_run(done_copy, "sensitivity", "--configfile",
                   _choices(tmp_path, "markov_padding", "energy_rule"))
    v = "markov_padding__zero"
    expected = _study_outputs([v, "energy_rule__trapezoid"]) | {
        f"{SENS}/variants/{v}/gains/markov/uarm2.parquet",
        f"{SENS}/variants/{v}/trajectories/markov_fault/markovian.parquet"}
    assert _without_figures(planned_outputs(proc.out)) == expected


def test_bad_sensitivity_input_stops_before_any_job(fresh_copy, tmp_path):
    bad = tmp_path / "choices.yaml"
    bad.write_text(yaml.safe_dump({"choices": [{
        "id": "ts", "assumption": "A-SIM-1", "keys": "simulation.Ts", "default": 0.005,
        "alternatives": [-0.005], "reason": "a broken range"}]}))
    for cfg, text in [(_choices(tmp_path, "ts", registry=bad),
                       "config key 'simulation.Ts' = -0.005"),
                      (_choices(tmp_path, "no_such_choice"),
                       "config key 'sensitivity.choices' = ['no_such_choice']")]:
        proc = smk(fresh_copy, "-n", "--cores", "2", "sensitivity", "--configfile", cfg,
                   timeout=300)
        assert proc.returncode != 0 and text in proc.out, proc.out[-2000:]
        assert "Job stats" not in proc.out


@pytest.mark.slow
def test_a_small_study_gathers_every_variant_and_reaches_the_report(done_copy, tmp_path):
    """Two comparison choices (only the evaluation jobs run): one row per variant and
    number; the report picks up the section on the next run."""
    cfg = _choices(tmp_path, "match_tolerance", "energy_rule")
    proc = smk(done_copy, "--cores", "2", "sensitivity", "--configfile", cfg)
    assert proc.returncode == 0, proc.out[-3000:]
    table = pd.read_parquet(done_copy / SENS / "table.parquet")
    default = pd.read_parquet(done_copy / SENS / "variants/default/numbers.parquet")
    assert set(table["variant"]) == {"match_tolerance__0.05", "match_tolerance__0.2",
                                     "energy_rule__trapezoid"}
    assert len(table) == 3 * len(default) and not table.duplicated(["variant", "quantity"]).any()
    trap = table[(table.variant == "energy_rule__trapezoid") & table.quantity.str.startswith("T4")]
    assert (trap["value"] != trap["default_value"]).all()  # the trapezoid moves Table IV
    same = table[table.variant.str.startswith("match") & ~table.quantity.str.startswith("C-")]
    assert (same["value"] == same["default_value"]).all()  # a tolerance moves no number
    # the next plain run makes the report again, and nothing else (its jobs, as it lists them)
    rerun = smk(done_copy, "--cores", "2")
    assert rerun.returncode == 0, rerun.out[-3000:]
    assert planned_outputs(rerun.out) == {"results/comparison.md",
                                          "results/comparison_headline.md"}
    assert "Sensitivity to the unstated choices" in (done_copy / "results/comparison.md"
                                                     ).read_text()
