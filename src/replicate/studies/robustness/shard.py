"""One shard of the Monte Carlo study, and the gathering of every shard.

:func:`run_shard` simulates every run of :data:`replicate.core.vocabulary.RUNS` on the plants of
one shard, for the main study and every item study (:mod:`replicate.studies.robustness.study`), and
evaluates on every plant what the comparison report evaluates on the nominal runs:

* the metrics of :mod:`replicate.studies.robustness.metrics` (``study_metrics``);
* every claim of ``claims.csv`` with the same claim metrics and verdict rules
  (:func:`replicate.paper.claims.evaluate_claims`), on the plant's trajectories
  (:meth:`replicate.simulation.batch.BatchResult.frame`, with the Markov mode the law used);
* the paper's trajectory numbers: Table IV's energies (``compare.energy_method``) and the
  disturbance ratios (:func:`replicate.paper.metrics.disturbance_ratio`), as the report does
  (:func:`number_specs`);
* the positions of the VI-C runs of the first ``band_plants`` plants (the band figure).

Every study of the shard runs in one batch, each with its own I/O
(:class:`replicate.studies.robustness.grouped_io.GroupedHardware`; the coulomb smoothing, the
divergence limits and the settling band are the same for every study). A plant
that diverges in a run (A-ROB-11) has NaN metrics for that run; a plant that does not
complete a run (its outcome, A-LOCK-5, is not ``completed``) has NaN numbers for it, and
every claim with that run as an input is ``not evaluated`` on that plant with the problem
``<run> <outcome>`` (A-LOCK-8); a NaN metric of a plant that did not diverge is an error.
:func:`gather` checks that the shards hold every plant of every study exactly once.

Examples
--------
>>> [k for k in CLAIM_COLUMNS if k.startswith("value")]
['value_1', 'value_2', 'value_3']
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from replicate.controllers.markov import mode_of, operation_point
from replicate.core.vocabulary import (
    DISTURBANCE_EXPERIMENTS,
    EXPERIMENTS,
    PHASES,
    ROBUSTNESS_BAND_EXPERIMENTS,
    ROBUSTNESS_KINDS,
    ROBUSTNESS_METRICS,
    RUNS,
    TABLE4_RUNS,
    all_gains,
    run_gains,
)
from replicate.paper.claims import Context, evaluate_claims
from replicate.paper.metrics import disturbance_ratio, energy, joint_columns
from replicate.simulation.hardware import Hardware
from replicate.simulation.outcome import OUTCOME_COLUMNS
from replicate.studies.robustness.grouped_io import GroupedHardware
from replicate.studies.robustness.metrics import DIVERGENCE_COLUMNS, check_metrics
from replicate.studies.robustness.runs import run_batch
from replicate.studies.robustness.study import MAIN_STUDY, study_sections, study_size

__all__ = ["METRIC_COLUMNS", "CLAIM_COLUMNS", "NUMBER_COLUMNS", "BAND_COLUMNS",
           "NUMBER_KINDS", "number_specs", "run_shard", "gather", "gains_key", "markov_modes",
           "last_phase", "claim_rows", "number_rows"]

METRIC_COLUMNS = ("study", "plant", "experiment", "controller", *ROBUSTNESS_METRICS,
                  *DIVERGENCE_COLUMNS, "last_phase", *OUTCOME_COLUMNS)
"""Columns of ``study_metrics``: the study, the metrics, the divergence columns and the last
phase each plant entered (a run that never completes its phases shows where it stopped) and
its task outcome (A-LOCK-5)."""
_VALUES = 3  # the most inputs a claim of claims.csv has
CLAIM_COLUMNS = ("study", "plant", "claim", "verdict",
                 *(f"value_{k + 1}" for k in range(_VALUES)), "problem")
NUMBER_COLUMNS = ("study", "plant", "id", "run", "value")
BAND_COLUMNS = ("plant", "experiment", "controller", "t", "q1", "q2", "q3")
NUMBER_KINDS = ("T4", "DR")
"""The paper's numbers read from the trajectories: Table IV and the disturbance ratios."""


