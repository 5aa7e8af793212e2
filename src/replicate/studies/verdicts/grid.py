"""The grid of the verdicts study: quasi-LPV readings x lock rules x Markov readings.

A **combination** (:class:`Combination`) is one quasi-LPV reading (config
``quasi_lpv.readings``), one lock rule of the passive joint
(:data:`replicate.simulation.lock.LOCK_RULES`, set on every experiment that has a
``lock_rule``) and one Markov reading (``markov.readings``). Each combination is run on the
first ``verdicts.plants`` plants of the robustness family (A-VER-2).

The runs separate by controller (A-VER-3): a game-theory run depends only on the lock rule
(and not even on it in an experiment without a lock: VI-A), a quasi-LPV run on the quasi-LPV
reading and the lock rule, the Markovian run on the Markov reading and the lock rule (VII-C
locks the faulty joint 2 after the fault by the same rule,
:func:`replicate.paper.experiments.fault_phases`). Each distinct
**run set** (:class:`RunSet`: one run of :data:`replicate.core.vocabulary.RUNS` under the
axes it depends on) is simulated once, on every plant, as one Monte Carlo job; a cell is
assembled from the run sets of its combination (:func:`cell_run_sets`). The full factorial
costs ``(1 + R) (1 + 3 L) + L M`` batched runs per plant (R quasi-LPV readings, L lock
rules, M Markov readings; three locked experiments per controller) instead of ``9 R L M``.

Standard library only: :func:`check_grid` runs inside :func:`replicate.config.check_config`
before any job, and the workflow imports this module at DAG-build time.

Examples
--------
>>> cfg = {"verdicts": {"plants": 4, "quasi_lpv_readings": ["literal", "degrees"],
...                     "lock_rules": ["tolerance"], "markov_readings": ["paper"]},
...        "quasi_lpv": {"reading": "literal", "readings": {"literal": {}, "degrees": {}}},
...        "markov": {"reading": "paper", "readings": {"paper": {}}},
...        "experiments": {"underactuated": {"lock_rule": "tolerance"}}}
>>> [c.name for c in combinations(cfg)]
['literal+tolerance+paper', 'degrees+tolerance+paper']
>>> default_combination(cfg).name
'literal+tolerance+paper'
>>> sorted(r.name for r in run_sets(cfg) if r.experiment == "underactuated")
['underactuated/game_theory/tolerance', 'underactuated/quasi_lpv/degrees+tolerance', \
'underactuated/quasi_lpv/literal+tolerance']
"""

from __future__ import annotations

import copy
import itertools
from dataclasses import dataclass

from replicate.core import vocabulary as V
from replicate.core.errors import ConfigError

__all__ = ["AXES", "AXIS_CONFIG", "VERDICTS_DIR", "Combination", "RunSet", "axis_values",
           "combinations", "default_combination", "run_set", "run_sets", "cell_run_sets",
           "lock_experiments", "apply_lock_rule", "check_grid", "runset_path", "plants_path",
           "shards", "shard_plants", "cell_path",
           "TABLE", "PLANT_CLAIMS", "PLANT_NUMBERS", "SUMMARY", "SECTION", "FIGURE"]

AXES = ("reading_quasi_lpv", "lock_rule", "reading_markov")
"""The axes of the grid, in the order of a combination's name and of the table's columns."""

AXIS_CONFIG = {"reading_quasi_lpv": "verdicts.quasi_lpv_readings",
               "lock_rule": "verdicts.lock_rules",
               "reading_markov": "verdicts.markov_readings"}
"""The configuration key of each axis."""

