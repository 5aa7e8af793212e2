"""The Monte Carlo study of the robustness claims: its studies, its shards, its rules.

The study (config ``robustness.study``; A-ROB-14, -15) simulates every run of Sections VI-VII
(:data:`replicate.core.vocabulary.RUNS`) on sampled plants
(:func:`replicate.arm.plant.sample_plants`) with the batched simulator
(:func:`replicate.studies.robustness.runs.run_batch`). The controllers keep the nominal model.
It is made of

* the **main study** (:data:`MAIN_STUDY`): the ``robustness`` section as configured, every
  item it switches on acting at once;
* the **item studies** (``robustness.study.item_studies``): the first ``item_plants`` of the
  same plants with only the listed items on and every other item off
  (:func:`item_section`), so that a change of a conclusion can be traced to an item. The
  plants are the same because every item is drawn from its own stream (A-ROB-8). A study
  without a random item (:data:`RANDOM_ITEMS`) gives the same plant every time: it is
  simulated on one plant (:func:`is_deterministic`).

The plants are split into shards of ``shard_size`` consecutive plants, one job each
(Snakemake's ``scattergather``); shard ``i`` of ``k`` holds the plants
``[(i - 1) shard_size, min(i shard_size, plants))`` (:func:`shard_range`). A plant's run does
not depend on the shard it is in (each plant has its own noise stream).

This module uses only the standard library and numpy: :func:`check_study` runs inside
:func:`replicate.config.check_config` before any job.

Examples
--------
>>> study = {"plants": 10, "shard_size": 4}
>>> shard_count(study), shard_range(study, "3-of-3")
(3, (8, 10))
>>> rob = {"parametric": {"enabled": True}, "payload": {"enabled": True},
...        "coulomb": {"enabled": True}, "actuator": {"enabled": True},
...        "dac": {"enabled": True}, "encoder": {"enabled": True},
...        "velocity": {"estimator": "filtered"}, "noise": {"enabled": False},
...        "delay": {"enabled": True}}
>>> sec = item_section(rob, ["coulomb"])
>>> sec["coulomb"]["enabled"], sec["parametric"]["enabled"], sec["velocity"]["estimator"]
(True, False, 'exact')
>>> is_deterministic(sec), is_deterministic(item_section(rob, ["encoder", "delay"]))
(False, True)
"""

from __future__ import annotations

import copy
import math
import re

import numpy as np

from replicate.core.checks import check_slice
from replicate.core.errors import ConfigError

__all__ = [
    "ITEMS",
    "RANDOM_ITEMS",
    "MAIN_STUDY",
    "item_section",
    "sampling_section",
    "study_sections",
    "is_deterministic",
    "shard_count",
    "parse_scatteritem",
    "shard_range",
    "study_size",
    "study_plants",
    "check_study",
]

ITEMS = ("parametric", "payload", "coulomb", "actuator", "dac", "encoder", "velocity",
         "noise", "delay")
"""The items of the ``robustness`` section that an item study can keep on (the enum of
``robustness.study.item_studies`` in the schema)."""

RANDOM_ITEMS = ("parametric", "payload", "coulomb", "noise")
"""Items drawn per plant: with all of them off every plant of a study is the same."""

_OFF = {item: {"enabled": False} for item in ITEMS if item != "velocity"}
_OFF["velocity"] = {"estimator": "exact"}  # the controllers read the true velocity

MAIN_STUDY = "all"
"""Name of the main study (every item as configured); no item study may take it."""


def item_section(rob: dict, keep) -> dict:
    """The ``robustness`` section with only the items ``keep`` as configured, every other
    item of :data:`ITEMS` switched off (``velocity``: the exact velocity)."""
    check_slice("robustness.study.item_studies", dict.fromkeys(keep), allowed=ITEMS)
    out = copy.deepcopy(rob)
    for item in ITEMS:
        if item not in keep:
            out[item] = {**out[item], **_OFF[item]}
    return out


def study_sections(rob: dict) -> dict[str, dict]:
    """``{study: robustness section}``: the main study first, then every item study."""
    out = {MAIN_STUDY: rob}
    for name, keep in rob["study"]["item_studies"].items():
        out[name] = item_section(rob, keep)
    return out


def is_deterministic(rob: dict) -> bool:
    """True when no item of :data:`RANDOM_ITEMS` is on: every plant is the nominal one with
    the same I/O, so one plant gives the whole distribution."""
    return not any(bool(rob[item]["enabled"]) for item in RANDOM_ITEMS)


def shard_count(study: dict) -> int:
    """Number of shards: ``ceil(plants / shard_size)``."""
    return math.ceil(int(study["plants"]) / int(study["shard_size"]))


def parse_scatteritem(item: str) -> tuple[int, int]:
    """``(i, k)`` of Snakemake's scatter item ``"i-of-k"``.

    >>> parse_scatteritem("2-of-5")
    (2, 5)
    """
    m = re.fullmatch(r"(\d+)-of-(\d+)", str(item))
    if not m or not 1 <= int(m.group(1)) <= int(m.group(2)):
        raise ValueError(f"scatter item {item!r}: expected 'i-of-k' with 1 <= i <= k")
    return int(m.group(1)), int(m.group(2))


