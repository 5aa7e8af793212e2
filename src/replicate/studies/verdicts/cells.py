"""The verdicts table: per claim and combination, how many plants completed and hold.

The plant rows come from the cells of the grid (``replicate.commands.verdicts``: each cell
assembled from its run sets, every claim evaluated on every plant with the robustness
study's claim rows; a claim with an input run that did not complete is ``not evaluated``
and counted apart, A-LOCK-8). :func:`claim_table` counts them with the Wilson interval
(:func:`replicate.studies.verdicts.verdict.wilson`).

Examples
--------
>>> TABLE_COLUMNS[:5]
('claim', 'combination', 'reading_quasi_lpv', 'lock_rule', 'reading_markov')
>>> TABLE_COLUMNS[-2:]
('variant', 'choice')
"""

from __future__ import annotations

import math

from replicate.studies.verdicts.grid import AXES, Combination
from replicate.studies.verdicts.verdict import wilson

__all__ = ["TABLE_COLUMNS", "PLANT_CLAIM_COLUMNS", "PLANT_NUMBER_COLUMNS", "claim_table"]

TABLE_COLUMNS = ("claim", "combination", *AXES, "plants", "completed", "holds", "fraction",
                 "ci_low", "ci_high", "not_completed", "variant", "choice")
"""Columns of ``results/verdicts/table.parquet`` (the contract's eleven, then more:
``variant`` and its ``choice``, ``""`` for a cell of the full factorial, A-VER-2)."""
PLANT_CLAIM_COLUMNS = ("combination", "plant", "claim", "verdict", "value_1", "value_2",
                       "value_3", "problem")
PLANT_NUMBER_COLUMNS = ("combination", "plant", "id", "run", "value")


def claim_table(plant_claims, combos: list[Combination], confidence: float = 0.95):
    """Per claim and combination: ``plants`` (simulated), ``completed`` (plants on which
    every input run completed: the claim was evaluated), ``holds``, ``fraction`` = holds /
    completed with its Wilson interval, ``not_completed`` (A-LOCK-8: counted apart)."""
    import pandas as pd

    by_name = {c.name: c for c in combos}
    rows = []
    for (claim, name), g in plant_claims.groupby(["claim", "combination"], sort=False):
        ev = g[g["verdict"] != "not evaluated"]
        k, n = int((ev["verdict"] == "supported").sum()), len(ev)
        lo, hi = wilson(k, n, confidence)
        comb = by_name[name]
        rows.append((claim, name, *(getattr(comb, a) for a in AXES), len(g), n, k,
                     k / n if n else math.nan, lo, hi, len(g) - n, comb.variant, comb.choice))
    out = pd.DataFrame(rows, columns=list(TABLE_COLUMNS))
    order = {c.name: i for i, c in enumerate(combos)}
    claim_order = {c: i for i, c in enumerate(dict.fromkeys(plant_claims["claim"]))}
    out = out.assign(_c=out["claim"].map(claim_order), _k=out["combination"].map(order))
    return out.sort_values(["_c", "_k"]).drop(columns=["_c", "_k"]).reset_index(drop=True)