VERDICTS_DIR = "results/verdicts"
TABLE = f"{VERDICTS_DIR}/table.parquet"
"""Per claim and combination: plants, completed, holds, fraction, Wilson interval."""
PLANT_CLAIMS = f"{VERDICTS_DIR}/plant_claims.parquet"
"""Per combination, plant and claim: the verdict (and its values, problem)."""
PLANT_NUMBERS = f"{VERDICTS_DIR}/plant_numbers.parquet"
"""Per combination, plant and reproduced number: its value (NaN: run not completed)."""
SUMMARY = tuple(f"{VERDICTS_DIR}/summary.{ext}" for ext in ("csv", "md"))
SECTION = f"{VERDICTS_DIR}/section.md"
FIGURE = tuple(f"figures/verdicts/heatmap.{ext}" for ext in ("pdf", "png"))


def plants_path() -> str:
    """The plant table of the study (the first ``verdicts.plants`` robustness plants)."""
    return f"{VERDICTS_DIR}/plants.parquet"


@dataclass(frozen=True)
class Combination:
    """One cell of the grid."""

    reading_quasi_lpv: str
    lock_rule: str
    reading_markov: str

    @property
    def name(self) -> str:
        """``<quasi-LPV reading>+<lock rule>+<Markov reading>``."""
        return "+".join(getattr(self, a) for a in AXES)


@dataclass(frozen=True)
class RunSet:
    """One run (experiment, controller) under the axes it depends on (None: not)."""

    experiment: str
    controller: str
    reading_quasi_lpv: str | None = None
    lock_rule: str | None = None
    reading_markov: str | None = None

    @property
    def setting(self) -> str:
        parts = [getattr(self, a) for a in AXES if getattr(self, a) is not None]
        return "+".join(parts) if parts else "nominal"

    @property
    def name(self) -> str:
        """``<experiment>/<controller>/<setting>``: the job's wildcard."""
        return f"{self.experiment}/{self.controller}/{self.setting}"


def _all(cfg: dict, axis: str) -> list[str]:
    from replicate.simulation.lock import LOCK_RULES

    if axis == "reading_quasi_lpv":
        return list(cfg["quasi_lpv"]["readings"])
    if axis == "reading_markov":
        return list(cfg["markov"]["readings"])
    return list(LOCK_RULES)


def _default(cfg: dict, axis: str) -> str:
    if axis == "reading_quasi_lpv":
        return cfg["quasi_lpv"]["reading"]
    if axis == "reading_markov":
        return cfg["markov"]["reading"]
    rules = {x["lock_rule"] for x in cfg["experiments"].values() if "lock_rule" in x}
    if len(rules) != 1:
        raise ConfigError("experiments.*.lock_rule", sorted(rules),
                          "one lock rule for every experiment (the default combination)")
    return rules.pop()


def axis_values(cfg: dict, axis: str) -> list[str]:
    """The values of ``axis`` in the grid (config ``verdicts``; null: every value)."""
    given = cfg["verdicts"][AXIS_CONFIG[axis].split(".")[1]]
    return _all(cfg, axis) if given is None else list(given)


def combinations(cfg: dict) -> list[Combination]:
    """Every combination of the grid (the full factorial, axis order :data:`AXES`)."""
    values = [axis_values(cfg, a) for a in AXES]
    return [Combination(*v) for v in itertools.product(*values)]


def default_combination(cfg: dict) -> Combination:
    """The shipped configuration's combination (the robustness study's)."""
    return Combination(*(_default(cfg, a) for a in AXES))


def lock_experiments(cfg: dict) -> list[str]:
    """The experiments with a passive-joint lock (a ``lock_rule`` key)."""
    return [e for e, x in cfg["experiments"].items() if "lock_rule" in x]


def apply_lock_rule(cfg: dict, rule: str | None) -> dict:
    """A copy of ``cfg`` with ``rule`` on every experiment of :func:`lock_experiments`."""
    out = copy.deepcopy(cfg)
    if rule is not None:
        for e in lock_experiments(cfg):
            out["experiments"][e]["lock_rule"] = rule
    return out


