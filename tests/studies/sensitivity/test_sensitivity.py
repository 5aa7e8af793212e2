"""The registry of unstated choices and its variants (replicate.studies.sensitivity.registry), the
study's tables (replicate.studies.sensitivity.study) and the tornado figure
(replicate.studies.sensitivity.plot)."""

from __future__ import annotations

import copy
import json

import numpy as np
import pandas as pd
import pytest
import yaml

from replicate.core.errors import ConfigError
from replicate.paper.reference import load_reference
from replicate.studies.sensitivity import registry as S
from replicate.studies.sensitivity.plot import plot_tornado
from replicate.studies.sensitivity.study import gather, headline_quantities, report_section, tornado


@pytest.fixture(scope="module")
def claims(root):
    return {r["id"]: r["params"] for _, r in load_reference("claims.csv",
                                                            root / "data/reference").iterrows()}


@pytest.fixture(scope="module")
def registry(root):
    return S.load_registry(root / "docs" / "choices.yaml")


def _registry_file(tmp_path, entries) -> str:
    path = tmp_path / "choices.yaml"
    path.write_text(yaml.safe_dump({"choices": entries}))
    return path


def test_every_variant_changes_exactly_the_keys_of_its_choice(config, registry, claims):
    """The configuration of a variant differs from the shipped one in its choice's keys and
    in nothing else (claim keys live in compare.claim_params, empty by default)."""
    variants = S.variants(registry, config, claims)
    assert len(variants) >= 40 and len({v.name for v in variants}) == len(variants)
    for v in variants:
        changed = S.diff(config, S.apply(config, v.overrides))
        plain = {k for k in v.overrides if not k.startswith(S.CLAIM_PREFIX + ".")}
        claim_keys = {k for k in v.overrides if k.startswith(S.CLAIM_PREFIX + ".")}
        assert set(changed) == plain | claim_keys, (v.name, sorted(changed))
        for key, (_, new) in changed.items():
            assert new == v.overrides[key]
    assert copy.deepcopy(config) == config  # apply() copied, never mutated


def test_wildcard_keys_expand_to_the_three_phases(config, registry, claims):
    v = next(x for x in S.variants(registry, config, claims) if x.choice == "qlpv_design_q")
    assert set(v.overrides) == {f"quasi_lpv.{p}.design_q_deg" for p in ("AAA", "APA_u", "APA_l")}


def test_registry_defaults_are_the_shipped_values(config, registry, claims):
    """Checked by variants(); a registry whose default disagrees with the config fails."""
    S.variants(registry, config, claims)
    cfg = S.apply(config, {"brakes.lag_s": 0.03})
    with pytest.raises(ConfigError, match=r"'brakes.lag_s' = 0.03.*default 0.02"):
        S.variants(registry, cfg, claims)


def test_every_variant_is_a_valid_configuration(config, registry, claims, root):
    """The shipped registry passes the same checks the workflow runs before any job."""
    from replicate.config import validate_config

    variants = S.variants(registry, config, claims)
    S.check_variants(variants, config, lambda c: validate_config(c, root))


@pytest.mark.parametrize("entry, match", [
    ({"keys": "simulation.Ts", "default": 0.005, "alternatives": [0.0]},
     r"'simulation.Ts' = 0.0.*variant 'x__0.0'.*less than or equal to the minimum of 0"),
    ({"keys": "brakes.stiffness_Nm_per_rad", "default": 20.0, "alternatives": [-5.0]},
     r"'brakes.stiffness_Nm_per_rad' = -5.0"),
    ({"keys": "brakes.no_such_key", "default": 1.0, "alternatives": [2.0]},
     r"'brakes.no_such_key' = None: rule .an existing configuration key"),
    ({"keys": "compare.claim_params.C-NONE-1.band_deg", "default": 1.0, "alternatives": [2.0]},
     r"a claim id of data/reference/claims.csv"),
])
def test_bad_registry_entries_are_named(config, claims, root, tmp_path, entry, match):
    from replicate.config import validate_config

    path = _registry_file(tmp_path, [{"id": "x", "assumption": "A-X-1", "reason": "r", **entry}])
    with pytest.raises(ConfigError, match=match):
        variants = S.variants(S.load_registry(path), config, claims)
        S.check_variants(variants, config, lambda c: validate_config(c, root))


def test_unknown_choice_and_malformed_registry(config, registry, claims, tmp_path):
    variants = S.variants(registry, config, claims)
    with pytest.raises(ConfigError, match=r"'sensitivity.choices' = \['nope'\]"):
        S.select(variants, ["nope", "brake_lag"])
    assert {v.choice for v in S.select(variants, ["brake_lag"])} == {"brake_lag"}
    bad = _registry_file(tmp_path, [{"id": "x", "keys": "a"}])
    with pytest.raises(ConfigError, match="lacks"):
        S.load_registry(bad)
    same = _registry_file(tmp_path, [{"id": "x", "assumption": "A", "keys": "brakes.lag_s",
                                      "default": 0.02, "alternatives": [0.02], "reason": "r"}])
    with pytest.raises(ConfigError, match="alternatives differ from the default"):
        S.load_registry(same)


