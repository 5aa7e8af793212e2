"""The Monte Carlo study's definitions, statistics and configuration rules (no simulation).

Oracles: the Wilson interval written out by hand (and two textbook values); percentiles of a
sample whose percentiles are known; shard ranges that must partition the plants; the plant
draws of the main study (A-ROB-8) for the item studies.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pandas as pd
import pytest
import yaml

from replicate.arm import model
from replicate.arm.plant import sample_plants
from replicate.config import check_config, load_config, merge, validate_config
from replicate.core.errors import ConfigError
from replicate.studies.robustness.stats import (
    claim_fractions,
    conclusion,
    number_ranges,
    summarize,
    wilson,
)
from replicate.studies.robustness.study import (
    ITEMS,
    MAIN_STUDY,
    RANDOM_ITEMS,
    check_study,
    is_deterministic,
    item_section,
    shard_count,
    shard_range,
    study_plants,
    study_sections,
    study_size,
)
from tests.conftest import ROOT

ARM = model.nominal_parameters()
CFG = load_config(ROOT)
ROB = CFG["robustness"]


def _hand_wilson(k: int, n: int, z: float = 1.959963984540054):
    """The Wilson score interval written out (the independent oracle)."""
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


@pytest.mark.parametrize("k, n", [(8, 10), (0, 64), (64, 64), (31, 64), (1, 1), (3, 7)])
def test_wilson_interval_against_the_formula_by_hand(k, n):
    lo, hi = wilson(k, n, 0.95)
    h_lo, h_hi = _hand_wilson(k, n)
    assert lo == pytest.approx(max(h_lo, 0.0), abs=1e-12)
    assert hi == pytest.approx(min(h_hi, 1.0), abs=1e-12)


def test_wilson_interval_textbook_values_and_edges():
    # 8 of 10: (0.490, 0.943) in every table of the Wilson interval; 0 of 64: upper 3.84/67.84
    assert [round(v, 3) for v in wilson(8, 10)] == [0.490, 0.943]
    assert wilson(0, 64)[1] == pytest.approx(1.959963984540054 ** 2 / (64 + 1.959963984540054
                                                                        ** 2), abs=1e-12)
    assert all(math.isnan(v) for v in wilson(0, 0))
    assert wilson(5, 10, 0.99)[0] < wilson(5, 10, 0.95)[0]  # wider at a higher confidence
    with pytest.raises(ValueError, match="k = 11, n = 10"):
        wilson(11, 10)


def test_summaries_of_a_known_sample():
    s = summarize(np.arange(101.0), (5.0, 95.0))  # 0..100: percentiles are the values
    assert (s["median"], s["low"], s["high"]) == (50.0, 5.0, 95.0)
    s = summarize([1.0, 3.0, math.inf, math.nan, 2.0], (0.0, 100.0))
    assert (s["n"], s["n_finite"], s["n_inf"], s["n_nan"]) == (5, 3, 1, 1)
    assert (s["median"], s["low"], s["high"]) == (2.0, 1.0, 3.0)  # infinite and NaN left out
    assert math.isnan(summarize([math.nan], (5, 95))["median"])


@pytest.mark.parametrize("nominal, agree, n, expected", [
    ("supported", 64, 64, "unchanged"),              # Wilson lower bound 0.943 >= 0.9
    ("supported", 63, 64, "unchanged"),              # 0.917
    ("supported", 62, 64, "depends on the plant"),   # 0.893 < 0.9
    ("not supported", 0, 64, "reversed"),            # every plant gives the other verdict
    ("supported", 20, 64, "reversed"),               # upper bound 0.434 < 0.5
    ("supported", 25, 64, "depends on the plant"),   # upper bound 0.513 >= 0.5
    ("not evaluated", 10, 10, "not evaluated"),
    ("supported", 0, 0, "not evaluated"),
    ("supported", 1, 1, "unchanged"),                # one deterministic plant
    ("supported", 0, 1, "reversed"),
])
def test_conclusion_rule(nominal, agree, n, expected):
    assert conclusion(nominal, agree, n, 0.95, 0.9) == expected


def _claims(rows):
    return pd.DataFrame(rows, columns=["study", "plant", "claim", "verdict", "problem"])


def test_claim_fractions_count_diverged_plants_apart():
    rows = ([("all", i, "C-1", "supported", "") for i in range(6)]
            + [("all", 6, "C-1", "not supported", ""),
               ("all", 7, "C-1", "not evaluated", "underactuated/quasi_lpv diverged"),
               ("all", 8, "C-1", "not evaluated", "input x: no fault")])
    fr = claim_fractions(_claims(rows), {"C-1": "supported"}, 0.95, 0.9).iloc[0]
    assert (fr["plants"], fr["evaluated"], fr["holds"], fr["diverged"]) == (9, 7, 6, 1)
    assert fr["fraction"] == pytest.approx(6 / 7)
    assert (fr["low"], fr["high"]) == pytest.approx(wilson(6, 7))
    assert fr["conclusion"] == "depends on the plant"
    # a claim the nominal run does not support: the agreeing plants are those where it fails
    # (1 of 7: upper bound 0.513, not below 1/2, so not reversed either)
    fr = claim_fractions(_claims(rows), {"C-1": "not supported"}, 0.95, 0.9).iloc[0]
    assert fr["conclusion"] == "depends on the plant"
    rows += [("all", 9 + i, "C-1", "supported", "") for i in range(10)]
    fr = claim_fractions(_claims(rows), {"C-1": "not supported"}, 0.95, 0.9).iloc[0]
    assert (fr["holds"], fr["evaluated"], fr["conclusion"]) == (16, 17, "reversed")


def test_number_ranges_say_whether_the_paper_is_inside():
    nums = pd.DataFrame({"study": "all", "plant": range(101), "id": "T4-x", "run": "e/c",
                         "value": np.arange(101.0) / 100})
    nums.loc[100, "value"] = math.nan  # a diverged plant
    r = number_ranges(nums, {"T4-x": 0.5}, {("T4-x", "e/c"): 0.45}, (5.0, 95.0)).iloc[0]
    assert r["inside"] and r["n_nan"] == 1 and r["nominal"] == 0.45
    assert r["low"] == pytest.approx(0.0495) and r["high"] == pytest.approx(0.9405)
    r = number_ranges(nums, {"T4-x": 0.97}, {}, (5.0, 95.0)).iloc[0]
    assert not r["inside"] and math.isnan(r["nominal"])


@pytest.mark.parametrize("plants, size", [(10, 4), (64, 64), (64, 32), (7, 1), (5, 100)])
def test_shard_ranges_partition_the_plants(plants, size):
    study = {"plants": plants, "shard_size": size}
    k = shard_count(study)
    ranges = [shard_range(study, f"{i}-of-{k}") for i in range(1, k + 1)]
    covered = [p for a, b in ranges for p in range(a, b)]
    assert covered == list(range(plants))
    assert all(0 < b - a <= size for a, b in ranges)
    with pytest.raises(ValueError, match="--set-scatter"):
        shard_range(study, f"1-of-{k + 1}")
    with pytest.raises(ValueError, match="i-of-k"):
        shard_range(study, "0-of-3")


def test_item_sections_keep_their_items_and_switch_off_the_others():
    for name, sec in study_sections(ROB).items():
        keep = ITEMS if name == MAIN_STUDY else ROB["study"]["item_studies"][name]
        for item in ITEMS:
            want = ROB[item] if item in keep else None
            if want is not None:
                assert sec[item] == ROB[item]
            elif item == "velocity":
                assert sec[item]["estimator"] == "exact"
            else:
                assert sec[item]["enabled"] is False
        assert is_deterministic(sec) == (not any(
            ROB[i]["enabled"] for i in RANDOM_ITEMS if i in keep))
    assert ROB["parametric"]["enabled"] is True  # the configuration itself is not touched


def test_item_studies_draw_the_main_studys_plants():
    """A-ROB-8: an item study's plants are the main study's draws of its items (its first
    item_plants), the other items zero."""
    main = sample_plants(ROB, ARM, 6, 3)
    fr = sample_plants(item_section(ROB, ["coulomb"]), ARM, 4, 3)
    cols = ["Fc1_Nm", "Fc2_Nm", "Fc3_Nm", "noise_seed"]
    pd.testing.assert_frame_equal(fr[cols], main[cols].iloc[:4])
    assert (fr[[c for c in fr if c.startswith("err_")]] == 0).all().all()
    np.testing.assert_array_equal(fr["m1_kg"], ARM.m[0])


def test_study_sizes_and_their_plants_in_a_shard():
    rob = merge(copy.deepcopy(ROB), {"study": {"plants": 10, "item_plants": 3}})
    assert study_size(rob, MAIN_STUDY) == 10
    assert study_size(rob, "friction") == 3 and study_size(rob, "sensors_actuators") == 1
    assert study_plants(rob, "friction", 0, 4) == (0, 3)
    assert study_plants(rob, "friction", 4, 8) == (3, 3)  # nothing in the second shard
    assert study_plants(rob, "sensors_actuators", 4, 8) == (1, 1)
    assert study_plants(rob, MAIN_STUDY, 8, 10) == (8, 10)


def test_schema_lists_exactly_the_items():
    schema = yaml.safe_load((ROOT / "config" / "schema.yaml").read_text())
    study = schema["properties"]["robustness"]["properties"]["study"]["properties"]
    assert tuple(study["item_studies"]["additionalProperties"]["items"]["enum"]) == ITEMS


# ------------------------------------------------------------------------ bad input
def _rob_cfg(over: dict) -> dict:
    return merge(copy.deepcopy(CFG), {"robustness": over})


@pytest.mark.parametrize("over, key, value", [
    ({"parametric": {"m": {"distribution": "uniform", "spread": 1.5}}},
     "robustness.parametric.m.spread", "1.5"),                     # a negative mass
    ({"parametric": {"F": {"distribution": "uniform", "spread": 1.2}}},
     "robustness.parametric.F.spread", "1.2"),                     # an error beyond -100 %
    ({"parametric": {"I": {"distribution": "uniform", "spread": 1.0}}},
     "robustness.parametric.I.spread", "1.0"),                     # zero inertia when drawn
    ({"parametric": {"I": {"distribution": "normal", "spread": 0.34}}},
     "robustness.parametric.I.spread", "0.34"),                    # 3 sigma beyond -100 %
    ({"study": {"item_studies": {"all": ["dac"]}}},
     "robustness.study.item_studies", "'all'"),                    # the main study's name
    ({"coulomb": {"low_Nm": [0.0, -0.01, 0.0]}},
     "robustness.coulomb.low_Nm", "-0.01"),                        # a negative dry friction
    ({"coulomb": {"low_Nm": [0.0, 0.03, 0.0]}},
     "robustness.coulomb.high_Nm", "0.02"),                        # an inverted range
])
def test_an_impossible_study_names_its_key_and_value(over, key, value):
    with pytest.raises(ConfigError) as err:
        check_config(_rob_cfg(over), ROOT)
    assert f"config key '{key}'" in str(err.value) and value in str(err.value)


@pytest.mark.parametrize("over, key, value", [
    ({"payload": {"low_kg": -0.1}}, "robustness.payload.low_kg", "-0.1"),  # negative mass
    ({"study": {"shard_size": 0}}, "robustness.study.shard_size", "0"),
    ({"study": {"plants": 0}}, "robustness.study.plants", "0"),
    ({"study": {"item_studies": {"friction": ["colomb"]}}},
     "robustness.study.item_studies.friction.0", "colomb"),       # an unknown item
    ({"gravity": {"enabled": True}}, "robustness", "gravity"),      # an unknown item key
])
def test_the_schema_refuses_bad_study_values(over, key, value):
    with pytest.raises(ConfigError) as err:
        validate_config(_rob_cfg(over), ROOT)
    assert f"config key '{key}'" in str(err.value) and value in str(err.value)


def test_a_centre_of_mass_that_could_leave_its_link_is_refused_before_sampling():
    """lc1 = 0.9 L1 with a 20 % error could reach 1.08 L1: refused for every draw."""
    arm = model.ArmParameters(ARM.m, ARM.I, ARM.L, (0.9 * ARM.L[0],) + ARM.lc[1:], ARM.F)
    rob = merge(copy.deepcopy(ROB), {"parametric": {"lc": {"distribution": "uniform",
                                                           "spread": 0.2}}})
    with pytest.raises(ConfigError, match=r"robustness.parametric.lc.spread' = 0.2.*lc1"):
        check_study(rob, arm)
    check_study(rob, ARM)  # Table I's centres of mass stay inside with 20 %


# ------------------------------------------------------------------------ report section
def _section_inputs():
    """Four plants, the main study only: on the underactuated runs plant 0 diverges with
    game theory, plant 1 with quasi-LPV, plant 2 with both; a claim comparing the two runs,
    a claim on the designs only, and a disturbance ratio whose lower bound is near the
    paper's value."""
    from replicate.core.vocabulary import RUNS
    from replicate.studies.robustness.shard import CLAIM_COLUMNS, METRIC_COLUMNS

    div = {("underactuated", "game_theory"): {0, 2}, ("underactuated", "quasi_lpv"): {1, 2}}
    rows = []
    for e, c in RUNS:
        for i in range(4):
            d = i in div.get((e, c), set())
            rows.append({"study": MAIN_STUDY, "plant": i, "experiment": e, "controller": c,
                         "diverged": d, **{m: (np.nan if d else 1.0)
                                           for m in METRIC_COLUMNS[5:13]},
                         "diverged_time_s": 4.0 if d else np.nan,
                         "diverged_joint": 1 if d else 0,
                         "diverged_reason": "error" if d else "", "last_phase": "APA_u"})
    sm = pd.DataFrame(rows, columns=list(METRIC_COLUMNS))
    cl = []
    for i in range(4):
        bad = [f"underactuated/{c}" for (_, c), s in div.items() if i in s]
        cl.append((MAIN_STUDY, i, "C-X", "not evaluated" if bad else "supported",
                   1.0, 2.0, np.nan, f"{bad[0]} diverged" if bad else ""))
        cl.append((MAIN_STUDY, i, "C-G", "supported", 1.0, 2.0, np.nan, ""))
    claims = pd.DataFrame(cl, columns=list(CLAIM_COLUMNS))
    run = "underactuated/game_theory"
    numbers = pd.DataFrame({"study": MAIN_STUDY, "plant": range(4), "id": "DR-VI-B",
                            "run": run, "value": [np.nan, 0.30001, np.nan, 0.30002]})
    inputs = {"C-X": ["underactuated/quasi_lpv", "underactuated/game_theory"],
              "C-G": ["gains:quasi_lpv/APA_u", "gains:game_theory/APA_u"]}
    return sm, claims, numbers, inputs