def run_set(cfg: dict, experiment: str, controller: str, comb: Combination) -> RunSet:
    """The run set of run ``experiment/controller`` in combination ``comb`` (A-VER-3)."""
    lock = comb.lock_rule if experiment in lock_experiments(cfg) else None
    if controller == V.CONTROLLERS[1]:  # quasi-LPV
        return RunSet(experiment, controller, comb.reading_quasi_lpv, lock, None)
    if controller in V.PHASE_GAINS:  # game theory
        return RunSet(experiment, controller, None, lock, None)
    return RunSet(experiment, controller, None, lock, comb.reading_markov)  # Markovian


def cell_run_sets(cfg: dict, comb: Combination) -> dict[tuple[str, str], RunSet]:
    """``{(experiment, controller): run set}`` of one cell."""
    return {(e, c): run_set(cfg, e, c, comb) for e, c in V.RUNS}


def run_sets(cfg: dict) -> list[RunSet]:
    """Every distinct run set of the grid, each once (in first-use order)."""
    seen: dict[str, RunSet] = {}
    for comb in combinations(cfg):
        for rs in cell_run_sets(cfg, comb).values():
            seen.setdefault(rs.name, rs)
    return list(seen.values())


def runset_path(name: str, kind: str) -> str:
    """A run set's ``metrics`` or ``trajectories`` table."""
    if kind not in ("metrics", "trajectories"):
        raise ValueError(f"kind = {kind!r}: expected 'metrics' or 'trajectories'")
    return f"{VERDICTS_DIR}/runs/{name}.{kind}.parquet"


def shards(ver: dict) -> list[str]:
    """The evaluation shards ``i-of-k`` of ``verdicts`` (``ceil(plants / shard_size)``).

    >>> shards({"plants": 32, "shard_size": 12})
    ['1-of-3', '2-of-3', '3-of-3']
    """
    k = -(-int(ver["plants"]) // int(ver["shard_size"]))
    return [f"{i}-of-{k}" for i in range(1, k + 1)]


def shard_plants(ver: dict, item: str) -> tuple[int, int]:
    """Plants ``[first, stop)`` of evaluation shard ``item`` (one of :func:`shards`).

    >>> shard_plants({"plants": 32, "shard_size": 12}, "3-of-3")
    (24, 32)
    """
    if item not in shards(ver):
        raise ValueError(f"shard {item!r}: expected one of {shards(ver)}")
    i, size = int(item.split("-")[0]), int(ver["shard_size"])
    return (i - 1) * size, min(i * size, int(ver["plants"]))


def cell_path(reading: str, shard: str, kind: str) -> str:
    """The plant rows (``claims`` or ``numbers``) of one quasi-LPV reading's cells on one
    evaluation shard."""
    return f"{VERDICTS_DIR}/cells/{reading}/{shard}.{kind}.parquet"


def check_grid(cfg: dict) -> None:
    """The rules of ``verdicts`` the schema cannot express: every listed value known (a
    reading of its section, a lock rule), no value twice, no empty axis, plants and
    shard_size >= 1.

    >>> cfg = {"verdicts": {"plants": 0, "shard_size": 32, "quasi_lpv_readings": None,
    ...                     "lock_rules": None, "markov_readings": None}}
    >>> check_grid(cfg)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    replicate.core.errors.ConfigError: config key 'verdicts.plants' = 0: rule 'an integer >= 1'
    """
    ver = cfg["verdicts"]
    for key in ("plants", "shard_size"):
        n = ver[key]
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ConfigError(f"verdicts.{key}", n, "an integer >= 1")
    for axis in AXES:
        key = AXIS_CONFIG[axis]
        given = ver[key.split(".")[1]]
        if given is None:
            continue
        if not isinstance(given, list) or not given:
            raise ConfigError(key, given, "a non-empty list (or null: every value)")
        known = _all(cfg, axis)
        for i, v in enumerate(given):
            if v not in known:
                raise ConfigError(f"{key}[{i}]", v, f"one of {known}")
        if len(set(given)) != len(given):
            raise ConfigError(key, given, "each value once")