# --- the study's tables -------------------------------------------------------------------------
def _numbers(values: dict) -> pd.DataFrame:
    return pd.DataFrame({"quantity": list(values), "kind": ["G"] * len(values),
                         "value": list(values.values()), "paper_value": [10.0] * len(values)})


def test_gather_has_one_row_per_variant_and_number():
    default = _numbers({"G-a": 1.0, "T4-b": 2.0, "C-X": 1.0})
    variants = [(S.Variant("c1", "1", ""), _numbers({"G-a": 1.5, "T4-b": 2.0, "C-X": 0.0})),
                (S.Variant("c1", "2", ""), _numbers({"G-a": 0.5, "T4-b": 2.5, "C-X": 1.0})),
                (S.Variant("c2", "x", ""), _numbers({"G-a": 1.1, "T4-b": 9.0, "C-X": 1.0}))]
    t = gather(default, variants)
    assert list(t.columns) == ["choice", "variant", "quantity", "value", "default_value",
                               "paper_value"]
    assert len(t) == 3 * 3 and not t.duplicated(["variant", "quantity"]).any()
    row = t[(t.variant == "c2__x") & (t.quantity == "T4-b")].iloc[0]
    assert (row.value, row.default_value, row.paper_value) == (9.0, 2.0, 10.0)
    with pytest.raises(ValueError, match="quantities \\['T4-b'\\] missing"):
        gather(default, [(S.Variant("c3", "y", ""), _numbers({"G-a": 1.0, "C-X": 1.0}))])
    # the tornado ranks by swing: c2 moves T4-b by 7, c1 by 0.5
    assert tornado(t, "T4-b")["choice"].tolist() == ["c2", "c1"]
    assert tornado(t, "G-a")[["choice", "low", "high"]].values.tolist() == [
        ["c1", 0.5, 1.5], ["c2", 1.0, 1.1]]
    assert headline_quantities(t) == ["G-a", "T4-b"]
    text = report_section(t, 0.1, [])
    assert "| C-X | supported | c1__1 |" in text


def test_tornado_figure_order_matches_the_table():
    rng = np.random.default_rng(3)
    rows = [{"choice": f"c{i}", "variant": f"c{i}__{k}", "quantity": "G-a",
             "value": float(rng.normal()), "default_value": 0.0, "paper_value": 1.0}
            for i in range(6) for k in range(2)]
    t = pd.DataFrame(rows)
    style = {"width_in": 3.5, "height_in": 2.6, "dpi": 50, "font_size": 7.0, "line_width": 1.0}
    fig = plot_tornado(t, "G-a", style)
    ax = fig.axes[0]
    labels = [lbl.get_text() for lbl in ax.get_yticklabels()]
    order = tornado(t, "G-a")
    assert labels == order["choice"].tolist()
    # bar i (top to bottom) spans the choice's [low, high]
    bars = sorted((b for b in ax.patches if b.get_gid() == "swing"), key=lambda b: -b.get_y())
    for bar, (_, r) in zip(bars, order.iterrows(), strict=True):
        assert bar.get_x() == pytest.approx(r["low"]) and bar.get_width() == pytest.approx(
            r["high"] - r["low"])


def test_report_section_says_what_reaches_the_paper():
    default = _numbers({"G-a": 5.0, "G-b": 10.0})
    variants = [(S.Variant("c1", "1", ""), _numbers({"G-a": 9.5, "G-b": 10.0})),
                (S.Variant("c2", "1", ""), _numbers({"G-a": 5.0, "G-b": 20.0}))]
    text = report_section(gather(default, variants), 0.1, [])
    assert "| G-a | 5 | 10 | 5 - 9.5 | c1 (4.5) | reached under c1__1 |" in text
    assert "| G-b | 10 | 10 | 10 - 20 | c2 (10) | matches by default; not under c2__1 |" in text


def test_claim_overrides_reach_the_verdict(claims):
    """compare.claim_params replaces a claim's parameter before the verdict."""
    from replicate.paper.claims import merge_params

    p = merge_params(claims["C-VIC-1"], {"verdict": {"value": 40.0}})
    assert p["verdict"] == {"kind": "all_above", "value": 40.0}
    assert claims["C-VIC-1"]["verdict"]["value"] == 2.0
    assert json.dumps(merge_params(claims["C-VIA-1"], None)) == json.dumps(claims["C-VIA-1"])
