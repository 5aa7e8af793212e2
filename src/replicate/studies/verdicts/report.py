"""The verdicts study's summary tables, report section and heat map.

* :func:`flip_choices` - the choices of ``docs/choices.yaml`` whose variants flip a claim on
  the nominal plant, read from the sensitivity table (computed, never listed by hand);
* :func:`summary` - the robust verdict per claim and the range per reproduced number
  (``results/verdicts/summary.{csv,md}``);
* :func:`section` - the report section, which answers whether "quasi-LPV is more robust
  than game theory" (C-VIB-1 and its Section VI siblings, :func:`headline_claims`) is
  robust to our choices;
* :func:`plot_heatmap` - claim x combination coloured by the fraction that holds, the robust
  verdict beside each claim.

Examples
--------
>>> import pandas as pd
>>> t = pd.DataFrame({"choice": ["a", "a", "b"], "variant": ["a1", "a2", "b1"],
...                   "quantity": ["C-VIB-1", "C-VIB-1", "C-VIB-1"],
...                   "value": [0.0, 1.0, 1.0], "default_value": [1.0] * 3})
>>> flip_choices(t)
['a']
>>> from replicate.studies.verdicts.grid import flip_variants
>>> flip_variants(t.to_dict("records"))
[('a', 'a1')]
"""

from __future__ import annotations

import math
from pathlib import Path

__all__ = ["HEADLINE", "headline_claims", "flip_choices", "summary", "summary_markdown",
           "section", "plot_heatmap"]

HEADLINE = "C-VIB-1"
"""The paper's headline claim: the quasi-LPV technique is more robust than game theory."""


def headline_claims(claims) -> list[str]:
    """C-VIB-1 and its Section VI siblings (A-VER-5): every claim of Section VI-B (the
    robustness comparison and the gamma and oscillation evidence the paper gives for it)
    and C-VIA-1 (VI-A's "game theory takes more time to avoid the disturbances")."""
    ids = claims["id"].tolist()
    return [c for c in ids if c == "C-VIA-1" or claims.set_index("id").loc[c, "section"]
            == "VI-B"]


def flip_choices(sensitivity) -> list[str]:
    """The choices with a variant whose verdict of some claim differs from the default
    (both evaluated) in a sensitivity table (``choice, variant, quantity, value,
    default_value``), sorted (the choices of
    :func:`replicate.studies.verdicts.grid.flip_variants`)."""
    from replicate.studies.verdicts.grid import flip_variants

    return sorted({c for c, _ in flip_variants(sensitivity.to_dict("records"))})


def summary(claim_verdicts, number_verdicts):
    """One long table: the claims' rows (``kind = claim``) and the numbers' (``number``)."""
    import pandas as pd

    c = claim_verdicts.assign(kind="claim", item=claim_verdicts["claim"])
    n = number_verdicts.assign(kind="number", item=number_verdicts["id"] + " "
                               + number_verdicts["run"])
    cols = ["kind", "item"]
    return pd.concat([c[cols + [x for x in c.columns if x not in cols + ["claim"]]],
                      n[cols + [x for x in n.columns if x not in cols]]], ignore_index=True)


def _f(x, fmt=".3g") -> str:
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, fmt)


def summary_markdown(claim_verdicts, number_verdicts, quotes: dict[str, str]) -> str:
    """The robust verdict of every claim and the range of every number (Markdown)."""
    L = ["| claim | cells evaluated | hold | fail | mixed | robust verdict | claim text |",
         "|---|---|---|---|---|---|---|"]
    for r in claim_verdicts.itertuples():
        L.append(f"| {r.claim} | {r.evaluated} of {r.combinations} | {r.holding} | "
                 f"{r.failing} | {r.mixed} | {r.robust_verdict} | "
                 f"{quotes.get(r.claim, '')[:70]} |")
    L += ["", "| number | run | paper | finite values | median | 5-95 % range | min - max | "
          "moved most by | paper inside |", "|---|---|---|---|---|---|---|---|---|"]
    for r in number_verdicts.itertuples():
        L.append(f"| {r.id} | {r.run} | {_f(r.paper)} | {r.completed} of {r.n} | "
                 f"{_f(r.median)} | {_f(r.low)} - {_f(r.high)} | {_f(r.min)} - {_f(r.max)} | "
                 f"{r.moved_most_by or 'no axis'} | {'yes' if r.paper_inside else 'no'} |")
    return "\n".join(L) + "\n"


def _answer(cv, heads: list[str]) -> list[str]:
    v = cv.set_index("claim")["robust_verdict"]
    head = v.get(HEADLINE, "not evaluated")
    if head == "robust: holds":
        ans = (f"**Yes.** {HEADLINE} holds on most plants under every combination of the grid.")
    elif head == "robust: fails":
        ans = (f"**No, and not because of our choices:** {HEADLINE} fails on most plants "
               "under every combination of the grid.")
    elif head.startswith("hangs on"):
        ans = f"**No: it hangs on a choice.** {HEADLINE}: {head}."
    else:
        ans = (f"**No.** {HEADLINE} is `{head}`: no single choice of the grid decides it; "
               "the verdict changes from plant to plant within combinations.")
    L = ["### Is \"quasi-LPV is more robust than game theory\" robust to our choices?", "",
         ans, "", "Its Section VI siblings:", ""]
    L += [f"- {c}: {v.get(c, 'not evaluated')}" for c in heads if c != HEADLINE]
    return L


