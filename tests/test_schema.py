"""config/schema.yaml is the one registry of configuration defaults and documentation.

Every property has a description; every property that is not required has a default (a
short, explicit list of options whose absence means "automatic/none" excepted); the shipped
config/config.yaml validates and agrees with the defaults; the rules still reject bad values.
Validation is snakemake.utils.validate with set_default=True, as in the Snakefile.
"""

from __future__ import annotations

import copy
import json
import math
import re
from pathlib import Path

import pytest
import yaml
from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

ROOT = Path(__file__).resolve().parents[1]
SCHEMA_PATH = ROOT / "config" / "schema.yaml"
CONFIG_PATH = ROOT / "config" / "config.yaml"
PHASES = ("AAA", "APA_u", "APA_l")

# Properties that are optional and deliberately have no default: their absence means
# "automatic" or "none" (axis limits, title, a per-figure size that falls back to
# figures.style). quasi_lpv.<phase>.k_max is not here: it defaults to 20.0, and "no bound"
# is the explicit value null, not an absent key.
NO_DEFAULT = {
    "$defs/figure_options/properties/xlim",
    "$defs/figure_options/properties/ylim",
    "$defs/figure_options/properties/title",
    "$defs/figure_options/properties/width_in",
    "$defs/figure_options/properties/height_in",
    "properties/figures/properties/fig18/properties/xlim",
    "properties/figures/properties/fig18/properties/ylim",
    "properties/figures/properties/fig18/properties/title",
}

# The defaults that used to live in the Python code (and the ones config.yaml states):
# after validation every one of them is present with this value.
EXPECTED = {
    "seed": 20040601,
    "model.parameters": "data/uarm2_parameters.csv",
    "plant.kind": "nominal",
    "plant.mass_scale": 1.0,
    "plant.inertia_scale": 1.0,
    "plant.friction_scale": 1.0,
    "plant.payload_kg": 0.0,
    "simulation.Ts": 0.005,
    "simulation.substeps": 5,
    "brakes.stiffness_Nm_per_rad": 20.0,
    "brakes.damping_ratio": 0.2,
    "brakes.lag_s": 0.02,
    "compare.reference_dir": "data/reference",
    "compare.rel_tol": 0.10,
    "markov.Ts": 0.02,
    "markov.transition": "data/markov_transition.csv",
    "markov.points_deg": [5.0, 15.0],
    "markov.area_boundary_deg": 10.0,
    "markov.gamma_bisection_tol": 0.01,
    "markov.gamma_max": 1000.0,
    "markov.riccati_tol": 1.0e-10,
    "markov.riccati_max_iter": 20000,
    "markov.pd_discretization": "sampled",
    "markov.performance_output": "torque",
    "markov.padding": "hold",
    "figures.style.width_in": 3.5,
    "figures.style.height_in": 2.6,
    "figures.style.dpi": 150,
    "figures.style.font_size": 7.0,
    "figures.style.line_width": 1.0,
    "figures.fig18.width_in": 7.0,
    "figures.fig18.height_in": 4.6,
    "quasi_lpv.solver": "SCHUR_IPM",
    **{f"figures.fig{n:02d}.{opt}": True for n in range(2, 22)
       for opt in ("show_reference", "show_events", "legend")},
    **{f"quasi_lpv.{ph}.{key}": val for ph in PHASES for key, val in {
        "velocity.mode": "vertices",
        "velocity.bound_deg_s": [60.0, 60.0, 60.0],
        "design_q_deg": [0.0, 0.0, 0.0],
        "k_max": 20.0,
        "infimum_k_max": 1.0e6,
        "backoff": 0.01,
        "lmi_margin": 1.0e-7,
        "xn_rtol": 1.0e-4,
        "certificate.refine": 4,
        "certificate.random_points": 200,
        "Ts_s": 0.005,
        "solver_options.SCHUR_IPM.tol_gap_abs": 1.0e-6,
        "solver_options.SCHUR_IPM.tol_gap_rel": 1.0e-6,
        "solver_options.SCHUR_IPM.tol_feas": 1.0e-7,
        "solver_options.SCHUR_IPM.tol_infeas": 1.0e-8,
        "solver_options.SCHUR_IPM.max_iter": 100,
        "solver_options.CLARABEL.tol_gap_abs": 1.0e-6,
        "solver_options.CLARABEL.tol_gap_rel": 1.0e-6,
        "solver_options.CLARABEL.tol_feas": 1.0e-7,
        "solver_options.CLARABEL.max_iter": 200,
        "solver_options.SCS.eps_abs": 1.0e-7,
        "solver_options.SCS.eps_rel": 1.0e-7,
        "solver_options.SCS.max_iters": 200000,
    }.items()},
    **{f"experiments.{exp}.disturbance.{key}": val
       for exp in ("fully_actuated", "underactuated")
       for key, val in (("time_base", "absolute"), ("omega_rad_s", 4 * math.pi))},
    **{f"experiments.{exp}.{key}": val
       for exp in ("underactuated", "fault_no_brakes", "fault_brakes", "markov_fault")
       for key, val in (("settle_tol_deg", 1.0), ("settle_tol_deg_s", 5.0))},
}


