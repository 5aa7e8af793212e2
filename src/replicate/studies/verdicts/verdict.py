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
4. ``depends on the plant`` otherwise (some cells are mixed, or the holding cells follow no
   single axis).
5. ``not evaluated`` when no cell was evaluated.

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
"""

from __future__ import annotations

import math

from replicate.studies.verdicts.grid import AXES
from replicate.theory.statistics import wilson

__all__ = ["CELL_CLASSES", "wilson", "percentile_range", "cell_class", "robust_verdict",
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
    ``holds`` and ``completed``; rules 2-5 of the module)."""
    cls = [cell_class(int(h), int(n), confidence)
           for h, n in zip(cells["holds"], cells["completed"], strict=True)]
    ev = cells.assign(_cls=cls)
    ev = ev[ev["_cls"] != "not evaluated"]
    if ev.empty:
        return "not evaluated"
    if (ev["_cls"] == "holds").all():
        return "robust: holds"
    if (ev["_cls"] == "fails").all():
        return "robust: fails"
    hangs = []
    for axis in AXES:
        per = ev.groupby(axis, sort=False)["_cls"].agg(lambda s: set(s))
        holding = [v for v, s in per.items() if s == {"holds"}]
        clean = all(s == {"holds"} or "holds" not in s for s in per.values)
        if clean and holding and len(holding) < len(per):
            hangs.append(f"hangs on {axis} (holds with {', '.join(map(str, holding))})")
    if hangs:
        return "; ".join(hangs)
    return "depends on the plant"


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
    (the ``pct`` percentiles of every completed plant of every combination, and the finite
    min, max), the axis that moves it most (the largest spread of the per-value medians of
    the finite values; empty when no axis changes it), and whether the paper's value lies
    inside the range."""
    import numpy as np
    import pandas as pd

    axes = pd.DataFrame([{"combination": c.name, **{a: getattr(c, a) for a in AXES}}
                         for c in combos])
    df = plant_numbers.merge(axes, on="combination", how="left")
    rows = []
    for (rid, run), g in df.groupby(["id", "run"], sort=False):
        s = percentile_range(g["value"], pct)
        fin = g[np.isfinite(g["value"].to_numpy(dtype=float))]
        spread = {}
        for a in AXES:
            med = fin.groupby(a)["value"].median()
            spread[a] = float(med.max() - med.min()) if len(med) > 1 else 0.0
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
