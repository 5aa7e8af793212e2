"""Names, settings and checks of the quasi-LPV readings (issue 23, A-QLPV-17)."""

from __future__ import annotations

import copy
import json

import pytest

from replicate.config import check_config, load_config
from replicate.core.errors import ConfigError
from replicate.studies.quasi_lpv_readings import readings as qr
from tests.conftest import ROOT

CONFIG = load_config(ROOT)


def test_default_reading_keeps_the_design_params_of_the_phases():
    """A reading without overrides gives exactly the phase slice + solver + seed, the JSON the
    design rules had before readings existed (so its jobs do not rerun)."""
    q = CONFIG["quasi_lpv"]
    for ph in ("AAA", "APA_u", "APA_l"):
        old = json.dumps({**q[ph], "solver": q["solver"], "seed": CONFIG["seed"]},
                         sort_keys=True)
        assert qr.design_json(q, "literal", ph, CONFIG["seed"]) == old
        assert qr.design_json(q, "degrees", ph, CONFIG["seed"]) != old


def test_readings_override_every_phase_and_have_their_own_files():
    q = CONFIG["quasi_lpv"]
    s = qr.phase_settings(q, "position_degrees", "APA_l")
    assert s["k_max"] == q["readings"]["position_degrees"]["k_max"]
    assert s["performance"]["position_unit"] == "deg"
    assert s["scheduling"] == q["APA_l"]["scheduling"]
    assert qr.gains_file(q, "degrees", "AAA") == \
        "results/quasi_lpv_readings/degrees/gains/AAA.parquet"
    default = qr.default_reading(q)
    assert qr.trajectory_file(q, default, "underactuated") == \
        "results/trajectories/underactuated/quasi_lpv.parquet"
    assert qr.gains_file(q, default, "APA_u") == "results/gains/quasi_lpv/APA_u.parquet"
    assert qr.trajectory_file(q, "literal", "underactuated") == \
        "results/quasi_lpv_readings/literal/underactuated.parquet"


def test_compared_inputs_are_the_other_controllers():
    got = qr.compared_inputs(ROOT / "data" / "reference" / "claims.csv")
    assert "gains:game_theory/APA_u" in got and "markov_fault/markovian" in got
    assert not any("quasi_lpv" in k for k in got)


@pytest.mark.parametrize(("change", "key"), [
    (lambda q: q.update(reading="radians"), "quasi_lpv.reading"),
    (lambda q: q["readings"]["degrees"].update(weights=[1, 2]), "quasi_lpv.readings.degrees"),
    (lambda q: q["readings"]["degrees"].pop("description"), "quasi_lpv.readings.degrees"),
    (lambda q: q["readings"]["degrees"]["performance"].update(position_unit="grad"),
     "quasi_lpv.readings.degrees"),
    (lambda q: q["readings"].update(game_theory={"description": "x"}), "quasi_lpv.readings"),
])
def test_bad_readings_raise_config_error_naming_the_key(change, key):
    """Caught by check_config, which the Snakefile runs before any job."""
    cfg = copy.deepcopy(CONFIG)
    change(cfg["quasi_lpv"])
    with pytest.raises(ConfigError) as exc:
        check_config(cfg, ROOT)
    assert exc.value.key == key