def load_schema() -> dict:
    with open(SCHEMA_PATH) as fh:
        return yaml.safe_load(fh)


def load_config() -> dict:
    with open(CONFIG_PATH) as fh:
        return yaml.safe_load(fh)


def validated(cfg: dict) -> dict:
    """``cfg`` after Snakemake's validation with defaults filled (a deep copy)."""
    cfg = copy.deepcopy(cfg)
    validate(cfg, str(SCHEMA_PATH))
    return cfg


def walk(node: dict, path: str = ""):
    """Yield ``(path, subschema, parent, keyword)`` for every subschema under
    ``properties``, ``patternProperties``, ``$defs`` and ``items``; ``$ref`` is not followed."""
    for keyword in ("properties", "patternProperties", "$defs"):
        for name, sub in node.get(keyword, {}).items():
            sub_path = f"{path}{keyword}/{name}"
            yield sub_path, sub, node, keyword
            yield from walk(sub, sub_path + "/")
    if isinstance(node.get("items"), dict):
        sub_path = f"{path}items"
        yield sub_path, node["items"], node, "items"
        yield from walk(node["items"], sub_path + "/")


def resolve(sub: dict, schema: dict) -> dict:
    """Follow a local ``$ref`` (``#/$defs/<name>``) of ``sub``, if any."""
    while "$ref" in sub:
        ref = sub["$ref"]
        assert ref.startswith("#/$defs/"), ref
        sub = schema["$defs"][ref.removeprefix("#/$defs/")]
    return sub


def strip_defaults(instance: dict, node: dict, schema: dict) -> None:
    """Delete from ``instance`` every key whose schema property has a default.

    A key holding an object is stripped recursively first; it is then deleted if it has a
    default and nothing (no required content) is left in it.
    """
    node = resolve(node, schema)
    for key in list(instance):
        sub = node.get("properties", {}).get(key)
        if sub is None:
            sub = next((s for pat, s in node.get("patternProperties", {}).items()
                        if re.search(pat, key)), None)
        if sub is None:
            continue
        if isinstance(instance[key], dict):
            strip_defaults(instance[key], sub, schema)
            if "default" in sub and instance[key] == {}:
                del instance[key]
        elif "default" in sub:
            del instance[key]


def get(cfg: dict, dotted: str):
    node = cfg
    for key in dotted.split("."):
        node = node[key]
    return node


def test_every_property_has_a_description():
    missing = [path for path, sub, _, _ in walk(load_schema())
               if not str(sub.get("description", "")).strip()]
    assert missing == []


def test_every_optional_property_has_a_default():
    missing = [path for path, sub, parent, keyword in walk(load_schema())
               if keyword == "properties" and path not in NO_DEFAULT
               and path.rsplit("/", 1)[-1] not in parent.get("required", [])
               and "default" not in sub]
    assert missing == []


def test_no_default_exceptions_exist_and_are_optional():
    by_path = {path: (sub, parent) for path, sub, parent, _ in walk(load_schema())}
    for path in NO_DEFAULT:
        sub, parent = by_path[path]
        assert "default" not in sub, path
        assert path.rsplit("/", 1)[-1] not in parent.get("required", []), path


def test_no_required_property_has_a_default():
    bad = [path for path, sub, parent, keyword in walk(load_schema())
           if keyword == "properties" and "default" in sub
           and path.rsplit("/", 1)[-1] in parent.get("required", [])]
    assert bad == []


def test_required_properties_exist():
    schema = load_schema()
    for path, sub, _, _ in [("", schema, None, None), *walk(schema)]:
        props = set(resolve(sub, schema).get("properties", {}))
        assert set(sub.get("required", [])) <= props, path


