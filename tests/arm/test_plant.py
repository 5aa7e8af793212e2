"""The plant family: sampling, its rules, and the plant table as arrays."""

from __future__ import annotations

import copy

import numpy as np
import pandas as pd
import pytest

from replicate.arm import model
from replicate.arm.plant import (
    DRAW_COLUMNS,
    PLANT_COLUMNS,
    PlantBatch,
    check_robustness,
    plant_parameters,
    sample_plants,
)
from replicate.config import load_config, merge
from replicate.core.errors import ConfigError
from tests.conftest import ROOT

ARM = model.nominal_parameters()
ROB = load_config(ROOT)["robustness"]


def _rob(**over) -> dict:
    return merge(copy.deepcopy(ROB), over)


def test_the_nominal_plant_section_is_table_one():
    cfg = load_config(ROOT)["plant"]
    assert plant_parameters(cfg, ARM) is ARM


def test_plant_table_has_every_parameter_and_stays_in_its_ranges():
    t = sample_plants(ROB, ARM, n=200, seed=1)
    assert tuple(t.columns) == PLANT_COLUMNS + DRAW_COLUMNS
    assert t["plant"].tolist() == list(range(200))
    for p, spread in (("m", 0.1), ("I", 0.2), ("lc", 0.1), ("F", 0.3)):
        err = t[[f"err_{p}{j}" for j in (1, 2, 3)]].to_numpy()
        assert np.abs(err).max() <= spread and np.abs(err).max() > 0.9 * spread
        assert abs(err.mean()) < 0.2 * spread  # centred
    assert t["payload_kg"].between(0.0, 0.1).all() and t["payload_kg"].max() > 0.09
    fc = t[["Fc1_Nm", "Fc2_Nm", "Fc3_Nm"]].to_numpy()
    assert fc.min() >= 0.0 and fc.max() <= 0.02 and fc.max() > 0.018
    # links 1, 2 carry no payload: their values are Table I times (1 + error) exactly
    np.testing.assert_allclose(t["m1_kg"], ARM.m[0] * (1 + t["err_m1"]), rtol=1e-15)
    np.testing.assert_allclose(t["F2_Nms"], ARM.F[1] * (1 + t["err_F2"]), rtol=1e-15)


def test_the_payload_follows_the_model_payload_formula():
    t = sample_plants(ROB, ARM, n=3, seed=2)
    for _, row in t.iterrows():
        scaled = model.ArmParameters(
            m=tuple(v * (1 + row[f"err_m{j}"]) for j, v in zip((1, 2, 3), ARM.m, strict=True)),
            I=tuple(v * (1 + row[f"err_I{j}"]) for j, v in zip((1, 2, 3), ARM.I, strict=True)),
            L=ARM.L,
            lc=tuple(v * (1 + row[f"err_lc{j}"]) for j, v in zip((1, 2, 3), ARM.lc,
                                                                  strict=True)),
            F=tuple(v * (1 + row[f"err_F{j}"]) for j, v in zip((1, 2, 3), ARM.F, strict=True)))
        want = model.perturbed_parameters(scaled, payload_kg=row["payload_kg"])
        assert row["m3_kg"] == pytest.approx(want.m[2]) and row["lc3_m"] > scaled.lc[2]
        assert row["I3_kgm2"] == pytest.approx(want.I[2])


def test_same_seed_same_table_and_prefix_stable():
    a, b = sample_plants(ROB, ARM, 8, seed=3), sample_plants(ROB, ARM, 8, seed=3)
    pd.testing.assert_frame_equal(a, b)
    pd.testing.assert_frame_equal(sample_plants(ROB, ARM, 5, seed=3), a.iloc[:5])
    assert not a.equals(sample_plants(ROB, ARM, 8, seed=4))


def test_switching_an_item_off_leaves_the_other_draws_unchanged():
    on = sample_plants(ROB, ARM, 6, seed=5)
    no_coulomb = sample_plants(_rob(coulomb={"enabled": False}), ARM, 6, seed=5)
    assert (no_coulomb[["Fc1_Nm", "Fc2_Nm", "Fc3_Nm"]].to_numpy() == 0).all()
    pd.testing.assert_frame_equal(on.drop(columns=["Fc1_Nm", "Fc2_Nm", "Fc3_Nm"]),
                                  no_coulomb.drop(columns=["Fc1_Nm", "Fc2_Nm", "Fc3_Nm"]))
    nominal = sample_plants(_rob(parametric={"enabled": False}, payload={"enabled": False}),
                            ARM, 2, seed=5)
    assert nominal["m1_kg"].tolist() == [ARM.m[0]] * 2 and nominal["lc3_m"][0] == ARM.lc[2]


def test_a_normal_error_is_truncated_at_three_standard_deviations():
    rob = _rob(parametric={"F": {"distribution": "normal", "spread": 0.2}})
    err = sample_plants(rob, ARM, 2000, seed=6)[["err_F1", "err_F2", "err_F3"]].to_numpy()
    assert np.abs(err).max() <= 0.6 and err.std() == pytest.approx(0.2, rel=0.05)


@pytest.mark.parametrize("over, key", [
    ({"parametric": {"m": {"distribution": "uniform", "spread": 1.0}}}, "parametric.m.spread"),
    ({"parametric": {"I": {"distribution": "normal", "spread": 0.4}}}, "parametric.I.spread"),
    ({"payload": {"low_kg": 0.2, "high_kg": 0.1}}, "payload.high_kg"),
    ({"coulomb": {"high_Nm": [0.1, -0.1, 0.1]}}, "coulomb.high_Nm"),
])
def test_an_impossible_distribution_names_its_key(over, key):
    with pytest.raises(ConfigError, match=f"robustness.{key}"):
        check_robustness(_rob(**over))
    with pytest.raises(ConfigError):
        sample_plants(_rob(**over), ARM, 2, seed=1)


def test_a_centre_of_mass_beyond_its_link_is_rejected():
    short = model.ArmParameters(m=ARM.m, I=ARM.I, L=(0.203, 0.203, 0.08), lc=ARM.lc, F=ARM.F)
    with pytest.raises(ConfigError, match="lc3"):
        sample_plants(_rob(payload={"enabled": False}), short, 20, seed=1)


def test_plant_batch_from_table_round_trips_the_parameters():
    t = sample_plants(ROB, ARM, 4, seed=7)
    b = PlantBatch.from_table(t, smoothing=0.01, arm=ARM)
    assert b.size == 4 and b.ids.tolist() == [0, 1, 2, 3]
    a2 = b.arm(2)
    assert a2.m[2] == t.loc[2, "m3_kg"] and a2.F[0] == t.loc[2, "F1_Nms"] and a2.L == ARM.L
    assert b.Fc[1].tolist() == t.loc[1, ["Fc1_Nm", "Fc2_Nm", "Fc3_Nm"]].tolist()
    assert b.take([3]).arm(0) == b.arm(3)
    with pytest.raises(ValueError, match="columns"):
        PlantBatch.from_table(t.drop(columns=["lc2_m"]), smoothing=0.01)
    with pytest.raises(ValueError, match="> 0"):
        PlantBatch.from_arms([ARM], smoothing=0.0)
