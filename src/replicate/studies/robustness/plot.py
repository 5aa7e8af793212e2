"""Figures of the Monte Carlo study (matplotlib, Agg canvas); no simulation here.

* :func:`plot_metrics` - a panel per metric of the main study: a box per run (experiment
  and controller) over the plants that did not diverge, the number of plants left out
  (diverged, or an infinite value such as a settling time that never comes) written under
  the run's name; for ``diverged`` a bar per run and study: the fraction of plants that diverged.
* :func:`plot_band` - the VI-C runs without and with brakes: for each controller the
  nominal run's positions (the paper-figure run) and the band of the plants' positions
  between two percentiles (over the plants that did not diverge).

Examples
--------
>>> import pandas as pd
>>> sm = pd.DataFrame({"study": "all", "plant": [0, 1], "experiment": "markov_fault",
...                    "controller": "markovian", "diverged": [False, True],
...                    **{m: [0.5, float("nan")] for m in ROBUSTNESS_METRICS[1:]}})
>>> style = {"width_in": 3.5, "height_in": 2.6, "dpi": 50, "font_size": 7.0,
...          "line_width": 1.0}
>>> fig = plot_metrics(sm, style)
>>> [t.get_text().split() for t in fig.axes[4].get_xticklabels()]      # energy_Nms
[['markov_fault', 'markovian', '(1', 'div.)']]
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from replicate.core.vocabulary import (
    CONTROLLERS,
    ROBUSTNESS_BAND_EXPERIMENTS,
    ROBUSTNESS_METRICS,
    RUNS,
)
from replicate.studies.robustness.study import MAIN_STUDY

__all__ = ["UNITS", "plot_metrics", "plot_band"]

UNITS = {"final_error_deg": "deg", "rms_error_deg": "deg", "settling_time_s": "s",
         "energy_Nms": "N m s", "max_torque_Nm": "N m", "max_torque_rate_Nm_s": "N m/s",
         "saturated_s": "s", "outside_box_s": "s", "diverged": "fraction of plants"}
"""Axis label units of the metrics."""

_COLORS = dict(zip(CONTROLLERS, ("C0", "C1", "C2"), strict=True))


def _figure(style: Mapping, width: float | None = None, height: float | None = None,
            rows: int = 1, cols: int = 1):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width or style["width_in"], height or style["height_in"]),
                 layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(rows, cols, squeeze=False)


def _runs(sm) -> list[tuple[str, str]]:
    have = set(zip(sm["experiment"], sm["controller"], strict=True))
    return [r for r in RUNS if r in have]


def _labels(ax, runs, style: Mapping, notes=None) -> None:
    notes = notes or [""] * len(runs)
    ax.set_xticks(range(1, len(runs) + 1),
                  [f"{e}\n{c}" + (f"\n({n})" if n else "") for (e, c), n in
                   zip(runs, notes, strict=True)],
                  fontsize=style["font_size"] * 0.55, rotation=90)
    ax.tick_params(axis="y", labelsize=style["font_size"] * 0.8)


def _diverged(ax, sm, runs, style: Mapping, studies: Sequence[str]) -> None:
    """Bars: the fraction of plants that diverged, per run and study."""
    w = 0.8 / max(len(studies), 1)
    for k, s in enumerate(studies):
        frac = []
        for e, c in runs:
            g = sm[(sm["study"] == s) & (sm["experiment"] == e) & (sm["controller"] == c)]
            frac.append(float(g["diverged"].mean()) if len(g) else np.nan)
        ax.bar(np.arange(1, len(runs) + 1) + (k - (len(studies) - 1) / 2) * w, frac, w,
               label=s)
    ax.set_ylim(0, 1)
    ax.legend(fontsize=style["font_size"] * 0.55, frameon=False, title="study",
              title_fontsize=style["font_size"] * 0.55)


def _boxes(ax, main, metric: str, runs) -> list[str]:
    """A box per run over the plants with a finite value; return the count of the others
    per run (for the run's label)."""
    data, notes = [], []
    for e, c in runs:
        v = main.loc[(main["experiment"] == e) & (main["controller"] == c), metric]
        v = v.to_numpy(dtype=float)
        data.append(v[np.isfinite(v)])
        out = [f"{int(np.isnan(v).sum())} div." if np.isnan(v).any() else "",
               f"{int(np.isinf(v).sum())} inf" if np.isinf(v).any() else ""]
        notes.append(" ".join(x for x in out if x))
    pos = np.arange(1, len(runs) + 1)
    box = ax.boxplot([d if d.size else [np.nan] for d in data], positions=pos, widths=0.6,
                     whis=(5, 95), showfliers=True, patch_artist=True,
                     flierprops={"markersize": 2})
    for patch, (_, c) in zip(box["boxes"], runs, strict=True):
        patch.set_facecolor(_COLORS[c])
        patch.set_alpha(0.5)
    return notes


def plot_metrics(sm, style: Mapping, studies: Sequence[str] = (MAIN_STUDY,)):
    """One panel per metric of :data:`~replicate.core.vocabulary.ROBUSTNESS_METRICS`: a box per
    run over the main study's plants (``sm``: the ``study_metrics`` table); for
    ``diverged``, the fraction of plants per run and study."""
    main = sm[sm["study"] == MAIN_STUDY]
    runs = _runs(main)
    cols = 3
    rows = -(-len(ROBUSTNESS_METRICS) // cols)
    fig, axes = _figure(style, width=3 * style["width_in"], height=1.6 * rows
                        * style["height_in"], rows=rows, cols=cols)
    for ax, metric in zip(axes.ravel(), ROBUSTNESS_METRICS, strict=False):
        notes = None
        if metric == "diverged":
            _diverged(ax, sm, runs, style, studies)
        else:
            notes = _boxes(ax, main, metric, runs)
        _labels(ax, runs, style, notes)
        ax.set_title(f"{metric} ({UNITS[metric]})", fontsize=style["font_size"])
    for ax in axes.ravel()[len(ROBUSTNESS_METRICS):]:
        ax.set_visible(False)
    fig.suptitle(f"Metrics over {main['plant'].nunique()} plants (box: quartiles, whiskers: "
                 "5-95 %; under a run: its plants diverged or infinite)",
                 fontsize=style["font_size"])
    return fig


def plot_band(band, nominal: Mapping, style: Mapping, pct=(5.0, 95.0)):
    """Nominal positions and the ``pct`` band over plants of the VI-C runs.

    ``band`` is the gathered band table (plant, experiment, controller, t, q1..q3 in rad);
    ``nominal`` maps ``(experiment, controller)`` to the paper-figure run's trajectory.
    """
    runs = [(e, c) for e, c in RUNS if e in ROBUSTNESS_BAND_EXPERIMENTS]
    ctrls = list(dict.fromkeys(c for _, c in runs))
    fig, axes = _figure(style, width=2 * style["width_in"], height=2 * style["height_in"],
                        rows=len(ROBUSTNESS_BAND_EXPERIMENTS), cols=len(ctrls))
    for r, exp in enumerate(ROBUSTNESS_BAND_EXPERIMENTS):
        for k, ctrl in enumerate(ctrls):
            ax = axes[r, k]
            g = band[(band["experiment"] == exp) & (band["controller"] == ctrl)]
            n = g["plant"].nunique()
            for j in range(3):
                col = f"C{j}"
                if n:
                    q = np.degrees(g.pivot(index="t", columns="plant", values=f"q{j + 1}"))
                    lo, hi = np.nanpercentile(q.to_numpy(), pct, axis=1)
                    ax.fill_between(q.index.to_numpy(), lo, hi, color=col, alpha=0.25, lw=0)
                if (exp, ctrl) in nominal:
                    df = nominal[(exp, ctrl)]
                    ax.plot(df["t"], np.degrees(df[f"q{j + 1}"]), color=col,
                            lw=style["line_width"], label=f"q{j + 1}")
            ax.set_title(f"{exp} / {ctrl}: nominal and {pct[0]:g}-{pct[1]:g} % of {n} plants",
                         fontsize=style["font_size"] * 0.85)
            ax.set_xlabel("Time (s)", fontsize=style["font_size"])
            ax.set_ylabel("Joint position (deg)", fontsize=style["font_size"])
            ax.tick_params(labelsize=style["font_size"] * 0.85)
    axes[0, 0].legend(fontsize=style["font_size"] * 0.75, frameon=False)
    return fig