def number_specs(experiments: dict) -> list[tuple[str, str, list[str], float]]:
    """``(id, kind, runs, start_s)`` of every trajectory number, with the ids of the
    reference tables: ``T4-<controller>`` on its Table IV run
    (:data:`~replicate.core.vocabulary.TABLE4_RUNS`), ``DR-<section>`` on every run of a
    disturbance experiment, at the experiment's disturbance start (config ``experiments``).

    >>> [s[0] for s in number_specs({"fully_actuated": {"disturbance": {"start_s": 2.0}},
    ...                              "underactuated": {"disturbance": {"start_s": 0.3}}})]
    ['T4-game_theory', 'T4-quasi_lpv', 'T4-markovian', 'DR-VI-A', 'DR-VI-B']
    """
    out = [(f"T4-{c}", "T4", [f"{e}/{c}"], np.nan) for c, (e, _) in TABLE4_RUNS.items()]
    for e in DISTURBANCE_EXPERIMENTS:
        out.append((f"DR-{EXPERIMENTS[e].section}", "DR", [f"{x}/{c}" for x, c in RUNS
                                                           if x == e],
                    float(experiments[e]["disturbance"]["start_s"])))
    return out


def gains_key(path: str) -> str:
    """``<folder>/<stem>`` of a gains file: the key of :class:`replicate.paper.claims.Context`."""
    p = Path(path)
    return f"{p.parent.name}/{p.stem}"


def markov_modes(res, i: int, boundary_deg: float) -> np.ndarray:
    """The Markov mode of every sample of plant ``i``: ``8 * phase + point`` of the
    *measured* positions the law read (:func:`replicate.controllers.markov.mode_of`,
    :func:`~replicate.controllers.markov.operation_point`), NaN outside a control phase."""
    names = np.asarray(res.phases, dtype=object)[res.phase[:, i]]
    qm = res.extra["q_meas"][:, i]
    return np.array([float(mode_of(ph, operation_point(q, boundary_deg))) if ph in PHASES
                     else np.nan for ph, q in zip(names, qm, strict=True)])


def last_phase(res) -> list[str]:
    """The last phase each plant of a batched result entered."""
    entered = np.where(np.isnan(res.entered), -1, np.arange(res.entered.shape[1]))
    return [res.phases[k] for k in entered.max(axis=1)]


def _hardware(sections: dict, study: np.ndarray) -> GroupedHardware:
    """One I/O model per group of rows of the same I/O (``study``: each row's study)."""
    groups: dict[Hardware, list[int]] = {}
    for i, name in enumerate(study):
        groups.setdefault(Hardware.from_config(sections[name]), []).append(i)
    return GroupedHardware(list(groups.items()))


def _context(results: dict, i: int, gains: dict, boundary: float, outcomes: dict):
    """The trajectories of plant ``i`` (every run it completed) and the gains, and
    ``{run: outcome}`` of the runs it did not complete (A-LOCK-8: they are counted apart,
    never evaluated)."""
    ctx, failed = Context(gains=gains), {}
    for (e, c), res in results.items():
        run = f"{e}/{c}"
        outcome = outcomes[(e, c)][i]
        if res.diverged[i] or outcome != "completed":
            failed[run] = "diverged" if res.diverged[i] else outcome
            continue
        frame = res.frame(i)
        if "markov" in run_gains(e, c):
            frame["mode"] = markov_modes(res, i, boundary)
        ctx.trajectories[run] = frame
    return ctx, failed


def claim_rows(claims, ctx, failed, compare: dict, study: str, plant: int) -> list:
    """Rows of :data:`CLAIM_COLUMNS`: every claim on the runs of ``ctx`` (one plant).

    ``failed`` maps each run the plant did not complete to its outcome (or is a list of
    diverged runs); a claim with such an input is ``not evaluated`` with the problem
    ``<run> <outcome>`` (A-LOCK-8)."""
    if not isinstance(failed, dict):
        failed = dict.fromkeys(failed, "diverged")
    rows = []
    for r in evaluate_claims(claims, ctx, compare["claim_params"], compare["energy_method"]):
        problem = r.problem
        for run, outcome in failed.items():
            if problem == f"input {run} not available":
                problem = f"{run} {outcome}"
        vals = [v for _, v, _ in r.values] + [np.nan] * (_VALUES - len(r.values))
        rows.append((study, plant, r.id, r.verdict, *map(float, vals[:_VALUES]), problem))
    return rows