def test_the_section_states_design_claims_divergences_and_near_bounds_plainly():
    from replicate.studies.robustness.report import section

    sm, claims, numbers, inputs = _section_inputs()
    rob = merge(copy.deepcopy(ROB), {"study": {"plants": 4}})
    rob["study"]["item_studies"] = {}  # the main study only
    text = section(sm, claims, numbers, {"C-X": "supported", "C-G": "supported"},
                   {("DR-VI-B", "underactuated/game_theory"): 0.3002}, {"DR-VI-B": 0.3}, rob,
                   claim_inputs=inputs)
    lines = text.splitlines()
    design = next(x for x in lines if x.startswith("- **Independent of the plant**"))
    assert "C-G" in design and "C-X" not in design
    assert not any(x.startswith("- **Unchanged**") and "C-G" in x for x in lines)
    assert ("C-X on 3 of 4 plants: underactuated/quasi_lpv alone 1, "
            "underactuated/game_theory alone 1, both runs 1.") in text
    nums = next(x for x in lines if x.startswith("- **Numbers**"))
    # the 5 % bound 0.3000105 must not print as the paper's 0.3; the survivors are said
    assert "range 0.30001-0.30002, over the 2 of 4 plants that completed the run" in nums
    assert "| C-G | supported | 4/4" in text and "independent of the plant |" in text
