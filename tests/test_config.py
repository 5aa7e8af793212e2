"""Schema and semantic validation of config/config.yaml: each rule names key, value, rule."""

from __future__ import annotations

import copy

import jsonschema
import numpy as np
import pytest
import yaml

from replicate import config as config_module
from replicate.arm.model import perturbed_parameters
from replicate.arm.plant import plant_parameters
from replicate.config import ConfigError, check_config, load_config, merge
from replicate.core import errors
from replicate.theory.transition import read_transition


@pytest.fixture(scope="module")
def schema(root):
    return yaml.safe_load(open(root / "config" / "schema.yaml"))


def test_shipped_config_is_valid(config, schema, root):
    jsonschema.validate(config, schema)
    assert check_config(config, root) is config


@pytest.mark.parametrize(
    ("path", "value"),
    [
        (("plant", "kind"), "rubber"),
        (("game_theory", "AAA", "R"), -3.5),
        (("experiments", "fully_actuated", "disturbance", "time_base"), "later"),
        (("quasi_lpv", "AAA", "basis"), ["one", "tanh"]),
        (("simulation", "Ts"), 0),
    ],
)
def test_schema_rejects(config, schema, path, value):
    cfg = copy.deepcopy(config)
    node = cfg
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(cfg, schema)


def _set(cfg, dotted, value):
    node = cfg
    keys = dotted.split(".")
    for key in keys[:-1]:
        node = node[key]
    node[keys[-1]] = value


@pytest.mark.parametrize(
    ("dotted", "value", "match"),
    [
        ("game_theory.APA_u.gamma", 1.8, "game_theory.APA_u.R' = 3.5: rule 'R < gamma\\^2 I'"),
        ("game_theory.AAA.Q12", 5.0, "K = Q1 Q2 - Q12 > 0"),
        ("quasi_lpv.AAA.box_deg", [[-30.0, 30.0], [30.0, -30.0]], "box_deg\\[1\\]"),
        ("quasi_lpv.AAA.box_deg", [], "the box is empty"),
        ("quasi_lpv.APA_l.L", 1, "L >= 2"),
        ("experiments.fully_actuated.t_end_s", 6.0025, "the sampling period divides"),
        ("experiments.markov_fault.Ts", 0.03, "markov_fault.Ts"),
        ("experiments.fault_brakes.fault_time_s", 20.0, "fault before t_end_s"),
        ("plant.mass_scale", 1.2, "1.0 when plant.kind is 'nominal'"),
        ("simulation.substeps", 1, "integration step"),
    ],
)
def test_semantic_errors_name_key_value_rule(config, root, dotted, value, match):
    _set(config, dotted, value)
    with pytest.raises(ConfigError, match=match):
        check_config(config, root)


def test_negative_mass_in_parameter_file(config, root, tmp_path):
    text = (root / "data" / "uarm2_parameters.csv").read_text().replace("0.625", "-0.625")
    (tmp_path / "p.csv").write_text(text)
    _set(config, "model.parameters", str(tmp_path / "p.csv"))
    with pytest.raises(ConfigError, match="model.parameters.*m\\[3\\] = -0.625: must be > 0"):
        check_config(config, root)


def test_non_stochastic_transition_matrix_names_row(tmp_path):
    rows = np.full((4, 4), 0.25)
    rows[2, 1] = 0.35
    np.savetxt(tmp_path / "P.csv", rows, delimiter=",")
    with pytest.raises(ConfigError, match=r"'markov\.transition' row 3 = 1\.1: rule 'each row "
                                          r"sums to 1'"):
        read_transition(tmp_path / "P.csv")
    rows[2, 1] = -0.25
    rows[2, 0] = 0.75
    np.savetxt(tmp_path / "P.csv", rows, delimiter=",")
    with pytest.raises(ConfigError, match=r"row 3, column 2 = -0\.25: rule 'entries in \[0, 1\]'"):
        read_transition(tmp_path / "P.csv")


def test_check_config_reads_the_transition_file(config, root, tmp_path):
    """markov.transition is resolved against the root and checked before any job runs."""
    import shutil

    shutil.copytree(root / "data", tmp_path / "data")
    (tmp_path / "data" / "P.csv").write_text("from_mode,1,2\n1,0.5,0.5\n2,0.3,0.6\n")
    config["markov"]["transition"] = "data/P.csv"
    with pytest.raises(ConfigError, match=r"config key 'markov\.transition' row 2 = 0\.9"):
        check_config(config, tmp_path)
    config["markov"]["transition"] = "data/none.csv"
    with pytest.raises(ConfigError, match=r"'markov\.transition' = '.*none\.csv': rule 'an "
                                          r"existing CSV file'"):
        check_config(config, tmp_path)


def test_config_error_is_one_class():
    assert config_module.ConfigError is errors.ConfigError
    assert issubclass(ConfigError, ValueError)
    err = ConfigError("simulation.Ts", -1, "Ts > 0", why="detail", where="row 1")
    assert str(err) == "config key 'simulation.Ts' row 1 = -1: rule 'Ts > 0' (detail)"
    assert (err.key, err.value, err.rule) == ("simulation.Ts", -1, "Ts > 0")


def test_load_config_fills_the_schema_defaults(root):
    cfg = load_config(root)
    assert cfg["markov"]["padding"] == "hold" and cfg["simulation"]["Ts"] == 0.005
    over = load_config(root, {"markov": {"gamma_max": 50.0}})
    assert over["markov"]["gamma_max"] == 50.0
    assert over["markov"]["Ts"] == cfg["markov"]["Ts"]  # merged, not replaced
    assert merge({"a": {"b": 1, "c": 2}, "d": 3}, {"a": {"c": 4}}) == {"a": {"b": 1, "c": 4},
                                                                       "d": 3}


def test_plant_parameters(config, arm):
    """The true plant is the base (Table I) for kind nominal, perturbed otherwise."""
    plant = config["plant"]
    assert plant["kind"] == "nominal"
    assert plant_parameters(plant, arm) is arm
    scaled = {**plant, "kind": "scaled", "mass_scale": 1.2, "friction_scale": 0.5}
    assert plant_parameters(scaled, arm) == perturbed_parameters(arm, mass_scale=1.2,
                                                                 friction_scale=0.5)
    # payload_kg counts only for kind payload
    assert plant_parameters({**scaled, "payload_kg": 0.1}, arm) == plant_parameters(scaled, arm)
    payload = {**plant, "kind": "payload", "payload_kg": 0.1}
    heavy = plant_parameters(payload, arm)
    assert heavy.m[2] == pytest.approx(arm.m[2] + 0.1) and heavy.m[:2] == arm.m[:2]
    with pytest.raises(ConfigError, match=r"config key 'plant\.kind' = 'rubber': rule 'one of "
                                          r"nominal, scaled, payload'"):
        plant_parameters({**plant, "kind": "rubber"}, arm)
    with pytest.raises(TypeError):
        plant_parameters(plant)  # the base parameters are required