def _by_axis(table, heads: list[str]) -> list[str]:
    """The headline claims' holds / completed pooled over each value of each axis (over
    the grid's cells) and of each choice of the fractional axis (its variants' cells and the
    default cell)."""
    from replicate.studies.verdicts.grid import AXES
    from replicate.studies.verdicts.verdict import choice_cells

    L = ["Holds / completed plants of the headline claims, pooled over the cells with each "
         "value of each axis (a cell repeats a run set where the axis does not reach it):", "",
         "| claim | axis | " + " | ".join(["value: holds / completed (fraction)"]) + " |",
         "|---|---|---|"]
    variant = table["variant"] if "variant" in table.columns else None
    grid = table if variant is None else table[variant == ""]
    var = table.iloc[:0] if variant is None else table[variant != ""]
    for c in heads:
        t, tv = grid[grid["claim"] == c], var[var["claim"] == c]
        parts = [(a, t.groupby(a, sort=False)[["holds", "completed"]].sum()) for a in AXES]
        # a choice: the default cell and its variants' cells (A-VER-2)
        parts += [(ch, g.groupby("variant", sort=False)[["holds", "completed"]].sum())
                  for ch, g in choice_cells(t, tv)]
        for a, g in parts:
            cells = [f"{v}: {int(r.holds)} / {int(r.completed)}"
                     + (f" ({r.holds / r.completed:.2f})" if r.completed else "")
                     for v, r in g.iterrows()]
            L.append(f"| {c} | {a} | {'; '.join(cells)} |")
    return L


def section(table, claim_verdicts, number_verdicts, claims, *, plants: int,
            axes: dict[str, list[str]], flips: list[str] | None, figure: str | None,
            variants: list[str] = ()) -> str:
    """The report section (Markdown, starting with its ``## Title`` line); ``variants``: the
    sensitivity variants of the fractional axis (A-VER-2)."""
    combos = table["combination"].nunique() - len(variants)
    quotes = dict(zip(claims["id"], claims["quote"], strict=True))
    heads = headline_claims(claims)
    grid = " x ".join(f"{len(v)} {k} ({', '.join(v)})" for k, v in axes.items())
    flip_text = ("the sensitivity table was not present when this section was written, so no "
                 "flip choice is listed" if flips is None else
                 ("choices whose variants flip a claim on the nominal plant (sensitivity table): "
                  + (", ".join(flips) if flips else "none")))
    L = ["## Verdicts over our own choices (readings x lock rules x plants)", "",
         f"Every claim is judged on {plants} plants of the robustness family under each of "
         f"{combos} combinations of our unstated choices: {grid}; the full factorial "
         "(A-VER-2). Each distinct run (game theory: lock rule; quasi-LPV: reading and lock "
         "rule; Markovian: Markov reading and lock rule) is simulated once and the cells are "
         "assembled from "
         f"them (A-VER-3). Flip choices: {flip_text}. The fractional axis (A-VER-2): "
         + (f"{len(variants)} sensitivity variant{'s' * (len(variants) != 1)} "
            f"({', '.join(variants)}), each one more "
            "combination, the default combination with that variant's overrides (one factor "
            "at a time, not crossed with the other axes); a claim that holds under the grid "
            "but flips under a variant hangs on its choice"
            if variants else "no sensitivity variant (verdicts.sensitivity_variants)")
         + ". A claim is evaluated on a plant only when every input run completed "
         "(A-LOCK-8); fractions are over completed plants with their Wilson interval. The "
         "robust verdict follows the rule of A-VER-4.", ""]
    L += _answer(claim_verdicts, heads) + [""] + _by_axis(table, heads) + [""]
    L += ["### Robust verdict of every claim and range of every number", "",
          summary_markdown(claim_verdicts, number_verdicts, quotes)]
    if figure:
        L += [f"Heat map (claim x combination, fraction of completed plants on which the claim "
              f"holds; the robust verdict beside each claim): `{Path(figure).as_posix()}`.", ""]
    return "\n".join(L)


def plot_heatmap(table, claim_verdicts, style: dict):
    """Claim x combination coloured by the fraction that holds (grey: not evaluated), the
    robust verdict of each claim written beside its row."""
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    claims = list(dict.fromkeys(table["claim"]))
    combos = list(dict.fromkeys(table["combination"]))
    grid = table.pivot(index="claim", columns="combination", values="fraction")
    z = grid.loc[claims, combos].to_numpy(dtype=float)
    fs = float(style["font_size"])
    fig = Figure(figsize=(max(style["width_in"], 4.0 + 0.13 * len(combos)),
                          max(style["height_in"], 1.2 + 0.22 * len(claims))),
                 layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    cmap = __import__("matplotlib").colormaps["RdYlGn"].with_extremes(bad="0.8")
    im = ax.imshow(np.ma.masked_invalid(z), aspect="auto", cmap=cmap, vmin=0.0, vmax=1.0)
    ax.set_yticks(range(len(claims)), claims, fontsize=fs * 0.8)
    ax.set_xticks(range(len(combos)), combos, rotation=90, fontsize=fs * 0.5)
    verdicts = claim_verdicts.set_index("claim")["robust_verdict"]
    for i, c in enumerate(claims):
        ax.text(1.01, 1 - (i + 0.5) / len(claims), verdicts.get(c, ""), transform=ax.transAxes,
                fontsize=fs * 0.6, va="center", ha="left", gid=f"verdict-{c}")
    fig.colorbar(im, ax=ax, location="bottom", shrink=0.4, label="fraction that holds")
    return fig