def number_rows(specs, ctx, failed, method: str, study: str, plant: int) -> list:
    """Rows of :data:`NUMBER_COLUMNS` of one plant for the numbers of :func:`number_specs`:
    Table IV's energies (``method``, as :func:`replicate.paper.tables.table4`) and the
    disturbance ratios (:func:`replicate.paper.metrics.disturbance_ratio`); NaN for a run the plant
    did not complete (``failed``: its runs, A-LOCK-8)."""
    rows = []
    for rid, kind, runs, start in specs:
        for run in runs:
            if run in failed:
                rows.append((study, plant, rid, run, np.nan))
                continue
            df = ctx.trajectories[run]
            if kind == "T4":
                val = energy(df["t"].to_numpy(dtype=float), joint_columns(df, "tau"), method)
            else:
                val = disturbance_ratio(df, start)["ratio"]
            if np.isnan(val):
                raise FloatingPointError(f"{rid} is NaN on plant {plant} ({study}, {run}), "
                                         "which did not diverge")
            rows.append((study, plant, rid, run, float(val)))
    return rows


def _band(results: dict, ids, keep) -> list:
    """The positions of the VI-C runs of the plants ``keep`` (positions) that did not
    diverge (a long table, :data:`BAND_COLUMNS`)."""
    import pandas as pd

    out = []
    for (e, c), res in results.items():
        if e not in ROBUSTNESS_BAND_EXPERIMENTS:
            continue
        for i in keep:
            if res.diverged[i]:
                continue
            q = res.q[:, i]
            out.append(pd.DataFrame({"plant": int(ids[i]), "experiment": e, "controller": c,
                                     "t": res.t, "q1": q[:, 0], "q2": q[:, 1], "q3": q[:, 2]}))
    return out


# long: the batch of the shard, then the loop over its plants, kept in one place
def run_shard(cfg: dict, tables: dict, gains: dict[str, str], arm, claims, *,
              band_plants: int, engine: str | None = None) -> dict:
    """Simulate the shard and evaluate every plant; return ``{kind: DataFrame}``.

    Parameters
    ----------
    cfg : dict
        ``experiments``, ``simulation``, ``brakes``, ``plant``, ``robustness`` and
        ``compare`` of the validated configuration.
    tables : dict
        ``{study: plant table}`` of the shard
        (:func:`replicate.studies.robustness.study.study_plants`).
    gains : dict
        ``{gains path of the vocabulary: file}`` of every design.
    arm : ArmParameters
        Table I (the controllers' model).
    claims : DataFrame
        ``claims.csv`` (:func:`replicate.paper.claims.load_claims`).
    band_plants : int
        The main study's plants with an id below it are kept for the band figure.
    """
    import pandas as pd

    from replicate.core import io

    sections = study_sections(cfg["robustness"])
    unknown = sorted(set(tables) - set(sections))
    if unknown:
        raise ValueError(f"plant tables of unknown studies {unknown}; studies: {list(sections)}")
    specs = number_specs(cfg["experiments"])
    mats = {gains_key(p): io.read_gains(gains[p]) for p in all_gains()}
    markov = next(v for e, c in RUNS for k, v in run_gains(e, c).items() if k == "markov")
    boundary = float(mats[gains_key(markov)][1]["area_boundary_deg"])
    out = {k: [] for k in ROBUSTNESS_KINDS}
    c_rows, n_rows = [], []
    names = [n for n in tables if len(tables[n])]
    if names:
        table = pd.concat([tables[n] for n in names], ignore_index=True)
        study = np.repeat(np.asarray(names, dtype=object), [len(tables[n]) for n in names])
        hardware = _hardware(sections, study)
        results, outcomes = {}, {}
        for e, c in RUNS:
            files = {k: gains[v] for k, v in run_gains(e, c).items()}
            metrics, res = run_batch(e, c, cfg, files, arm, table, record="full",
                                     engine=engine, hardware=hardware)
            metrics.insert(0, "study", study)
            metrics["last_phase"] = last_phase(res)
            out["study_metrics"].append(metrics)
            results[(e, c)] = res
            outcomes[(e, c)] = metrics["outcome"].to_numpy()
        ids = table["plant"].to_numpy()
        for i in range(len(table)):
            ctx, failed = _context(results, i, mats, boundary, outcomes)
            c_rows += claim_rows(claims, ctx, failed, cfg["compare"], study[i], int(ids[i]))
            n_rows += number_rows(specs, ctx, failed, cfg["compare"]["energy_method"],
                                  study[i], int(ids[i]))
        keep = np.flatnonzero((study == MAIN_STUDY) & (ids < band_plants))
        out["band"] += _band(results, ids, keep)
    frames = {"study_metrics": _concat(out["study_metrics"], METRIC_COLUMNS),
              "claims": pd.DataFrame(c_rows, columns=list(CLAIM_COLUMNS)),
              "numbers": pd.DataFrame(n_rows, columns=list(NUMBER_COLUMNS)),
              "band": _concat(out["band"], BAND_COLUMNS)}
    check_metrics(frames["study_metrics"])
    return frames


