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

The fourth axis is a **fractional** one (A-VER-2): each variant of ``docs/choices.yaml``
listed by ``verdicts.sensitivity_variants`` (``auto``: every variant that flips a claim on
the nominal plant in the sensitivity table, :func:`flip_variants`) adds one combination, the
default combination with that variant's configuration overrides (one factor at a time,
named ``<default combination>+<variant>``, :func:`variant_combinations`). Such a cell takes
the default combination's run set of every run the variant leaves unchanged, and a run set
of its own (:attr:`RunSet.variant`) for each run it changes (:func:`cell_run_sets`).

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
>>> v = variant_combinations(cfg, [("k__5", "k")])[0]
>>> v.name, v.lock_rule, v.variant, v.choice
('literal+tolerance+paper+k__5', 'tolerance', 'k__5', 'k')
>>> cell_run_sets(cfg, v, {("underactuated", "game_theory")})[
...     ("underactuated", "game_theory")].name
'underactuated/game_theory/tolerance+k__5'
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
from dataclasses import dataclass

from replicate.core import vocabulary as V
from replicate.core.errors import ConfigError

__all__ = ["AXES", "AXIS_CONFIG", "VARIANTS_KEY", "VERDICTS_DIR", "Combination", "RunSet",
           "axis_values", "combinations", "default_combination", "run_set", "run_sets",
           "cell_run_sets", "flip_variants", "sensitivity_variants", "check_variant_names",
           "variant_combinations", "variant_run_sets", "run_set_slice", "variant_cell_path",
           "lock_experiments", "apply_lock_rule", "check_grid", "runset_path", "plants_path",
           "shards", "shard_plants", "cell_path",
           "TABLE", "PLANT_CLAIMS", "PLANT_NUMBERS", "SUMMARY", "SECTION", "FIGURE"]

AXES = ("reading_quasi_lpv", "lock_rule", "reading_markov")
"""The axes of the grid, in the order of a combination's name and of the table's columns."""

AXIS_CONFIG = {"reading_quasi_lpv": "verdicts.quasi_lpv_readings",
               "lock_rule": "verdicts.lock_rules",
               "reading_markov": "verdicts.markov_readings"}
"""The configuration key of each axis."""

VARIANTS_KEY = "verdicts.sensitivity_variants"
"""The configuration key of the fractional axis: ``auto`` or a list of variant names."""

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
    """One cell of the grid; ``variant`` (of ``choice``): a sensitivity variant's overrides
    on top of the axes (the fractional axis; ``""``: a cell of the full factorial)."""

    reading_quasi_lpv: str
    lock_rule: str
    reading_markov: str
    variant: str = ""
    choice: str = ""

    @property
    def name(self) -> str:
        """``<quasi-LPV reading>+<lock rule>+<Markov reading>[+<variant>]``."""
        return "+".join([*(getattr(self, a) for a in AXES), *([self.variant] if self.variant
                                                              else [])])


@dataclass(frozen=True)
class RunSet:
    """One run (experiment, controller) under the axes it depends on (None: not)."""

    experiment: str
    controller: str
    reading_quasi_lpv: str | None = None
    lock_rule: str | None = None
    reading_markov: str | None = None
    variant: str | None = None
    """A sensitivity variant: the run under that variant's configuration (its slice,
    :func:`run_set_slice`, is the variant's, lock rule included), on its designs."""

    @property
    def setting(self) -> str:
        parts = [getattr(self, a) for a in (*AXES, "variant") if getattr(self, a) is not None]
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


def cell_run_sets(cfg: dict, comb: Combination, changed=()) -> dict[tuple[str, str], RunSet]:
    """``{(experiment, controller): run set}`` of one cell. In a variant's cell
    (``comb.variant``) the runs of ``changed`` (the runs the variant changes) are the
    variant's own run sets, the others the run sets of the same axes without it."""
    out = {}
    for e, c in V.RUNS:
        rs = run_set(cfg, e, c, comb)
        if comb.variant and (e, c) in set(changed):
            rs = dataclasses.replace(rs, variant=comb.variant)
        out[(e, c)] = rs
    return out


def run_sets(cfg: dict) -> list[RunSet]:
    """Every distinct run set of the grid, each once (in first-use order)."""
    seen: dict[str, RunSet] = {}
    for comb in combinations(cfg):
        for rs in cell_run_sets(cfg, comb).values():
            seen.setdefault(rs.name, rs)
    return list(seen.values())


def run_set_slice(cfg: dict, rs: RunSet) -> dict:
    """The configuration slice a run set's job depends on (its ``--params``): the run set,
    its experiment, the plant family's I/O and the simulation sections of ``cfg`` (for a
    variant's run set, ``cfg`` is the variant's configuration).

    >>> cfg = {"experiments": {"e": {"t_end_s": 1.0}}, "simulation": {}, "brakes": {},
    ...        "plant": {}, "robustness": {"study": {}, "summary": {}, "divergence": {}}}
    >>> sorted(run_set_slice(cfg, RunSet("e", "c"))["robustness"])
    ['divergence']
    """
    rob = {k: v for k, v in cfg["robustness"].items() if k not in ("study", "summary")}
    keys = ("experiment", "controller", *AXES, *(("variant",) if rs.variant else ()))
    return {"run_set": {k: getattr(rs, k) for k in keys},
            "experiments": {rs.experiment: cfg["experiments"][rs.experiment]},
            "simulation": cfg["simulation"], "brakes": cfg["brakes"], "plant": cfg["plant"],
            "robustness": rob}


