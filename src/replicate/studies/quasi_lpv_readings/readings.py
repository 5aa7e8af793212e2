"""Named readings of the quasi-LPV design (Section IV, VI-A/VI-B): which settings, which files.

A *reading* is a named configuration of what the paper leaves unstated about the design
(A-QLPV-17): the units and weights of the errors in the performance output ``z1 = C1 x``
(``performance``) and the bound ``k_max`` of ``X >= I / k_max``. ``quasi_lpv.<phase>`` holds
the base settings of each phase; ``quasi_lpv.readings`` maps each reading's name to the
settings it overrides in every phase, and ``quasi_lpv.reading`` names the default reading,
whose designs are the workflow's (``results/gains/quasi_lpv/<phase>.parquet``). Every other
reading has its own designs and runs under ``results/quasi_lpv_readings/<reading>/``.

Standard library only: the Snakefile imports this module at DAG-build time.

Examples
--------
>>> qlpv = {"solver": "SCHUR_IPM", "reading": "literal",
...         "AAA": {"k_max": 20.0, "L": 5},
...         "readings": {"literal": {"description": "as printed"},
...                      "deg": {"description": "degrees", "k_max": 3400.0,
...                              "performance": {"position_unit": "deg"}}}}
>>> reading_names(qlpv), other_readings(qlpv)
(['literal', 'deg'], ['deg'])
>>> phase_settings(qlpv, "deg", "AAA")
{'k_max': 3400.0, 'L': 5, 'performance': {'position_unit': 'deg'}}
>>> phase_settings(qlpv, "literal", "AAA")
{'k_max': 20.0, 'L': 5}
>>> gains_file(qlpv, "deg", "AAA"), gains_file(qlpv, "literal", "AAA")
('results/quasi_lpv_readings/deg/gains/AAA.parquet', 'results/gains/quasi_lpv/AAA.parquet')
"""

from __future__ import annotations

import json

from replicate.core import vocabulary as V
from replicate.core.checks import check_slice
from replicate.core.errors import ConfigError

__all__ = ["FRICTION_EXPERIMENT", "OVERRIDABLE", "READINGS_DIR", "READINGS_TABLE",
           "READINGS_SECTION",
           "reading_names", "default_reading", "other_readings", "phase_settings",
           "design_json", "gains_file", "reading_gains_pattern", "trajectory_file",
           "reading_path", "friction_file", "check_readings", "compared_inputs",
           "name_file_args"]

FRICTION_EXPERIMENT = "fully_actuated"
"""The run of the friction-only plants: Section VI-A (A-QLPV-16)."""

OVERRIDABLE = ("performance", "k_max")
"""Settings a reading may override in every phase (``config/schema.yaml``:
``quasi_lpv.readings``); ``description`` is required besides."""

READINGS_DIR = "results/quasi_lpv_readings"
"""Folder of the non-default readings' designs and runs, and of every reading's friction run."""

READINGS_TABLE = tuple(f"results/tables/quasi_lpv_readings.{ext}" for ext in ("csv", "md"))
"""The readings side by side (CSV, Markdown)."""

READINGS_SECTION = f"{READINGS_DIR}/section.md"
"""The report section on the readings (appended to the comparison when it exists)."""


def reading_names(qlpv: dict) -> list[str]:
    """Every reading, in the order of the configuration."""
    return list(qlpv["readings"])


def default_reading(qlpv: dict) -> str:
    """The reading whose designs are ``results/gains/quasi_lpv/<phase>.parquet``."""
    return qlpv["reading"]


def other_readings(qlpv: dict) -> list[str]:
    """The readings other than the default one."""
    return [r for r in reading_names(qlpv) if r != default_reading(qlpv)]


def _overrides(qlpv: dict, name: str) -> dict:
    if name not in qlpv["readings"]:
        raise ConfigError("quasi_lpv.reading" if name == qlpv.get("reading")
                          else "quasi_lpv.readings", name,
                          f"a reading of quasi_lpv.readings {reading_names(qlpv)}")
    key = f"quasi_lpv.readings.{name}"
    over = check_slice(key, qlpv["readings"][name], required=("description",),
                       allowed=("description", *OVERRIDABLE))
    over.pop("description")
    return over


