"""Figures 2-21 of Sections VI-VII from parquet files (matplotlib, Agg canvas).

Which figure draws what, from which file, is :data:`replicate.core.vocabulary.FIGURES`:
positions (deg) and torques (N m) of each run of Sections VI-VII, the Markov model of
Fig. 18 drawn from the transition matrix P of the Markov gains, and the Markov chain of
Fig. 21 (``mode`` column). Fig. 1 (a photograph) is not reproducible.

As in the paper, joint 1 is dashed, joint 2 solid and joint 3 dotted (black); the
reference ``q^d`` is drawn thin grey with the same dash pattern. Thin vertical lines mark
the events of :func:`replicate.paper.metrics.events`: the disturbance start, every change of the
``phase`` column (fault, brakes, APA_u -> APA_l) and, for Markovian runs, the first mode
outside AAA.

Matplotlib is imported inside the functions only; figures are built on a
``matplotlib.figure.Figure`` with an Agg canvas (no pyplot state) and written atomically.

Examples
--------
>>> JOINT_STYLES
{1: '--', 2: '-', 3: ':'}
>>> sorted(OPTION_KEYS)[:3]
['height_in', 'legend', 'show_events']
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from replicate.core import io
from replicate.core.checks import check_slice
from replicate.core.vocabulary import FIGURES, OPERATION_POINTS, PHASES
from replicate.paper.metrics import events

__all__ = [
    "JOINT_STYLES",
    "STYLE_KEYS",
    "OPTION_KEYS",
    "plot_joints",
    "plot_markov_chain",
    "plot_markov_model",
    "make_figure",
    "save_figure",
]

JOINT_STYLES = {1: "--", 2: "-", 3: ":"}
"""Line style of each joint (Section VI-A: dashed joint 1, solid joint 2, dotted joint 3)."""

STYLE_KEYS = ("width_in", "height_in", "dpi", "font_size", "line_width")
"""Keys of ``figures.style`` (defaults: ``config/schema.yaml``)."""
BOOL_OPTIONS = ("show_reference", "show_events", "legend")
"""Per-figure switches, always present in the validated configuration."""
OPTION_KEYS = {"xlim", "ylim", "title", "width_in", "height_in", *BOOL_OPTIONS}
"""Every per-figure option; xlim, ylim, title, width_in, height_in are optional (absent:
automatic limits, no title, the style's size)."""
N_MODES = len(PHASES) * OPERATION_POINTS
BLOCK_NAMES = {(0, 0): r"$\mathcal{P}_{AAA}$", (1, 1): r"$\mathcal{P}_{APA_u}$",
               (2, 2): r"$\mathcal{P}_{APA_l}$", (0, 1): r"$\mathcal{P}_f$",
               (1, 2): r"$\mathcal{P}_s$", (2, 1): r"$\mathcal{P}_s$"}
"""Names of the 8x8 blocks of P in eq. (37)."""


def check_style(style: Mapping) -> dict:
    style = check_slice("figures.style", style, required=STYLE_KEYS, allowed=STYLE_KEYS)
    out = {}
    for key, val in style.items():
        if not isinstance(val, int | float) or isinstance(val, bool) or not val > 0:
            raise ValueError(f"figures.style.{key} = {val!r}: must be a number > 0")
        out[key] = float(val)
    return out


def _check_opts(opts: Mapping, fig: str) -> dict:
    opts = check_slice(f"figures.fig{fig}", opts, required=BOOL_OPTIONS)
    for key, val in opts.items():
        if key not in OPTION_KEYS:
            raise ValueError(f"figures.fig{fig}.{key}: unknown option; expected one of "
                             f"{sorted(OPTION_KEYS)}")
        if key in ("xlim", "ylim"):
            if (not isinstance(val, list | tuple) or len(val) != 2
                    or not all(isinstance(v, int | float) for v in val) or val[0] >= val[1]):
                raise ValueError(f"figures.fig{fig}.{key} = {val!r}: needs [low, high], "
                                 f"low < high")
        if key in BOOL_OPTIONS and not isinstance(val, bool):
            raise ValueError(f"figures.fig{fig}.{key} = {val!r}: must be true or false")
        if key in ("width_in", "height_in") and not (isinstance(val, int | float) and val > 0):
            raise ValueError(f"figures.fig{fig}.{key} = {val!r}: must be a number > 0")
    return dict(opts)


def _new_figure(style: dict, opts: dict):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(opts.get("width_in", style["width_in"]),
                          opts.get("height_in", style["height_in"])), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _draw_events(ax, df, style):
    import matplotlib.transforms as mtransforms

    trans = mtransforms.blended_transform_factory(ax.transData, ax.transAxes)
    for t, label in events(df):
        ax.axvline(t, color="0.55", lw=0.5, zorder=0, gid="event")
        pretty = label.replace("APA_u", "APA$_u$").replace("APA_l", "APA$_l$")
        ax.text(t, 0.99, f" {pretty}", transform=trans, rotation=90, va="top", ha="right",
                fontsize=style["font_size"] * 0.75, color="0.35", gid="event-label",
                bbox={"fc": "white", "ec": "none", "alpha": 0.7, "pad": 0.3})


def _apply_common(ax, df, style, opts):
    ax.set_xlim(*opts.get("xlim", (float(df["t"].iloc[0]), float(df["t"].iloc[-1]))))
    if "ylim" in opts:
        ax.set_ylim(*opts["ylim"])
    if opts.get("title"):
        ax.set_title(str(opts["title"]), fontsize=style["font_size"])
    ax.set_xlabel("Time (s)", fontsize=style["font_size"])
    ax.tick_params(labelsize=style["font_size"])
    if opts["show_events"]:
        _draw_events(ax, df, style)


def plot_joints(df, quantity: str, style: Mapping, opts: Mapping, fig="xx"):
    """Joint positions (deg, with the grey reference) or torques (N m) against time.

    Parameters
    ----------
    df : pandas.DataFrame
        A trajectory (columns of :data:`replicate.core.io.TRAJECTORY_COLUMNS`, SI units).
    quantity : {"position", "torque"}
    style, opts : mapping
        ``config['figures']['style']`` and the figure's options.

    Returns
    -------
    matplotlib.figure.Figure
        One Axes whose lines labelled ``joint 1..3`` use styles ``--``, ``-``, ``:``.
    """
    style = check_style(style)
    opts = _check_opts(opts, fig)
    if quantity not in ("position", "torque"):
        raise ValueError(f"quantity = {quantity!r}: expected 'position' or 'torque'")
    figure = _new_figure(style, opts)
    ax = figure.add_subplot()
    t = df["t"].to_numpy(dtype=float)
    lw = style["line_width"]
    for j in (1, 2, 3):
        if quantity == "position":
            y = np.degrees(df[f"q{j}"].to_numpy(dtype=float))
            if opts["show_reference"]:
                ax.plot(t, np.degrees(df[f"qd{j}"].to_numpy(dtype=float)), color="0.6",
                        lw=0.5 * lw, ls=JOINT_STYLES[j], label=f"_qd{j}", gid="reference")
        else:
            y = df[f"tau{j}"].to_numpy(dtype=float)
        ax.plot(t, y, color="k", lw=lw, ls=JOINT_STYLES[j], label=f"joint {j}")
    ax.set_ylabel("Position (deg)" if quantity == "position" else "Torque (N m)",
                  fontsize=style["font_size"])
    if quantity == "torque":
        ax.axhline(0.0, color="0.8", lw=0.4, zorder=0)
    _apply_common(ax, df, style, opts)
    if opts["legend"]:
        handles = [h for h in ax.get_lines() if h.get_label().startswith("joint")]
        if quantity == "position" and opts["show_reference"]:
            from matplotlib.lines import Line2D

            handles.append(Line2D([], [], color="0.6", lw=0.5 * lw, label="$q^d$"))
        ax.legend(handles=handles, fontsize=style["font_size"] * 0.85, frameon=False,
                  loc="best", handlelength=2.5)
    return figure


def plot_markov_chain(df, style: Mapping, opts: Mapping, fig="21"):
    """Fig. 21: the Markov mode (1-24) of the run as a step plot, with the three sets."""
    style = check_style(style)
    opts = _check_opts(opts, fig)
    if "mode" not in df:
        raise ValueError("Fig. 21 needs the 'mode' column of a Markovian trajectory")
    mode = df["mode"].to_numpy(dtype=float)
    if np.isnan(mode).any() or mode.min() < 1 or mode.max() > N_MODES:
        raise ValueError(f"the 'mode' column must hold modes 1..{N_MODES}; found range "
                         f"[{np.nanmin(mode)}, {np.nanmax(mode)}] and NaN: "
                         f"{bool(np.isnan(mode).any())}")
    figure = _new_figure(style, opts)
    ax = figure.add_subplot()
    t = df["t"].to_numpy(dtype=float)
    ax.step(t, mode, where="post", color="k", lw=style["line_width"], label="mode")
    for y in (8.5, 16.5):
        ax.axhline(y, color="0.7", lw=0.5, ls="--", zorder=0)
    import matplotlib.transforms as mtransforms

    trans = mtransforms.blended_transform_factory(ax.transAxes, ax.transData)
    for name, y in zip(PHASES, (4.5, 12.5, 20.5), strict=True):
        ax.text(1.01, y, name.replace("_u", "$_u$").replace("_l", "$_l$"), transform=trans,
                va="center", fontsize=style["font_size"] * 0.85)
    ax.set_ylim(*opts.get("ylim", (0.5, N_MODES + 0.5)))
    ax.set_yticks([1, 4, 8, 12, 16, 20, 24])
    ax.set_ylabel("Markov chain (mode)", fontsize=style["font_size"])
    _apply_common(ax, df, style, opts)
    return figure


def _block_text(B: np.ndarray) -> tuple[str, str]:
    """Describe an 8x8 block: ('zero'|'diagonal'|'uniform'|'general', text)."""
    if np.allclose(B, 0):
        return "zero", "0"
    d = np.diag(B)
    off = B[~np.eye(B.shape[0], dtype=bool)]
    if np.allclose(off, 0):
        if np.allclose(d, d[0]):
            return "diagonal", f"{d[0]:.3g} I"
        return "diagonal", f"diag {d.min():.3g}-{d.max():.3g}"
    if np.allclose(d, d[0]) and np.allclose(off, off[0]):
        return "uniform", f"{d[0]:.3g} on diag., {off[0]:.3g} off"
    return "general", f"{B.min():.3g}-{B.max():.3g}"


# long: one drawing built top to bottom (sets, nodes, block arrows, labels); splitting it
# would only pass the axes around
def plot_markov_model(P, style: Mapping, opts: Mapping, fig="18"):
    """Fig. 18: the 24-mode Markov model drawn from the transition matrix ``P``.

    The sets AAA (modes 1-8), APA_u (9-16) and APA_l (17-24) are three columns of eight
    nodes. Each 8x8 block of ``P`` (eq. (37)) is drawn as: a note under its set for the
    diagonal blocks (transitions within the set); mode-to-mode arrows for a diagonal
    off-diagonal block (e.g. the fault ``P_f``: mode i -> i + 8); one thick arrow between
    the sets for a dense block; nothing for a zero block (listed as ``P_0`` at the bottom).
    """
    from matplotlib.patches import Circle, FancyArrowPatch, FancyBboxPatch

    style = check_style(style)
    opts = _check_opts(opts, fig)
    P = np.asarray(P, dtype=float)
    if P.shape != (N_MODES, N_MODES):
        raise ValueError(f"Fig. 18: the transition matrix P has shape {P.shape}; expected "
                         f"({N_MODES}, {N_MODES})")
    if (P < -1e-12).any() or not np.allclose(P.sum(axis=1), 1.0, atol=1e-6):
        raise ValueError("Fig. 18: P must be a stochastic matrix (entries >= 0, rows sum to 1)")
    fs = style["font_size"]
    figure = _new_figure(style, opts)
    ax = figure.add_subplot()
    ax.set_axis_off()
    xs = (0.0, 3.0, 6.0)
    ys = np.arange(8)[::-1] * 0.62
    r = 0.2
    names = ("AAA", "APA$_u$", "APA$_l$")
    for g, x in enumerate(xs):
        ax.add_patch(FancyBboxPatch((x - 0.55, ys[-1] - 0.45), 1.1, ys[0] - ys[-1] + 0.9,
                                    boxstyle="round,pad=0.05", fc="0.96", ec="0.3", lw=0.8))
        ax.text(x, ys[0] + 0.62, names[g], ha="center", va="bottom", fontsize=fs * 1.1,
                weight="bold")
        kind, text = _block_text(P[8 * g:8 * g + 8, 8 * g:8 * g + 8])
        ax.text(x, ys[-1] - 0.62, f"within the set, {BLOCK_NAMES[(g, g)]}:\n{text}",
                ha="center", va="top", fontsize=fs * 0.85)
        for i, y in enumerate(ys):
            ax.add_patch(Circle((x, y), r, fc="white", ec="k", lw=0.8, zorder=3))
            ax.text(x, y, str(8 * g + i + 1), ha="center", va="center", fontsize=fs * 0.85,
                    zorder=4)
    zero_blocks = []
    for a in range(3):
        for b in range(3):
            if a == b:
                continue
            B = P[8 * a:8 * a + 8, 8 * b:8 * b + 8]
            kind, text = _block_text(B)
            if kind == "zero":
                zero_blocks.append(f"{PHASES[a]}->{PHASES[b]}")
                continue
            adjacent = abs(a - b) == 1
            sign = 1 if b > a else -1
            # the reverse of a pair is offset so both directions stay visible
            off = 0.07 * sign if (P[8 * b:8 * b + 8, 8 * a:8 * a + 8] > 0).any() else 0.0
            rad = 0.0 if adjacent else -0.25 * sign
            if kind == "diagonal" and adjacent:
                for i in range(8):
                    if B[i, i] > 0:
                        ax.add_patch(FancyArrowPatch(
                            (xs[a] + sign * r, ys[i] + off), (xs[b] - sign * r, ys[i] + off),
                            arrowstyle="-|>", mutation_scale=6, lw=0.5, color="0.2",
                            shrinkA=1, shrinkB=1, gid=f"arrow-{a}-{b}"))
                ymid = ys[0] + 0.32 + (0.18 if sign < 0 else 0.0)
            else:
                y0 = ys[0] + 0.3 if not adjacent else np.mean(ys)
                ax.add_patch(FancyArrowPatch(
                    (xs[a], y0 + off), (xs[b], y0 + off), connectionstyle=f"arc3,rad={rad}",
                    arrowstyle="-|>", mutation_scale=10, lw=1.4, color="0.2",
                    gid=f"arrow-{a}-{b}"))
                ymid = y0 + (1.0 if not adjacent else 0.35)
            name = BLOCK_NAMES.get((a, b), f"P[{PHASES[a]}, {PHASES[b]}]")
            label = name + " = " + text + "  (" + f"{PHASES[a]} -> {PHASES[b]}".replace(
                "_u", "$_u$").replace("_l", "$_l$") + ")"
            ax.text((xs[a] + xs[b]) / 2, ymid, label, ha="center", va="bottom",
                    fontsize=fs * 0.8, color="0.1")
    if zero_blocks:
        ax.text(3.0, ys[-1] - 1.35, "no transitions ($\\mathcal{P}_0 = 0$): "
                + ", ".join(zero_blocks).replace("_u", "$_u$").replace("_l", "$_l$"),
                ha="center", va="top", fontsize=fs * 0.8)
    ax.set_xlim(-1.0, 7.0)
    ax.set_ylim(ys[-1] - 1.7, ys[0] + 1.6)
    ax.set_aspect("equal")
    if opts.get("title"):
        ax.set_title(str(opts["title"]), fontsize=fs)
    return figure


def save_figure(figure, pdf, png, dpi: float) -> None:
    """Write ``figure`` to ``pdf`` and ``png`` atomically (no timestamps in the PDF)."""
    with io.atomic_write(pdf) as tmp:
        figure.savefig(tmp, format="pdf", metadata={"CreationDate": None})
    with io.atomic_write(png) as tmp:
        figure.savefig(tmp, format="png", dpi=dpi)


def _check_input(fig: str, path: Path) -> None:
    expected = Path(FIGURES[fig].input_path)
    if (path.parent.name, path.stem) != (expected.parent.name, expected.stem):
        raise ValueError(f"figure {fig}: input {path} is not .../{expected.parent.name}/"
                         f"{expected.stem}.parquet")


def make_figure(fig: str, inputs, style: Mapping, opts: Mapping):
    """Build figure ``fig`` ('02'..'21') from its parquet input; return the Figure.

    ``style`` and ``opts`` are ``config['figures']['style']`` and the figure's options.
    """
    if fig not in FIGURES:
        raise ValueError(f"figure {fig!r}: expected one of {sorted(FIGURES)}")
    paths = [Path(p) for p in (inputs if isinstance(inputs, list | tuple) else [inputs])]
    if len(paths) != 1:
        raise ValueError(f"figure {fig}: exactly one input file, got {[str(p) for p in paths]}")
    _check_input(fig, paths[0])
    quantity = FIGURES[fig].quantity
    if quantity == "model":
        mats, _ = io.read_gains(paths[0])
        if "P" not in mats:
            raise ValueError(f"{paths[0]}: gains table has no transition matrix 'P'")
        return plot_markov_model(mats["P"], style, opts, fig)
    df, _ = io.read_trajectory(paths[0])
    if quantity == "chain":
        return plot_markov_chain(df, style, opts, fig)
    return plot_joints(df, quantity, style, opts, fig)