# --- the fractional axis: the sensitivity variants that flip a claim (A-VER-2) -------------
def flip_variants(rows) -> list[tuple[str, str]]:
    """``(choice, variant)`` of every variant whose verdict of some claim (a quantity
    ``C-...``) differs from the default's, both evaluated (values 1/0; NaN: not evaluated),
    in the rows (mappings) of a sensitivity table; sorted.

    >>> nan = float("nan")
    >>> flip_variants([
    ...     {"choice": "a", "variant": "a__1", "quantity": "C-1", "value": 0.0,
    ...      "default_value": 1.0},
    ...     {"choice": "a", "variant": "a__2", "quantity": "C-1", "value": nan,
    ...      "default_value": 1.0},
    ...     {"choice": "b", "variant": "b__1", "quantity": "T4-x", "value": 2.0,
    ...      "default_value": 1.0}])
    [('a', 'a__1')]
    """
    out = set()
    for r in rows:
        v, d = r["value"], r["default_value"]
        if not str(r["quantity"]).startswith("C-") or v is None or d is None:
            continue
        if v == v and d == d and v != d:  # both evaluated (not NaN) and different
            out.add((str(r["choice"]), str(r["variant"])))
    return sorted(out)


def sensitivity_variants(cfg: dict, flips: list[tuple[str, str]] | None,
                         known=None) -> tuple[list[str], list[str]]:
    """``(names, left out)``: the variant names of the fractional axis and, under ``auto``,
    the flip variants left out. ``verdicts.sensitivity_variants`` when a list (each name
    known, ``ConfigError`` otherwise: :func:`check_variant_names`), else (``auto``) the
    variants of ``flips`` (:func:`flip_variants` of the sensitivity table; None: no table, no
    variant) that ``known`` (the sensitivity study's variant names; None: all) has, and none
    when the default combination is not in the grid: a stale or mismatched table never stops
    a run, it only leaves variants out (the workflow says which).

    >>> sensitivity_variants({"verdicts": {"sensitivity_variants": "auto"}}, None)
    ([], [])
    >>> cfg = {"verdicts": {"sensitivity_variants": "auto", "quasi_lpv_readings": None,
    ...                     "lock_rules": None, "markov_readings": None},
    ...        "quasi_lpv": {"reading": "x", "readings": {"x": {}}},
    ...        "markov": {"reading": "p", "readings": {"p": {}}},
    ...        "experiments": {"e": {"lock_rule": "tolerance"}}}
    >>> sensitivity_variants(cfg, [("a", "a__1"), ("b", "b__1")], known=["a__1"])
    (['a__1'], ['b__1'])
    """
    given = cfg["verdicts"].get("sensitivity_variants", "auto")
    if given != "auto":
        check_variant_names(list(given), given if known is None else known)
        return list(given), []
    names = [v for _, v in flips or []]
    keep = [v for v in names if known is None or v in known]
    if keep and default_combination(cfg) not in combinations(cfg):
        keep = []
    return keep, [v for v in names if v not in keep]


def check_variant_names(names, known) -> None:
    """Every name a variant of the sensitivity study (``known``: its variant names, of
    ``sensitivity.choices``), each once; ``ConfigError`` naming :data:`VARIANTS_KEY`.

    >>> check_variant_names(["a__1", "b__2"], ["a__1"])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    replicate.core.errors.ConfigError: config key 'verdicts.sensitivity_variants[1]' = 'b__2': ...
    """
    known = list(known)
    for i, v in enumerate(names):
        if v not in known:
            raise ConfigError(f"{VARIANTS_KEY}[{i}]", v, "a variant of the sensitivity study "
                              "(sensitivity.choices of sensitivity.registry: "
                              "<choice>__<label>)", f"variants: {known}")
    if len(set(names)) != len(list(names)):
        raise ConfigError(VARIANTS_KEY, list(names), "each variant once")


def variant_combinations(cfg: dict, variants) -> list[Combination]:
    """One combination per ``(variant, choice)``: the default combination with the
    variant's overrides. The default combination must be a cell of the grid (the variants'
    reference cell, A-VER-4).
    """
    variants = list(variants)
    base = default_combination(cfg)
    if variants and base not in combinations(cfg):
        raise ConfigError(VARIANTS_KEY, [v for v, _ in variants],
                          f"variants only with the default combination {base.name!r} in the "
                          "grid (its cell is their reference); set verdicts.sensitivity_"
                          "variants: [] or put the default values in the grid's axes")
    return [dataclasses.replace(base, variant=v, choice=c) for v, c in variants]


def variant_run_sets(cfg: dict, comb: Combination, changed) -> list[RunSet]:
    """The run sets of its own of a variant's cell: one per run of ``changed``."""
    return [rs for rs in cell_run_sets(cfg, comb, changed).values() if rs.variant]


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


def variant_cell_path(variant: str, shard: str, kind: str) -> str:
    """The plant rows (``claims`` or ``numbers``) of a variant's cell on one shard."""
    return f"{VERDICTS_DIR}/cells/variants/{variant}/{shard}.{kind}.parquet"


def check_grid(cfg: dict, known_variants=None) -> None:
    """The rules of ``verdicts`` the schema cannot express: every listed value known (a
    reading of its section, a lock rule), no value twice, no empty axis, plants and
    shard_size >= 1; ``sensitivity_variants`` ``auto`` or a list of names, each once and (when
    ``known_variants``, the sensitivity study's variant names, is given) known.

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
    sv = ver.get("sensitivity_variants", "auto")
    if sv != "auto":
        if not isinstance(sv, list) or not all(isinstance(v, str) for v in sv):
            raise ConfigError(VARIANTS_KEY, sv, "'auto' or a list of variant names")
        check_variant_names(sv, sv if known_variants is None else known_variants)
