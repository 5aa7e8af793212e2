"""The fractional axis of the verdicts study: the sensitivity variants that flip a claim on
the nominal plant, each one more combination (A-VER-2; issue 21)."""

from __future__ import annotations

import json
import re
import shlex

import pandas as pd
import pytest

from replicate.commands import verdicts as cmd
from replicate.config import check_config, merge, validate_config
from replicate.core.errors import ConfigError
from replicate.core.vocabulary import RUNS, gains_path
from replicate.paper.claims import load_claims
from replicate.paper.report import REFERENCE_DIR
from replicate.studies.sensitivity import registry as S
from replicate.studies.verdicts import grid as G
from tests.conftest import ROOT
from tests.workspace import copy_workflow, run_snakemake

NAN = float("nan")
SENSITIVITY = pd.DataFrame({
    "choice": ["qlpv_k_max", "qlpv_k_max", "claim_VIA1_band", "brake_lag", "brake_lag"],
    "variant": ["qlpv_k_max__808.5", "qlpv_k_max__1003.0", "claim_VIA1_band__0.25",
                "brake_lag__0.05", "brake_lag__0.01"],
    "quantity": ["C-VIB-1", "C-VIB-1", "C-VIA-1", "T4-markovian", "C-VIB-1"],
    "value": [0.0, 1.0, 1.0, 3.0, NAN],
    "default_value": [1.0, 1.0, 0.0, 2.0, 1.0],
    "paper_value": [1.0] * 5})
"""A synthetic sensitivity table: two variants flip a claim; a number that moves (brake_lag
0.05), a claim not evaluated (brake_lag 0.01) and an unchanged claim (k_max 1003) do not."""
FLIPS = [("claim_VIA1_band", "claim_VIA1_band__0.25"), ("qlpv_k_max", "qlpv_k_max__808.5")]


def _variant(config, name):
    claims = load_claims(REFERENCE_DIR)
    params = dict(zip(claims["id"], claims["params"], strict=True))  # parsed by load_claims
    return next(v for v in S.variants(S.load_registry(ROOT / "docs" / "choices.yaml"), config,
                                      params) if v.name == name)


def test_the_flip_list_comes_from_the_sensitivity_table(tmp_path):
    path = tmp_path / "table.parquet"
    SENSITIVITY.to_parquet(path)
    assert cmd.table_flip_variants(str(path)) == FLIPS
    assert G.flip_variants(SENSITIVITY.to_dict("records")) == FLIPS


def test_auto_takes_the_known_flip_variants_and_a_list_its_own(config):
    names = [v for _, v in FLIPS]
    assert G.sensitivity_variants(config, FLIPS) == (names, [])
    assert G.sensitivity_variants(config, None) == ([], [])  # no table: no variant
    # a stale table: a variant the registry no longer has is left out (and said), not fatal
    assert G.sensitivity_variants(config, [*FLIPS, ("gone", "gone__1")], names) == (
        names, ["gone__1"])
    # no default combination in the grid: no reference cell, no variant under auto ...
    small = merge(config, {"verdicts": {"lock_rules": ["timeout"]}})
    assert G.sensitivity_variants(small, FLIPS) == ([], names)
    # ... and an explicit list there stops
    with pytest.raises(ConfigError) as exc:
        G.variant_combinations(small, [("brake_lag__0.05", "brake_lag")])
    assert exc.value.key == "verdicts.sensitivity_variants"
    assert G.variant_combinations(small, []) == []
    listed = merge(config, {"verdicts": {"sensitivity_variants": ["brake_lag__0.05"]}})
    assert G.sensitivity_variants(listed, FLIPS, ["brake_lag__0.05"]) == (
        ["brake_lag__0.05"], [])
    assert G.sensitivity_variants(merge(config, {"verdicts": {"sensitivity_variants": []}}),
                                  FLIPS) == ([], [])