def shard_range(study: dict, item: str) -> tuple[int, int]:
    """Plants ``[first, stop)`` of shard ``item`` (``"i-of-k"``; ``k`` must be
    :func:`shard_count`: the shard count follows from the study size and the shard size)."""
    i, k = parse_scatteritem(item)
    if k != shard_count(study):
        raise ValueError(f"scatter item {item!r}: the study has {shard_count(study)} shards "
                         f"(robustness.study.plants = {study['plants']}, shard_size = "
                         f"{study['shard_size']}); do not override it with --set-scatter")
    size = int(study["shard_size"])
    return (i - 1) * size, min(i * size, int(study["plants"]))


def study_size(rob: dict, name: str) -> int:
    """Number of plants of study ``name``: ``plants`` for the main study, the first
    ``item_plants`` of them for an item study, one for a deterministic study."""
    study, sections = rob["study"], study_sections(rob)
    if name not in sections:
        raise ValueError(f"study {name!r}: expected one of {list(sections)}")
    if is_deterministic(sections[name]):
        return 1
    n = int(study["plants"])
    return n if name == MAIN_STUDY else min(n, int(study["item_plants"]))


def study_plants(rob: dict, name: str, first: int, stop: int) -> tuple[int, int]:
    """The plants ``[a, b)`` of the shard ``[first, stop)`` that study ``name`` simulates:
    those below its :func:`study_size` (possibly none)."""
    size = study_size(rob, name)
    return min(first, size), min(stop, size)


def _fail(key: str, value, rule: str, why: str | None = None):
    raise ConfigError(key, value, rule, why)


def check_study(rob: dict, arm) -> dict:
    """The rules of ``robustness`` (with its ``study``) that the schema cannot express.

    The plant family's rules (:func:`replicate.arm.plant.check_robustness`: every relative error
    above -100 % for every possible draw, ordered ranges); every centre of mass inside its
    link for every possible draw (``lc_j (1 + largest error) <= L_j`` of Table I ``arm``);
    no item study named :data:`MAIN_STUDY`, and known items (also in the schema).

    >>> from replicate.arm.model import nominal_parameters
    >>> from replicate.config import load_config, merge
    >>> rob = merge(load_config()["robustness"], {"study": {"item_studies": {"all": ["dac"]}}})
    >>> check_study(rob, nominal_parameters())  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    replicate.core.errors.ConfigError: config key 'robustness.study.item_studies' = ...
    """
    from replicate.arm.plant import TRUNCATION, check_robustness

    check_robustness(rob)
    spec = rob["parametric"]["lc"]
    reach = spec["spread"] * (TRUNCATION if spec["distribution"] == "normal" else 1.0)
    lc_max = np.asarray(arm.lc, dtype=float) * (1.0 + reach)
    over = np.flatnonzero(lc_max > np.asarray(arm.L, dtype=float))
    if over.size:
        j = int(over[0])
        _fail("robustness.parametric.lc.spread", spec["spread"],
              "every possible centre of mass inside its link (lc_j (1 + error) <= L_j)",
              f"lc{j + 1} could reach {lc_max[j]:.4g} m > L{j + 1} = {arm.L[j]} m")
    study = rob["study"]
    studies = study["item_studies"]
    if MAIN_STUDY in studies:
        _fail("robustness.study.item_studies", sorted(studies),
              f"no item study named {MAIN_STUDY!r} (the main study's name)")
    for name, keep in studies.items():
        key = f"robustness.study.item_studies.{name}"
        if not re.fullmatch(r"[A-Za-z0-9_]+", name):
            _fail(key, name, "a study name of letters, digits and '_' (a folder name)")
        if not keep:
            _fail(key, keep, "at least one item")
        for i, item in enumerate(keep):
            if item not in ITEMS:
                _fail(f"{key}[{i}]", item, f"one of {list(ITEMS)}")
    # (no shard_size in a sampling_section: the plants' job does not need it)
    for key in ("plants", "item_plants", *(k for k in PARTITION_KEYS if k in study)):
        if not (isinstance(study[key], int) and study[key] >= 1):
            _fail(f"robustness.study.{key}", study[key], "an integer >= 1")
    return rob


PARTITION_KEYS = ("shard_size",)
"""Keys of ``robustness.study`` that split the study into jobs and change no result."""


def sampling_section(rob: dict) -> dict:
    """``robustness`` without :data:`PARTITION_KEYS`: what the sampled plants depend on (the
    parameters of rule ``robustness_plants``, so that another shard size reshards the
    same plants instead of drawing them again).

    >>> sampling_section({"study": {"plants": 8, "shard_size": 4, "seed": 1}})
    {'study': {'plants': 8, 'seed': 1}}
    """
    out = copy.deepcopy(rob)
    for key in PARTITION_KEYS:
        out["study"].pop(key, None)
    return out
