"""The robust verdict of a claim over the grid, and the range of a reproduced number.

The rule (A-VER-4, written before any grid was run):

1. Each cell (claim x combination) is classed from its ``holds`` of ``completed`` plants and
   the Wilson interval at ``confidence``: ``holds`` when the lower bound exceeds 1/2 (the
   claim holds on most plants, with that confidence), ``fails`` when the upper bound is
   below 1/2, ``mixed`` otherwise, ``not evaluated`` with no completed plant.
2. ``robust: holds`` when every evaluated cell holds; ``robust: fails`` when every one fails.
3. ``hangs on <axis>`` when one axis of the grid splits the cells: for each of its values
   either every evaluated cell with that value holds, or none does, and both kinds of value
   occur. The verdict names the values that make the claim hold. Axes are tried in the
   order of :data:`replicate.studies.verdicts.grid.AXES`; every axis that splits is named.
4. ``hangs on <choice>`` for a choice of the fractional axis (the sensitivity variants,
   A-VER-2; a table with columns ``variant`` and ``choice``): its values are ``default``
   (the default combination's cell of the grid) and each of its variants (their cells); the
   choice splits them as an axis does in 3. Rules 1-2 take every cell, grid and variants;
   the axes of 3 take the grid's cells only, and a choice is named only when the grid's
   cells alone are decided (rule 2 or 3 on them: not ``depends on the plant``). So a claim
   that holds on most plants under the whole grid but flips under a variant hangs on that
   variant's choice.
5. ``depends on the plant`` otherwise (some cells are mixed, or the holding cells follow no
   single axis or choice).
6. ``not evaluated`` when no cell was evaluated.

Examples
--------
>>> cell_class(30, 32), cell_class(1, 32), cell_class(17, 32), cell_class(0, 0)
('holds', 'fails', 'mixed', 'not evaluated')
>>> import pandas as pd
>>> t = pd.DataFrame({"lock_rule": ["a", "a", "b", "b"], "reading_quasi_lpv": ["x", "y"] * 2,
...                   "reading_markov": ["p"] * 4, "holds": [30, 31, 0, 2],
...                   "completed": [32] * 4})
>>> robust_verdict(t)
'hangs on lock_rule (holds with a)'
>>> g = t.assign(variant="", choice="")
>>> v = pd.DataFrame({"lock_rule": ["a"], "reading_quasi_lpv": ["x"], "reading_markov": ["p"],
...                   "holds": [0], "completed": [32], "variant": ["k__5"], "choice": ["k"]})
>>> robust_verdict(pd.concat([g, v]))
'hangs on lock_rule (holds with a); hangs on k (holds with default)'
"""

from __future__ import annotations

import math

from replicate.studies.verdicts.grid import AXES
from replicate.theory.statistics import wilson

__all__ = ["CELL_CLASSES", "wilson", "percentile_range", "cell_class", "robust_verdict",
           "choice_cells",
           "claim_verdicts", "number_verdicts"]

CELL_CLASSES = ("holds", "fails", "mixed", "not evaluated")


def percentile_range(values, pct=(5.0, 95.0)) -> dict:
    """``n, n_finite, median, low, high`` of a sample: the median and the ``pct``
    percentiles (numpy's linear interpolation) of its finite values.

    >>> percentile_range([1.0, 2.0, 3.0, float("nan")], (0.0, 100.0))["high"]
    3.0
    """
    import numpy as np

    v = np.asarray(values, dtype=float).ravel()
    fin = v[np.isfinite(v)]
    out = {"n": int(v.size), "n_finite": int(fin.size)}
    if fin.size:
        lo, med, hi = np.percentile(fin, [pct[0], 50.0, pct[1]])
        return {**out, "median": float(med), "low": float(lo), "high": float(hi)}
    return {**out, "median": math.nan, "low": math.nan, "high": math.nan}


def cell_class(holds: int, completed: int, confidence: float = 0.95) -> str:
    """The class of one cell (rule 1 of the module)."""
    if completed == 0:
        return "not evaluated"
    lo, hi = wilson(holds, completed, confidence)
    if lo > 0.5:
        return "holds"
    if hi < 0.5:
        return "fails"
    return "mixed"


def robust_verdict(cells, confidence: float = 0.95) -> str:
    """The verdict of one claim over its cells (a table with the :data:`AXES` columns,
    ``holds`` and ``completed``, and optionally ``variant`` and ``choice``; rules 2-6 of the
    module)."""

    cls = [cell_class(int(h), int(n), confidence)
           for h, n in zip(cells["holds"], cells["completed"], strict=True)]
    ev = cells.assign(_cls=cls)
    if "variant" not in ev.columns:
        ev = ev.assign(variant="", choice="")
    ev = ev[ev["_cls"] != "not evaluated"]
    if ev.empty:
        return "not evaluated"
    if (ev["_cls"] == "holds").all():
        return "robust: holds"
    if (ev["_cls"] == "fails").all():
        return "robust: fails"
    grid, var = ev[ev["variant"] == ""], ev[ev["variant"] != ""]
    hangs = [f"hangs on {axis} (holds with {', '.join(map(str, h))})" for axis in AXES
             if (h := _split(grid, axis))]
    grid_decided = bool(hangs) or grid.empty or grid["_cls"].nunique() == 1 and (
        grid["_cls"].iloc[0] in ("holds", "fails"))
    if grid_decided:
        for choice, g in choice_cells(grid, var):
            if h := _split(g, "variant"):
                hangs.append(f"hangs on {choice} (holds with {', '.join(map(str, h))})")
    if hangs:
        return "; ".join(hangs)
    return "depends on the plant"