def test_a_variants_own_run_sets_are_the_runs_it_changes(config):
    base = G.default_combination(config)
    default = gains_path  # no design changed

    def changed(name, design_file=default):
        v = _variant(config, name)
        return cmd.changed_runs(config, S.apply(config, v.overrides), base,
                                design_file)

    assert changed("claim_VIA1_band__0.25") == []  # evaluation only
    assert changed("brake_lag__0.05") == list(RUNS)  # every run's slice has the brakes
    assert changed("settle_tolerance__2.0") == [r for r in RUNS if r[0] != "fully_actuated"]
    # a changed design (the sensitivity study's file) changes the runs that use it
    own = lambda c, p: f"results/sensitivity/variants/x/{c}/{p}" if c == "quasi_lpv" else \
        gains_path(c, p)  # noqa: E731
    assert changed("qlpv_k_max__808.5", own) == [r for r in RUNS if r[1] == "quasi_lpv"]
    comb = G.variant_combinations(config, [("brake_lag__0.05", "brake_lag")])[0]
    assert comb.name == f"{base.name}+brake_lag__0.05"
    sets = G.cell_run_sets(config, comb, [("underactuated", "quasi_lpv")])
    assert sets[("underactuated", "quasi_lpv")].variant == "brake_lag__0.05"
    assert {rs.variant for k, rs in sets.items() if k != ("underactuated", "quasi_lpv")} == {None}


def test_a_variant_run_set_runs_under_the_registry_apply_of_the_default_config(config,
                                                                              monkeypatch):
    """The lock-rule variant is the hard case: its run set carries the default combination's
    lock rule as an axis value, but runs under the variant's (timeout)."""
    v = _variant(config, "lock_rule__timeout")
    vcfg = S.apply(config, v.overrides)
    comb = G.variant_combinations(config, [(v.name, v.choice)])[0]
    rs = G.cell_run_sets(config, comb, [("underactuated", "game_theory")])[
        ("underactuated", "game_theory")]
    assert rs.name == "underactuated/game_theory/tolerance+lock_rule__timeout"
    got = {}

    def fake_run_batch(experiment, controller, cfg, *a, **k):
        got.update(cfg)
        raise RuntimeError("stop")

    monkeypatch.setattr("replicate.studies.robustness.runs.run_batch", fake_run_batch)
    params = G.run_set_slice(vcfg, rs)
    rs2 = G.RunSet(**params.pop("run_set"))
    assert rs2 == rs
    with pytest.raises(RuntimeError, match="stop"):
        cmd.simulate_run_set(params, rs2, {}, None, None, boundary_deg=0.0)
    want = S.apply(config, v.overrides)
    for key in ("simulation", "brakes", "plant"):
        assert got[key] == want[key]
    assert got["experiments"]["underactuated"] == want["experiments"]["underactuated"]
    assert got["experiments"]["underactuated"]["lock_rule"] == "timeout"


def _shell(out: str, program: str, marker: str) -> list[str]:
    for line in out.splitlines():
        if line.startswith(f"Shell command: python -m replicate {program} ") and marker in line:
            return shlex.split(line.removeprefix("Shell command: "))
    raise AssertionError(f"no {program} job with {marker!r}")


