"""The Monte Carlo study's numbers as distributions: fractions of plants and ranges.

* :func:`wilson` - the Wilson score interval of a fraction ``k / n`` (scipy's
  ``binomtest(...).proportion_ci(method="wilson")``);
* :func:`summarize` - median and a percentile range of a sample (its finite values;
  infinite and missing values are counted, not hidden);
* :func:`claim_fractions` - per study and claim: on how many plants the claim was
  evaluated and holds, the fraction with its interval, and whether the nominal verdict is
  unchanged by plant error (:func:`conclusion`, A-ROB-16);
* :func:`number_ranges` - per study, reference number and run: the median and range
  beside the paper's value, and whether the paper's value falls inside the range.

Examples
--------
>>> [round(v, 4) for v in wilson(8, 10)]
[0.4902, 0.9433]
>>> s = summarize([1.0, 2.0, 3.0, float("inf"), float("nan")], (5, 95))
>>> s["n"], s["n_finite"], s["n_inf"], s["median"]
(5, 3, 1, 2.0)
>>> conclusion("supported", 64, 64, 0.95, 0.9), conclusion("supported", 3, 64, 0.95, 0.9)
('unchanged', 'reversed')
"""

from __future__ import annotations

import math

import numpy as np

from replicate.theory.statistics import wilson

__all__ = ["VERDICTS", "CONCLUSIONS", "wilson", "summarize", "conclusion", "claim_fractions",
           "number_ranges"]

FAILED_SUFFIXES = (" diverged", " never_locked", " off_target")
"""The endings of a claim's problem when an input run did not complete (A-LOCK-8)."""

VERDICTS = ("supported", "not supported", "not evaluated")
"""The verdicts of :func:`replicate.paper.claims.evaluate_claims`."""

CONCLUSIONS = ("unchanged", "reversed", "depends on the plant", "not evaluated")
"""How a claim's nominal verdict fares over the plants (:func:`conclusion`)."""


def summarize(values, pct=(5.0, 95.0)) -> dict:
    """``n, n_finite, n_inf, n_nan, median, low, high`` of a sample: the median and the
    ``pct`` percentiles (numpy's linear interpolation) of its finite values."""
    v = np.asarray(values, dtype=float).ravel()
    fin = v[np.isfinite(v)]
    out = {"n": int(v.size), "n_finite": int(fin.size), "n_inf": int(np.isinf(v).sum()),
           "n_nan": int(np.isnan(v).sum())}
    if fin.size:
        lo, med, hi = np.percentile(fin, [pct[0], 50.0, pct[1]])
        out.update(median=float(med), low=float(lo), high=float(hi))
    else:
        out.update(median=math.nan, low=math.nan, high=math.nan)
    return out


def conclusion(nominal: str, agree: int, n: int, confidence: float,
               unchanged_fraction: float) -> str:
    """How a nominal verdict fares on ``n`` plants of which ``agree`` give the same one.

    ``unchanged``: the lower Wilson bound of ``agree / n`` is at least
    ``unchanged_fraction``; ``reversed``: its upper bound is below 1/2 (most plants give the
    other verdict); ``depends on the plant`` otherwise; ``not evaluated`` when the nominal
    run or every plant left the claim unevaluated. A study of one deterministic plant
    (``n = 1``) is ``unchanged`` or ``reversed`` outright.
    """
    if nominal not in VERDICTS[:2] or n == 0:
        return "not evaluated"
    if n == 1:
        return "unchanged" if agree == 1 else "reversed"
    lo, hi = wilson(agree, n, confidence)
    if lo >= unchanged_fraction:
        return "unchanged"
    if hi < 0.5:
        return "reversed"
    return "depends on the plant"


def claim_fractions(claims, nominal: dict[str, str], confidence: float,
                    unchanged_fraction: float):
    """One row per study and claim of the per-plant claims table (``robustness_shard``).

    Columns: ``study, claim, nominal, plants, evaluated, holds, fraction, low, high,
    diverged, conclusion``: ``fraction`` = holds / evaluated with its Wilson interval
    (``low``, ``high``); ``diverged`` counts the plants not evaluated because an input run
    diverged, ``not_completed`` those because an input run did not complete (diverged,
    never locked or off target: A-LOCK-8, counted apart, never evaluated); ``conclusion``
    compares with the nominal verdict (:func:`conclusion`).
    """
    import pandas as pd

    rows = []
    for (study, claim), g in claims.groupby(["study", "claim"], sort=False):
        ev = g[g["verdict"] != "not evaluated"]
        k, n = int((ev["verdict"] == "supported").sum()), len(ev)
        lo, hi = wilson(k, n, confidence)
        nom = nominal.get(claim, "not evaluated")
        agree = k if nom == "supported" else n - k
        rows.append({"study": study, "claim": claim, "nominal": nom, "plants": len(g),
                     "evaluated": n, "holds": k, "fraction": k / n if n else math.nan,
                     "low": lo, "high": hi,
                     "diverged": int(g["problem"].str.endswith(" diverged").sum()),
                     "not_completed": int(g["problem"].str.endswith(FAILED_SUFFIXES).sum()),
                     "conclusion": conclusion(nom, agree, n, confidence, unchanged_fraction)})
    return pd.DataFrame(rows)


def number_ranges(numbers, paper: dict[str, float], nominal: dict[tuple[str, str], float],
                  pct):
    """One row per study, reference number and run of the per-plant numbers table.

    Columns: ``study, id, run, paper, nominal, n, n_finite, n_inf, n_nan, median, low,
    high, inside``; ``inside`` is ``low <= paper <= high`` (the range of ``pct``
    percentiles); ``nominal`` the value of the paper-figure run (nominal plant, exact I/O).
    NaN values are the plants that did not complete the run (A-LOCK-8): ``n_finite`` of
    ``n`` completed.
    """
    import pandas as pd

    rows = []
    for (study, rid, run), g in numbers.groupby(["study", "id", "run"], sort=False):
        s = summarize(g["value"], pct)
        p = float(paper[rid])
        rows.append({"study": study, "id": rid, "run": run, "paper": p,
                     "nominal": nominal.get((rid, run), math.nan), **s,
                     "inside": bool(s["n_finite"]) and s["low"] <= p <= s["high"]})
    return pd.DataFrame(rows)
