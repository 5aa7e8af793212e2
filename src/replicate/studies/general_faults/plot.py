"""The figure of the general-fault study: joint positions per faulty joint (issue 15).

One figure per faulty joint: three panels (joints 1-3), the position of every run of that
fault overlaid (controller and scenario in the legend), the final set point dotted. Built
on a ``matplotlib.figure.Figure`` with an Agg canvas, like :mod:`replicate.paper.figures`.

>>> import pandas as pd
>>> df = pd.DataFrame({"t": [0.0, 1.0], **{f"q{j}": [0.0, 0.1] for j in (1, 2, 3)},
...                    **{f"qd{j}": [0.0, 0.2] for j in (1, 2, 3)}})
>>> fig = plot_fault_positions({"game theory": df}, 2, {"width_in": 3.5, "height_in": 2.6,
...                            "font_size": 7.0, "line_width": 1.0})
>>> len(fig.axes), fig.axes[0].get_lines()[0].get_label()
(3, 'game theory')
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

__all__ = ["plot_fault_positions"]


def plot_fault_positions(runs: Mapping, joint: int, style: Mapping):
    """Positions (deg) of ``runs`` (``{label: trajectory frame}``) after a fault of
    ``joint``; ``style`` is ``config['figures']['style']`` (size, font, line width)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(style["width_in"] * 2, style["height_in"] * 2), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 1, sharex=True)
    fs, lw = style["font_size"], style["line_width"]
    for k, ax in enumerate(axes, start=1):
        for label, df in runs.items():
            ax.plot(df["t"], np.degrees(df[f"q{k}"].to_numpy(dtype=float)), lw=lw,
                    label=label)
        first = next(iter(runs.values()))
        ax.axhline(float(np.degrees(first[f"qd{k}"].to_numpy(dtype=float)[-1])), color="0.5",
                   lw=0.5 * lw, ls=":", zorder=0)
        ax.set_ylabel(f"q{k} (deg)", fontsize=fs)
        ax.tick_params(labelsize=fs)
    axes[-1].set_xlabel("Time (s)", fontsize=fs)
    axes[0].set_title(f"Fault of joint {joint}", fontsize=fs)
    axes[0].legend(fontsize=fs * 0.85, frameon=False, loc="best")
    return fig