def test_shipped_config_validates_and_holds_the_defaults():
    cfg = validated(load_config())
    wrong = {key: (get(cfg, key), val) for key, val in EXPECTED.items() if get(cfg, key) != val}
    assert wrong == {}
    for key, val in EXPECTED.items():  # 1.0 and 1 give different rule params (json)
        assert type(get(cfg, key)) is type(val), key
    for phase in PHASES:
        assert cfg["quasi_lpv"][phase]["n_basis"] == cfg["quasi_lpv"][phase]["basis"]


def test_minimal_config_validates_to_the_shipped_config():
    schema = load_schema()
    shipped = load_config()
    minimal = copy.deepcopy(shipped)
    strip_defaults(minimal, schema, schema)
    # the stripping removed the defaulted keys and kept the required ones
    assert "seed" not in minimal and "plant" not in minimal and "compare" not in minimal
    assert "k_max" not in minimal["quasi_lpv"]["AAA"]
    assert "settle_tol_deg" not in minimal["experiments"]["underactuated"]
    assert set(minimal["quasi_lpv"]["AAA"]) == set(schema["$defs"]["lpv_phase"]["required"])
    # pd_gains has no default; the shipped readings (A-MJ-12) are more than the default one
    assert set(minimal["markov"]) == {"pd_gains", "readings"}
    assert json.dumps(validated(minimal), sort_keys=True) == json.dumps(
        validated(shipped), sort_keys=True)


def test_defaults_fill_partial_sections():
    cfg = load_config()
    del cfg["figures"]
    cfg["quasi_lpv"]["APA_l"]["velocity"] = {"mode": "vertices"}
    cfg["quasi_lpv"]["AAA"]["solver_options"] = {"CLARABEL": {"max_iter": 500, "verbose": False}}
    cfg = validated(cfg)
    assert cfg["figures"]["style"]["width_in"] == 3.5
    assert cfg["figures"]["fig18"] == {"width_in": 7.0, "height_in": 4.6, "show_reference": True,
                                       "show_events": True, "legend": True}
    assert cfg["quasi_lpv"]["APA_l"]["velocity"] == {"mode": "vertices",
                                                      "bound_deg_s": [60.0, 60.0, 60.0]}
    assert cfg["quasi_lpv"]["AAA"]["solver_options"]["CLARABEL"] == {
        "max_iter": 500, "verbose": False, "tol_gap_abs": 1.0e-6, "tol_gap_rel": 1.0e-6,
        "tol_feas": 1.0e-7}


def test_k_max_may_be_null():
    cfg = load_config()
    cfg["quasi_lpv"]["AAA"]["k_max"] = None
    assert validated(cfg)["quasi_lpv"]["AAA"]["k_max"] is None


@pytest.mark.parametrize(
    ("dotted", "value"),
    [
        ("plant.kind", "rubber"),
        ("quasi_lpv.AAA.L", 1),
        ("quasi_lpv.AAA.k_max", 0.0),
        ("quasi_lpv.APA_u.velocity.mode", "fast"),
        ("quasi_lpv.APA_l.solver_options.CLARABEL", {"max_iter": 0}),
        ("quasi_lpv.APA_l.solver_options.MOSEK", {}),
        ("quasi_lpv.extra", 1),
        ("markov.padding", "mirror"),
        ("markov.pd_gains.AAA.Kp", [[1.0]]),
        ("figures.fig18.width_in", -1.0),
        ("figures.fig22", {}),
        ("figures.fig05.colour", "red"),
        ("experiments.fault_no_brakes.brake_time_s", 1.0),
        ("experiments.fault_brakes.fault_joint", 1),
        ("experiments.underactuated.disturbance.time_base", "later"),
        ("simulation.Ts", 0),
        ("seed", -1),
    ],
)
def test_wrong_values_are_rejected(dotted, value):
    cfg = load_config()
    *parents, last = dotted.split(".")
    node = cfg
    for key in parents:
        node = node.setdefault(key, {})
    node[last] = value
    with pytest.raises(WorkflowError):
        validated(cfg)


@pytest.mark.parametrize(
    "dotted",
    ["quasi_lpv.AAA.n_basis", "quasi_lpv.APA_l.basis", "game_theory.APA_u.gamma",
     "markov.pd_gains", "experiments.fault_brakes.brake_time_s",
     "experiments.markov_fault.Ts", "experiments.fully_actuated.disturbance.start_s"],
)
def test_required_keys_are_required(dotted):
    cfg = load_config()
    *parents, last = dotted.split(".")
    del get(cfg, ".".join(parents))[last]
    with pytest.raises(WorkflowError):
        validated(cfg)
