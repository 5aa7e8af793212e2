"""The sensitivity study: every reproduced number and claim under every variant.

For one variant (or the default), :func:`evaluate` computes the reproduced numbers the
report compares with the paper -- gamma of each design (G, T2), the energies of Table IV
(T4), the disturbance ratios (DR) -- and every claim's verdict (1 supported, 0 not, NaN
not evaluated), from that variant's gains and trajectories with the same functions as the
report (:mod:`replicate.paper.report`, :mod:`replicate.paper.claims`). :func:`gather` stacks them
into ``results/sensitivity/table.parquet`` with the columns ``choice, variant, quantity, value,
default_value, paper_value``; :func:`tornado` ranks the choices by how far they move one
number; :func:`report_section` writes the report's section.

Examples
--------
>>> import pandas as pd
>>> t = pd.DataFrame({"choice": ["a", "a", "b"], "variant": ["a__1", "a__2", "b__1"],
...     "quantity": ["G-x"] * 3, "value": [1.0, 3.0, 2.5], "default_value": [2.0] * 3,
...     "paper_value": [1.2] * 3})
>>> tornado(t, "G-x")[["choice", "low", "high"]].values.tolist()
[['a', 1.0, 3.0], ['b', 2.0, 2.5]]
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

__all__ = ["TABLE_COLUMNS", "NUMBER_KINDS", "HEADLINE_KINDS", "evaluate", "gather", "tornado",
           "headline_quantities", "report_section"]

TABLE_COLUMNS = ("choice", "variant", "quantity", "value", "default_value", "paper_value")
NUMBER_KINDS = ("G", "T2", "T4", "DR")
"""Reference numbers the study follows (the others are data: Table I, Table III points)."""
HEADLINE_KINDS = ("G", "T4", "DR")
"""Numbers drawn as a tornado figure: gamma of each design, Table IV, disturbance ratios."""


def _quantity(row) -> str:
    return f"{row.ref.id} [{row.label}]" if row.ref.kind == "DR" else row.ref.id


def evaluate(ctx, refs, claims, compare_cfg: dict):
    """The numbers and claim verdicts of one variant: a DataFrame with the columns
    ``quantity, kind, value, paper_value`` (``kind``: a reference kind or ``claim``).

    ``ctx`` is a :class:`replicate.paper.claims.Context` of the variant's tables, trajectories and
    gains; ``refs`` the reference numbers; ``claims`` the claims table; ``compare_cfg`` the
    variant's ``compare`` configuration (tolerance, energy rule, claim parameters).
    """
    import pandas as pd

    from replicate.paper.claims import evaluate_claims
    from replicate.paper.report import compare_numbers

    rows = compare_numbers([r for r in refs if r.kind in NUMBER_KINDS], ctx,
                           float(compare_cfg["rel_tol"]))
    out = [{"quantity": _quantity(r), "kind": r.ref.kind,
            "value": float(r.reproduced) if r.reproduced is not None else math.nan,
            "paper_value": float(r.ref.paper)} for r in rows]
    verdicts = {"supported": 1.0, "not supported": 0.0, "not evaluated": math.nan}
    for c in evaluate_claims(claims, ctx, compare_cfg["claim_params"],
                             compare_cfg["energy_method"]):
        out.append({"quantity": c.id, "kind": "claim", "value": verdicts[c.verdict],
                    "paper_value": 1.0})
    return pd.DataFrame(out, columns=["quantity", "kind", "value", "paper_value"])


def gather(default, variants: list[tuple[object, object]]):
    """``results/sensitivity/table.parquet``: one row per variant and quantity.

    ``default`` is :func:`evaluate` of the default configuration, ``variants`` a list of
    ``(Variant, evaluate(...))``. Raises if a variant lacks a quantity of the default.
    """
    import pandas as pd

    base = default.set_index("quantity")
    parts = []
    for v, df in variants:
        d = df.set_index("quantity")
        missing = sorted(set(base.index) - set(d.index))
        if missing:
            raise ValueError(f"sensitivity variant {v.name}: quantities {missing} missing")
        part = pd.DataFrame({"choice": v.choice, "variant": v.name, "quantity": base.index,
                             "value": d.loc[base.index, "value"].to_numpy(),
                             "default_value": base["value"].to_numpy(),
                             "paper_value": base["paper_value"].to_numpy()})
        parts.append(part)
    table = pd.concat(parts, ignore_index=True)[list(TABLE_COLUMNS)]
    return table.astype({"choice": "string", "variant": "string", "quantity": "string"})


def tornado(table, quantity: str):
    """Per choice: the lowest and highest value of ``quantity`` over its variants and the
    default, and the swing ``high - low``; sorted by swing, largest first (then by name)."""
    sub = table[table["quantity"] == quantity]
    if sub.empty:
        raise ValueError(f"sensitivity: no quantity {quantity!r} in the table")
    default = float(sub["default_value"].iloc[0])
    rows = []
    for choice, grp in sub.groupby("choice", sort=True):
        vals = np.concatenate(([default], grp["value"].to_numpy(dtype=float)))
        vals = vals[np.isfinite(vals)]
        lo, hi = (float(vals.min()), float(vals.max())) if vals.size else (default, default)
        rows.append((str(choice), lo, hi, hi - lo))
    import pandas as pd

    df = pd.DataFrame(rows, columns=["choice", "low", "high", "swing"])
    df = df.sort_values(["swing", "choice"], ascending=[False, True], kind="mergesort")
    return df.reset_index(drop=True).assign(default=default)


def headline_quantities(table) -> list[str]:
    """The numbers drawn as tornado figures, in table order."""
    q = table[["quantity"]].drop_duplicates()["quantity"].tolist()
    return [x for x in q if x.split("-")[0] in HEADLINE_KINDS]


def _fmt(x) -> str:
    return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.4g}"


def _numbers_lines(table, rel_tol: float) -> list[str]:
    L = ["| number | default | paper | range over the variants | moved most by | the paper's "
         "value under the variants |", "|---|---|---|---|---|---|"]
    for q in [x for x in table["quantity"].drop_duplicates() if not x.startswith("C-")]:
        sub = table[table["quantity"] == q]
        t = tornado(table, q)
        paper, default = float(sub["paper_value"].iloc[0]), float(sub["default_value"].iloc[0])
        close = np.isfinite(sub["value"]) & (np.abs(sub["value"] - paper) <= rel_tol * abs(paper))
        if abs(default - paper) <= rel_tol * abs(paper):
            lost = sub[~close]["variant"].tolist()
            reach = "matches by default; " + (f"not under {', '.join(lost)}" if lost
                                              else "under every variant")
        else:
            hit = sub[close]["variant"].tolist()
            reach = f"reached under {', '.join(hit)}" if hit else "reached under no variant"
        most = (f"{t['choice'].iloc[0]} ({_fmt(t['swing'].iloc[0])})" if t["swing"].iloc[0] > 0
                else "no choice")
        L.append(f"| {q} | {_fmt(default)} | {_fmt(paper)} | {_fmt(t['low'].min())} - "
                 f"{_fmt(t['high'].max())} | {most} | {reach} |")
    return L


def _claims_lines(table) -> list[str]:
    L = ["| claim | default verdict | flipped by |", "|---|---|---|"]
    name = {1.0: "supported", 0.0: "not supported"}
    for q in [x for x in table["quantity"].drop_duplicates() if x.startswith("C-")]:
        sub = table[table["quantity"] == q]
        d = float(sub["default_value"].iloc[0])
        flips = sub[sub["value"] != d]["variant"].tolist() if not math.isnan(d) else []
        L.append(f"| {q} | {name.get(d, 'not evaluated')} | "
                 f"{', '.join(flips) if flips else 'no variant'} |")
    return L


def report_section(table, rel_tol: float, figures: list[str]) -> str:
    """The Markdown section of the study: ranges, flips, reach, and what is robust."""
    claims = [x for x in table["quantity"].drop_duplicates() if x.startswith("C-")]
    flipping = sorted({q for q in claims for _, r in table[table["quantity"] == q].iterrows()
                       if r["value"] != r["default_value"]
                       and not (math.isnan(r["value"]) and math.isnan(r["default_value"]))})
    robust = [q for q in claims if q not in flipping]
    n_var = table["variant"].nunique()
    L = ["## Sensitivity to the unstated choices (exploration)", "",
         f"Each of the {table['choice'].nunique()} choices of `docs/choices.yaml` is varied one "
         f"at a time ({n_var} variants, ranges from the paper, physics or common practice, "
         "never from what would match the paper); `results/sensitivity/table.parquet` holds "
         "every number and claim under every variant. This is an exploration: the defaults do "
         "not change because of it. A variant *reaches* the paper's value when it comes within "
         f"the match tolerance ({rel_tol:g}) of it.", "",
         "### Numbers", "", *_numbers_lines(table, rel_tol), "",
         "### Claims", "", *_claims_lines(table), "", "### What is robust", "",
         f"Claims whose verdict no variant changes: {', '.join(robust) if robust else 'none'}. "
         f"Claims whose verdict hangs on one of the choices: "
         f"{', '.join(flipping) if flipping else 'none'} (the variants are in the table above).",
         ""]
    if figures:
        L += ["Tornado figures (one per headline number, choices sorted by the swing they "
              "cause): " + ", ".join(f"`{Path(f).as_posix()}`" for f in figures) + ".", ""]
    return "\n".join(L)

