"""Schema and semantic validation of config/config.yaml: each rule names key, value, rule."""

from __future__ import annotations

import copy

import jsonschema
import numpy as np
import pytest
import yaml

from replicate.config import ConfigError, check_config, read_transition_matrix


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


def test_non_stochastic_transition_matrix_names_row(tmp_path, root):
    rows = np.full((4, 4), 0.25)
    rows[2, 1] = 0.35
    np.savetxt(tmp_path / "P.csv", rows, delimiter=",")
    with pytest.raises(ConfigError, match="row 3 = 1.1: rule 'each row sums to 1'"):
        read_transition_matrix(tmp_path / "P.csv")
    rows[2, 1] = -0.25
    rows[2, 0] = 0.75
    np.savetxt(tmp_path / "P.csv", rows, delimiter=",")
    with pytest.raises(ConfigError, match="row 3, column 2 = -0.25"):
        read_transition_matrix(tmp_path / "P.csv")