def test_the_dag_takes_the_variants_designs_from_the_sensitivity_rules(tmp_path, config):
    """``snakemake -n verdicts`` (shipped config, ``sensitivity_variants: auto``) with a
    synthetic sensitivity table: the flipping variants' cells, their designs made by the
    sensitivity study's rule, their run sets under S.apply(config, overrides)."""
    repo = copy_workflow(ROOT, tmp_path / "repo")
    (repo / "results" / "sensitivity").mkdir(parents=True)
    SENSITIVITY.to_parquet(repo / S.SENSITIVITY_TABLE)
    proc = run_snakemake(repo, "-n", "-p", "--cores", "2", "verdicts", timeout=300)
    assert proc.returncode == 0, proc.out[-3000:]
    out = proc.out
    jobs = {}
    for m in re.finditer(r"^rule (\w+):\n((?:    .*\n)*)", out, re.M):
        outs = re.search(r"^    output: (.*)$", m.group(2), re.M)
        for f in (outs.group(1).split(", ") if outs else []):
            jobs[f] = m.group(1)
    k_max = "qlpv_k_max__808.5"
    for phase in ("AAA", "APA_u", "APA_l"):  # the variant's designs: the sensitivity rule's
        design = f"results/sensitivity/variants/{k_max}/gains/quasi_lpv/{phase}.parquet"
        assert jobs[design] == "sens_quasi_lpv_gains"
    assert not any(r.startswith("verdicts") for f, r in jobs.items() if "/gains/" in f)
    assert "brake_lag__" not in out and "qlpv_k_max__1003.0" not in out  # no flip
    for v in ("claim_VIA1_band__0.25", k_max):
        assert jobs[G.variant_cell_path(v, "1-of-1", "claims")] == "verdicts_evaluate_variant"
    # a variant's run set: its designs as inputs, its slice the variant's configuration
    name = f"underactuated/quasi_lpv/position_degrees+tolerance+{k_max}"
    args = _shell(out, "verdicts-runs", G.runset_path(name, "metrics"))
    gains = args[args.index("--gains") + 1:args.index("--plants")]
    assert gains == [f"{p}=results/sensitivity/variants/{k_max}/gains/quasi_lpv/{p}.parquet"
                     for p in ("APA_u", "APA_l")]
    params = json.loads(args[args.index("--params") + 1])
    v = _variant(config, k_max)
    rs = G.RunSet(**params["run_set"])
    assert params == json.loads(json.dumps(G.run_set_slice(S.apply(config, v.overrides), rs)))
    # the claim variant changes no run: its cell reads the default combination's run sets
    args = _shell(out, "verdicts-evaluate", "--variant claim_VIA1_band__0.25")
    runs = args[args.index("--runs") + 1:args.index("--gains")]
    assert all("claim_VIA1_band" not in r for r in runs) and len(runs) == len(RUNS)
    cell = json.loads(args[args.index("--params") + 1])
    assert cell["compare"]["claim_params"] == {"C-VIA-1": {"band_deg": 0.25}}
    args = _shell(out, "verdicts-summary", "--params")
    summary = json.loads(args[args.index("--params") + 1])
    assert summary["variants"] == [[v, c] for c, v in FLIPS]


@pytest.mark.parametrize("override, key", [
    ({"verdicts": {"sensitivity_variants": ["nope__1"]}}, "verdicts.sensitivity_variants[0]"),
    ({"verdicts": {"sensitivity_variants": ["brake_lag__0.05", "brake_lag__7"]}},
     "verdicts.sensitivity_variants[1]"),
    ({"verdicts": {"sensitivity_variants": ["brake_lag__0.05"] * 2}},
     "verdicts.sensitivity_variants"),
    ({"verdicts": {"sensitivity_variants": "sometimes"}}, "verdicts.sensitivity_variants"),
    # a variant of a choice the sensitivity study does not vary (sensitivity.choices)
    ({"verdicts": {"sensitivity_variants": ["qlpv_k_max__808.5"]},
      "sensitivity": {"choices": ["brake_lag"]}}, "verdicts.sensitivity_variants[0]"),
])
def test_bad_sensitivity_variants_stop_in_check_config_naming_the_key(config, override, key):
    with pytest.raises(ConfigError) as exc:
        check_config(merge(config, override), ROOT)
    assert exc.value.key == key
    assert "sensitivity" in str(exc.value)


def test_the_schema_and_the_workflow_check_name_the_key_too(config):
    with pytest.raises(ConfigError, match="sensitivity_variants"):
        validate_config(merge(config, {"verdicts": {"sensitivity_variants": 3}}), ROOT)
    check_config(merge(config, {"verdicts": {"sensitivity_variants": ["brake_lag__0.05"]}}),
                 ROOT)  # a known variant passes
    with pytest.raises(ConfigError) as exc:  # the workflow's check of a list, at DAG-build
        G.sensitivity_variants(merge(config, {"verdicts": {"sensitivity_variants": [
            "brake_lag__0.05"]}}), None, ["qlpv_k_max__808.5"])
    assert exc.value.key == "verdicts.sensitivity_variants[0]"