def phase_settings(qlpv: dict, name: str, phase: str) -> dict:
    """The ``quasi_lpv.<phase>`` settings of reading ``name``: the base with its overrides.

    A reading that overrides nothing gives the base settings unchanged (so the literal
    reading's designs keep their parameters, and their rules do not rerun).
    """
    return {**qlpv[phase], **_overrides(qlpv, name)}


def design_json(qlpv: dict, name: str, phase: str, seed: int) -> str:
    """A design rule's ``params``: reading ``name``'s settings of ``phase`` with the solver
    and the seed (as ``design_params`` of the workflow), JSON."""
    return json.dumps({**phase_settings(qlpv, name, phase), "solver": qlpv["solver"],
                       "seed": seed}, sort_keys=True)


def reading_path(name: str, file: str) -> str:
    """A file of reading ``name`` under :data:`READINGS_DIR`."""
    return f"{READINGS_DIR}/{name}/{file}"


def reading_gains_pattern(name: str = "{reading}") -> str:
    """Gains of a non-default reading (wildcard ``{phase}``)."""
    return reading_path(name, "gains/{phase}.parquet")


def gains_file(qlpv: dict, name: str, phase: str) -> str:
    """Design of ``phase`` in reading ``name``: the workflow's for the default reading."""
    if name == default_reading(qlpv):
        return V.gains_path(V.CONTROLLERS[1], phase)
    return reading_gains_pattern(name).format(phase=phase)


def trajectory_file(qlpv: dict, name: str, experiment: str) -> str:
    """The quasi-LPV run of ``experiment`` with reading ``name`` (the workflow's run for the
    default reading)."""
    if name == default_reading(qlpv):
        return V.trajectory_path(experiment, V.CONTROLLERS[1])
    return reading_path(name, f"{experiment}.parquet")


def friction_file(name: str) -> str:
    """The VI-A run of reading ``name`` (or ``game_theory``) on the friction-only plants."""
    return reading_path(name, "friction.parquet")


def check_readings(qlpv: dict) -> None:
    """``quasi_lpv.reading`` names a reading and every reading holds a description and
    overridable keys only (:class:`ConfigError` naming the key, the value and the rule)."""
    if default_reading(qlpv) not in qlpv["readings"]:
        raise ConfigError("quasi_lpv.reading", default_reading(qlpv),
                          f"one of quasi_lpv.readings {reading_names(qlpv)}")
    if "game_theory" in qlpv["readings"]:
        raise ConfigError("quasi_lpv.readings", "game_theory",
                          "not a reading name (it names the game-theory friction run)")
    for name in reading_names(qlpv):
        _overrides(qlpv, name)


def compared_inputs(claims_csv) -> dict[str, str]:
    """``{input: file}`` of the claims' inputs that are not quasi-LPV: the other
    controllers' runs (``experiment/controller``) and designs (``gains:controller/phase``)
    the claims compare a reading with."""
    import csv

    with open(claims_csv, newline="", encoding="utf-8") as fh:
        inputs = [s.strip() for row in csv.DictReader(fh) for s in row["inputs"].split(";")]
    out = {}
    for inp in dict.fromkeys(i for i in inputs if i):
        kind, _, rest = inp.rpartition(":")
        controller, name = rest.split("/")
        if V.CONTROLLERS[1] in (controller, name):
            continue
        out[inp] = (V.gains_path(controller, name) if kind == "gains"
                    else V.trajectory_path(controller, name))
    return out


def name_file_args(files: dict[str, str]) -> str:
    """``NAME=FILE`` shell arguments.

    >>> name_file_args({"a": "x y.parquet"})
    "'a=x y.parquet'"
    """
    import shlex

    return " ".join(shlex.quote(f"{k}={v}") for k, v in files.items())