def choice_cells(grid, variants):
    """``(choice, cells)`` for each choice of the fractional axis (A-VER-2): the default
    combination's cell of ``grid`` (``variant`` = ``"default"``) with the cells of that
    choice's variants in ``variants`` (tables with the :data:`AXES` columns, ``variant`` and
    ``choice``; the variants' cells share the default combination's axes)."""
    import pandas as pd

    if variants.empty:
        return []
    base = variants.iloc[0][list(AXES)]
    ref = grid[(grid[list(AXES)] == base).all(axis=1)].assign(variant="default")
    return [(choice, pd.concat([ref, g]))
            for choice, g in variants.groupby("choice", sort=False)]


def _split(ev, axis: str) -> list:
    """The values of ``axis`` with which the evaluated cells ``ev`` hold, when the axis
    splits them (rule 3: each value's cells all hold or none does, both kinds occur)."""
    if ev.empty:
        return []
    per = ev.groupby(axis, sort=False)["_cls"].agg(lambda s: set(s))
    holding = [v for v, s in per.items() if s == {"holds"}]
    clean = all(s == {"holds"} or "holds" not in s for s in per.values)
    return holding if clean and holding and len(holding) < len(per) else []


def claim_verdicts(table, confidence: float = 0.95):
    """One row per claim: ``claim, combinations, evaluated, holding, robust_verdict``
    (``holding``: cells classed ``holds``)."""
    import pandas as pd

    rows = []
    for claim, g in table.groupby("claim", sort=False):
        cls = [cell_class(int(h), int(n), confidence)
               for h, n in zip(g["holds"], g["completed"], strict=True)]
        rows.append({"claim": claim, "combinations": len(g),
                     "evaluated": sum(c != "not evaluated" for c in cls),
                     "holding": cls.count("holds"), "failing": cls.count("fails"),
                     "mixed": cls.count("mixed"),
                     "robust_verdict": robust_verdict(g, confidence)})
    return pd.DataFrame(rows)


def number_verdicts(plant_numbers, combos, paper: dict[str, float], pct=(5.0, 95.0)):
    """One row per reproduced number (id, run): its range over the grid and the plants
    (the ``pct`` percentiles of every completed plant of every combination, the variants'
    too, and the finite min, max), the axis or choice that moves it most (the largest spread
    of the per-value medians of the finite values: an axis over the grid's cells, a choice of
    the fractional axis over the default cell and its variants' cells; empty when none
    changes it), and whether the paper's value lies inside the range."""
    import numpy as np
    import pandas as pd

    axes = pd.DataFrame([{"combination": c.name, **{a: getattr(c, a) for a in AXES}}
                         for c in combos])
    grid = {c.name for c in combos if not c.variant}
    choices: dict[str, list[str]] = {}
    for c in combos:
        if c.variant:
            base = "+".join(getattr(c, a) for a in AXES)
            choices.setdefault(c.choice, [base]).append(c.name)
    df = plant_numbers.merge(axes, on="combination", how="left")
    rows = []
    for (rid, run), g in df.groupby(["id", "run"], sort=False):
        s = percentile_range(g["value"], pct)
        fin = g[np.isfinite(g["value"].to_numpy(dtype=float))]
        spread = {}
        groups = [(a, fin[fin["combination"].isin(grid)], a) for a in AXES]
        groups += [(ch, fin[fin["combination"].isin(names)], "combination")
                   for ch, names in choices.items()]
        for name, part, by in groups:
            med = part.groupby(by)["value"].median()
            spread[name] = float(med.max() - med.min()) if len(med) > 1 else 0.0
        most = max(spread, key=spread.get) if fin.size and max(spread.values()) > 0 else ""
        p = float(paper.get(rid, math.nan))
        rows.append({"id": rid, "run": run, "paper": p, "n": s["n"],
                     "completed": s["n_finite"], "median": s["median"], "low": s["low"],
                     "high": s["high"],
                     "min": float(fin["value"].min()) if len(fin) else math.nan,
                     "max": float(fin["value"].max()) if len(fin) else math.nan,
                     "moved_most_by": most, "spread": spread.get(most, 0.0) if most else 0.0,
                     "paper_inside": bool(s["n_finite"]) and s["low"] <= p <= s["high"]})
    return pd.DataFrame(rows)
