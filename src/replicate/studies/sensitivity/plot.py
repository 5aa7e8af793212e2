"""Tornado figures of the sensitivity study (matplotlib, Agg canvas).

One figure per headline number: a horizontal bar per choice from the lowest to the highest
value that its variants give, the default as a vertical line and the paper's value as a
dashed one; the choices are sorted by the swing they cause (largest on top), the order of
:func:`replicate.studies.sensitivity.study.tornado`.

Examples
--------
>>> import pandas as pd
>>> t = pd.DataFrame({"choice": ["a", "b"], "variant": ["a__1", "b__1"],
...     "quantity": ["G-x", "G-x"], "value": [1.0, 2.5], "default_value": [2.0, 2.0],
...     "paper_value": [1.2, 1.2]})
>>> style = {"width_in": 3.5, "height_in": 2.6, "dpi": 50, "font_size": 7.0,
...          "line_width": 1.0}
>>> fig = plot_tornado(t, "G-x", style)
>>> [lbl.get_text() for lbl in fig.axes[0].get_yticklabels()]
['a', 'b']
"""

from __future__ import annotations

from collections.abc import Mapping

from replicate.studies.sensitivity.study import tornado

__all__ = ["plot_tornado"]


def plot_tornado(table, quantity: str, style: Mapping):
    """The tornado figure of ``quantity`` (bars top to bottom in tornado order)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    t = tornado(table, quantity)
    paper = float(table.loc[table["quantity"] == quantity, "paper_value"].iloc[0])
    n = len(t)
    fig = Figure(figsize=(style["width_in"], max(style["height_in"], 0.9 + 0.16 * n)),
                 layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    y = list(range(n))[::-1]  # first row of the tornado order on top
    ax.barh(y, t["high"] - t["low"], left=t["low"], height=0.6, color="0.55", gid="swing")
    ax.axvline(float(t["default"].iloc[0]), color="k", lw=style["line_width"], label="default")
    ax.axvline(paper, color="k", ls="--", lw=style["line_width"], label="paper")
    ax.set_yticks(y, t["choice"].tolist(), fontsize=style["font_size"] * 0.8)
    ax.set_title(quantity, fontsize=style["font_size"])
    ax.tick_params(axis="x", labelsize=style["font_size"])
    ax.legend(fontsize=style["font_size"] * 0.8, frameon=False, loc="best")
    return fig
