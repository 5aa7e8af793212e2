"""Named readings of the Markov-jump design (Section VII): which conventions, which files.

A *reading* is a named set of conventions for what the paper leaves unstated or prints
inconsistently (sign, order of PD and discretization, performance output, padding, PD
gains, disturbance scaling, the arm parameters of the design model). ``config['markov']``
holds the base settings; ``markov.readings`` maps each reading's name to the settings it
overrides, and ``markov.reading`` names the default reading, whose gains are the
Markov gains of the workflow (``results/gains/markov/uarm2.parquet``). Every other reading
has its own gains, ``results/gains/markov/uarm2_<reading>.parquet``, and its own VII-C run
under ``results/markov_readings/<reading>/`` (A-MJ-12). All of them face the same
simulated plant (``model.parameters``, Table I).

Standard library only: the Snakefile imports this module at DAG-build time.

Examples
--------
>>> base = {"Ts": 0.02, "sign": "consistent", "reading": "paper",
...         "readings": {"paper": {"description": "as printed"},
...                      "flip": {"description": "other sign", "sign": "printed"}},
...         "gamma_account": {}}
>>> reading_names(base), other_readings(base)
(['paper', 'flip'], ['flip'])
>>> resolve(base, "flip")
{'Ts': 0.02, 'sign': 'printed', 'reading': 'flip', 'description': 'other sign'}
>>> gains_file(base, "flip"), gains_file(base, "paper")
('results/gains/markov/uarm2_flip.parquet', 'results/gains/markov/uarm2.parquet')
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

from replicate.core import vocabulary as V
from replicate.core.checks import check_slice

__all__ = ["OVERRIDABLE", "NOT_SETTINGS", "reading_names", "default_reading",
           "other_readings", "resolve", "gains_file", "trajectory_file", "lmi_file",
           "check_readings", "compared_runs", "settings_json"]

OVERRIDABLE = ("sign", "pd_discretization", "performance_output", "padding", "pd_gains",
               "disturbance_scale", "design_parameters")
"""Settings a reading may override (``config/schema.yaml``: ``markov.readings``)."""

NOT_SETTINGS = ("readings", "gamma_account")
"""Keys of ``markov`` that are not design settings (left out of a resolved reading)."""


def reading_names(markov: dict) -> list[str]:
    """Every reading, in the order of the configuration."""
    return list(markov["readings"])


def default_reading(markov: dict) -> str:
    """The reading whose gains are ``results/gains/markov/uarm2.parquet``."""
    return markov["reading"]


def other_readings(markov: dict) -> list[str]:
    """The readings other than the default one."""
    return [r for r in reading_names(markov) if r != default_reading(markov)]


def resolve(markov: dict, name: str) -> dict:
    """The design settings of reading ``name``: the base settings with its overrides.

    ``reading`` becomes the reading's name and ``description`` its description; the keys
    of :data:`NOT_SETTINGS` are left out, so that a rule's parameters change only when
    this reading's settings do.
    """
    if name not in markov["readings"]:
        raise ValueError(f"markov.readings: no reading {name!r} (readings: "
                         f"{reading_names(markov)})")
    out = {k: v for k, v in markov.items() if k not in NOT_SETTINGS}
    over = dict(markov["readings"][name])
    description = over.pop("description")
    check_slice(f"markov.readings.{name}", over, allowed=OVERRIDABLE)  # overridable keys only
    out.update(over)
    out["reading"], out["description"] = name, description
    return out


def gains_file(markov: dict, name: str) -> str:
    """Gains of reading ``name``: the default Markov gains, or ``uarm2_<name>.parquet``."""
    if name == default_reading(markov):
        return V.gains_path("markovian")
    return V.markov_reading_gains_path(name)


def trajectory_file(markov: dict, name: str) -> str:
    """The VII-C run of reading ``name`` (the default reading's is the workflow's run)."""
    if name == default_reading(markov):
        return V.trajectory_path(V.MARKOV_READINGS_EXPERIMENT, "markovian")
    return V.markov_reading_path(name, f"{V.MARKOV_READINGS_EXPERIMENT}.parquet")


def lmi_file(name: str) -> str:
    """The LMI check of reading ``name`` (JSON)."""
    return V.markov_reading_path(name, "lmi.json")


def check_readings(markov: dict) -> None:
    """``markov.reading`` names a reading and every reading resolves (``ValueError``
    naming the key, the value and the rule)."""
    names = reading_names(markov)
    if default_reading(markov) not in names:
        raise ValueError(f"markov.reading = {default_reading(markov)!r}: must be one of "
                         f"markov.readings {names}")
    for name in names:
        resolve(markov, name)


def compared_runs(claims_csv) -> dict[str, str]:
    """``{"experiment/controller": trajectory file}`` of the other runs that the claims
    about the Markov run compare with (the ``inputs`` of the ``claims.csv`` rows that name
    that run)."""
    exp = V.MARKOV_READINGS_EXPERIMENT
    run = f"{exp}/{V.EXPERIMENTS[exp].controllers[0]}"
    with open(Path(claims_csv), newline="") as fh:
        inputs = [[s.strip() for s in row["inputs"].split(";") if s.strip()]
                  for row in csv.DictReader(fh)]
    others = dict.fromkeys(i for ins in inputs if run in ins for i in ins
                           if i != run and not i.startswith("gains:"))
    return {i: V.trajectory_path(*i.split("/")) for i in others}


def settings_json(markov: dict, name: str) -> str:
    """A rule's ``params``: exactly the settings of reading ``name``, as JSON."""
    return json.dumps(resolve(markov, name), sort_keys=True)
