"""The grid of the verdicts study and its configuration checks (issue 21)."""

from __future__ import annotations

import pytest

from replicate.config import check_config, merge
from replicate.core.errors import ConfigError
from replicate.core.vocabulary import RUNS
from replicate.studies.verdicts import grid as G
from tests.conftest import ROOT


def test_the_default_grid_is_the_full_factorial_of_the_configured_readings(config):
    combos = G.combinations(config)
    n_q, n_m = len(config["quasi_lpv"]["readings"]), len(config["markov"]["readings"])
    assert len(combos) == n_q * 4 * n_m
    assert G.default_combination(config) in combos
    # each distinct run once: VI-A's two runs have no lock (1 + n_q); the three locked
    # experiments of game theory and quasi-LPV per lock rule (4 x 3 (1 + n_q)); the
    # Markovian run (VII-C locks joint 2 after the fault) per Markov reading and lock rule
    assert G.lock_experiments(config) == ["underactuated", "fault_no_brakes", "fault_brakes",
                                          "markov_fault"]
    assert len(G.run_sets(config)) == (1 + n_q) + 4 * 3 * (1 + n_q) + 4 * n_m
    assert len({rs.name for rs in G.run_sets(config)}) == len(G.run_sets(config))


def test_a_cell_uses_the_run_set_of_each_of_its_runs(config):
    comb = G.Combination("degrees", "timeout", "toolbox")
    sets = G.cell_run_sets(config, comb)
    assert set(sets) == set(RUNS)
    assert sets[("underactuated", "quasi_lpv")].name == "underactuated/quasi_lpv/degrees+timeout"
    assert sets[("underactuated", "game_theory")].name == "underactuated/game_theory/timeout"
    assert sets[("fully_actuated", "game_theory")].name == "fully_actuated/game_theory/nominal"
    assert sets[("markov_fault", "markovian")].name == "markov_fault/markovian/timeout+toolbox"
    locked = G.apply_lock_rule(config, "retry")
    assert {locked["experiments"][e]["lock_rule"] for e in G.lock_experiments(config)} == {
        "retry"}
    assert config["experiments"]["underactuated"]["lock_rule"] == "tolerance"  # unchanged


@pytest.mark.parametrize("override, key", [
    ({"quasi_lpv_readings": ["literal", "radians"]}, "verdicts.quasi_lpv_readings[1]"),
    ({"markov_readings": ["nope"]}, "verdicts.markov_readings[0]"),
    ({"lock_rules": ["brake_when_bored"]}, "verdicts.lock_rules[0]"),
    ({"lock_rules": []}, "verdicts.lock_rules"),
    ({"quasi_lpv_readings": []}, "verdicts.quasi_lpv_readings"),
    ({"lock_rules": ["timeout", "timeout"]}, "verdicts.lock_rules"),
    ({"plants": 0}, "verdicts.plants"),
    ({"plants": -3}, "verdicts.plants"),
])
def test_bad_grid_input_stops_in_check_config_naming_the_key(config, override, key):
    """check_config runs when the workflow is parsed, before any job (common.smk)."""
    with pytest.raises(ConfigError) as exc:
        check_config(merge(config, {"verdicts": override}), ROOT)
    assert exc.value.key == key
