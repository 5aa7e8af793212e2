"""The figure of the L2-gain check: empirical vs certified gamma per design.

Drawn from ``results/tables/l2_gain.csv`` only (matplotlib, Agg canvas, no pyplot state);
not a figure of the paper. Top: both gammas per design (log scale); bottom: their ratio
(log scale) with the line 1 above which a certificate is violated (violated designs in red).

Examples
--------
>>> import pandas as pd
>>> df = pd.DataFrame({"controller": ["game_theory"], "phase": ["AAA"],
...                    "variant": ["stored"], "gamma_certified": [1.9],
...                    "gamma_empirical": [1.8], "ratio": [1.8 / 1.9], "violated": [False]})
>>> fig = plot_l2_gain(df, {"width_in": 3.5, "height_in": 2.6, "dpi": 100,
...                         "font_size": 7.0, "line_width": 1.0})
>>> len(fig.axes)
2
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from replicate.core.vocabulary import CONTROLLERS

__all__ = ["plot_l2_gain"]

_SHORT = ("GT", "QLPV", "MJ")
"""Short labels of :data:`replicate.core.vocabulary.CONTROLLERS`, in its order."""


def _label(row) -> str:
    short = dict(zip(CONTROLLERS, _SHORT, strict=True)).get(row.controller, row.controller)
    return f"{short} {row.phase} {row.variant}"


def plot_l2_gain(df, style: Mapping):
    """The two-panel figure from the L2-gain table (columns of
    :data:`replicate.studies.l2gain.report.COLUMNS`); ``style`` is
    ``config['figures']['style']``."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import FormatStrFormatter

    n = len(df)
    if n == 0:
        raise ValueError("l2-gain figure: the table has no rows")
    fig = Figure(figsize=(max(float(style["width_in"]) * 2, 0.6 * n + 1.5),
                          float(style["height_in"]) * 1.8))
    FigureCanvasAgg(fig)
    fs, lw = float(style["font_size"]), float(style["line_width"])
    top, bottom = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    x = np.arange(n)
    bad = df["violated"].astype(bool).to_numpy()
    top.scatter(x, df["gamma_certified"], marker="_", s=250, linewidths=2 * lw,
                color="black", label="certified gamma", zorder=3)
    top.scatter(x[~bad], df["gamma_empirical"][~bad], marker="o", s=18, color="tab:blue",
                label="empirical gain", zorder=4)
    top.scatter(x[bad], df["gamma_empirical"][bad], marker="o", s=18, color="tab:red",
                label="empirical > certified", zorder=4)
    top.set_yscale("log")
    top.set_ylabel("gamma (log scale)", fontsize=fs)
    top.legend(fontsize=fs, loc="best", frameon=False)
    ratio = df["ratio"].to_numpy(dtype=float)
    bottom.bar(x, ratio - 1.0, bottom=1.0, color=np.where(bad, "tab:red", "tab:blue"))
    bottom.axhline(1.0, color="black", lw=lw)
    bottom.set_yscale("log")
    bottom.set_ylabel("empirical / certified", fontsize=fs)
    lo, hi = min(ratio.min(), 1.0), max(ratio.max(), 1.0)
    bottom.set_ylim(lo / 1.15, hi * 1.6)
    for xi, r in zip(x, ratio, strict=True):
        bottom.annotate(f"{r:.4f}", (xi, max(r, 1.0)), xytext=(0, 2), textcoords="offset points",
                        ha="center", va="bottom", fontsize=fs * 0.8)
    bottom.set_xticks(x)
    bottom.set_xticklabels([_label(r) for r in df.itertuples()], fontsize=fs * 0.85,
                           rotation=30, ha="right")
    for ax in (top, bottom):
        ax.tick_params(labelsize=fs, which="both")
        ax.grid(True, axis="y", lw=0.3, which="both")
        ax.yaxis.set_major_formatter(FormatStrFormatter("%g"))
    top.yaxis.set_minor_formatter(FormatStrFormatter("%g"))
    fig.tight_layout()
    return fig