def _concat(parts: list, columns):
    import pandas as pd

    if not parts:
        return pd.DataFrame({c: pd.Series(dtype=_DTYPES.get(c, "float64")) for c in columns})
    return pd.concat(parts, ignore_index=True)[list(columns)]


_DTYPES = {"study": "object", "experiment": "object", "controller": "object",
           "plant": "int64", "diverged": "bool", "diverged_joint": "int64",
           "diverged_reason": "object", "last_phase": "object"}


def _expected(rob: dict) -> dict[str, np.ndarray]:
    """The plant ids of every study of the whole study."""
    return {name: np.arange(study_size(rob, name)) for name in study_sections(rob)}


def gather(parts: dict, rob: dict) -> dict:
    """Concatenate the shards' tables (``{kind: [DataFrame, ...]}``); check that every
    plant of every study has every run exactly once and no unflagged NaN; return
    ``{kind: DataFrame}`` in plant order (whatever the shards) plus ``metrics``: the main
    study's rows with exactly the columns ``plant, experiment, controller``,
    :data:`~replicate.core.vocabulary.ROBUSTNESS_METRICS` and the task outcome
    (:data:`~replicate.simulation.outcome.OUTCOME_COLUMNS`, A-LOCK-5)."""
    import pandas as pd

    cols = {"study_metrics": METRIC_COLUMNS, "claims": CLAIM_COLUMNS,
            "numbers": NUMBER_COLUMNS, "band": BAND_COLUMNS}
    out = {k: _concat([p for p in parts[k] if len(p)], cols[k]) for k in ROBUSTNESS_KINDS}
    sm = check_metrics(out["study_metrics"])
    for name, ids in _expected(rob).items():
        rows = sm[sm["study"] == name]
        got = pd.MultiIndex.from_frame(rows[["plant", "experiment", "controller"]])
        want = pd.MultiIndex.from_tuples([(int(p), e, c) for p in ids for e, c in RUNS],
                                         names=["plant", "experiment", "controller"])
        if got.has_duplicates or not got.sort_values().equals(want.sort_values()):
            missing = want.difference(got)
            raise ValueError(f"study {name!r}: the shards hold {len(got)} plant runs, expected "
                             f"{len(want)} (each plant x run once); missing e.g. "
                             f"{list(missing[:3])}, duplicated: {bool(got.has_duplicates)}")
    rank = pd.Categorical(sm["experiment"] + "/" + sm["controller"], ordered=True,
                          categories=[f"{e}/{c}" for e, c in RUNS]).codes
    sm = sm.assign(_rank=rank).sort_values(["study", "plant", "_rank"], kind="stable")
    out["study_metrics"] = sm.drop(columns="_rank").reset_index(drop=True)
    for kind, keys in (("claims", ["study", "plant"]), ("numbers", ["study", "plant"]),
                       ("band", ["plant"])):  # shard order -> plant order (stable inside)
        out[kind] = out[kind].sort_values(keys, kind="stable").reset_index(drop=True)
    main = out["study_metrics"][out["study_metrics"]["study"] == MAIN_STUDY]
    out["metrics"] = main[["plant", "experiment", "controller", *ROBUSTNESS_METRICS,
                           *OUTCOME_COLUMNS]].reset_index(drop=True)
    return out
