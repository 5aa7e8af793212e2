"""Figures 2-21 of Sections VI-VII from parquet files (matplotlib, Agg canvas).

======  =====================  ===========  ===================================
figure  experiment             controller   quantity
======  =====================  ===========  ===================================
2, 3    fully_actuated         quasi_lpv    joint positions (deg), torques (N m)
4, 5    fully_actuated         game_theory  positions, torques
6, 7    underactuated          quasi_lpv    positions, torques
8, 9    underactuated          game_theory  positions, torques
10, 11  fault_no_brakes        quasi_lpv    positions, torques
12, 13  fault_no_brakes        game_theory  positions, torques
14, 15  fault_brakes           quasi_lpv    positions, torques
16, 17  fault_brakes           game_theory  positions, torques
18      (Markov gains)         markov       the Markov model, drawn from P (24 x 24)
19, 20  markov_fault           markovian    positions, torques
21      markov_fault           markovian    the Markov chain (``mode`` column)
======  =====================  ===========  ===================================

As in the paper, joint 1 is dashed, joint 2 solid and joint 3 dotted (black); the
reference ``q^d`` is drawn thin grey with the same dash pattern. Thin vertical lines mark
the disturbance start (first non-zero ``taud``), every change of the ``phase`` column
(fault, brakes, APA_u -> APA_l) and, for Markovian runs, the first mode outside AAA.
Fig. 1 (a photograph) is not reproducible.

Matplotlib is imported inside the functions only; figures are built on a
``matplotlib.figure.Figure`` with an Agg canvas (no pyplot state) and written atomically.

Examples
--------
>>> FIGURE_SPECS["05"]
('fully_actuated', 'game_theory', 'torque')
>>> sorted(FIGURE_SPECS) == [f"{n:02d}" for n in range(2, 22)]
True
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from replicate import io

__all__ = [
    "FIGURE_SPECS",
    "JOINT_STYLES",
    "event_lines",
    "plot_joints",
    "plot_markov_chain",
    "plot_markov_model",
    "make_figure",
    "save_figure",
    "cli",
]

FIGURE_SPECS: dict[str, tuple[str, str, str]] = {
    "02": ("fully_actuated", "quasi_lpv", "position"),
    "03": ("fully_actuated", "quasi_lpv", "torque"),
    "04": ("fully_actuated", "game_theory", "position"),
    "05": ("fully_actuated", "game_theory", "torque"),
    "06": ("underactuated", "quasi_lpv", "position"),
    "07": ("underactuated", "quasi_lpv", "torque"),
    "08": ("underactuated", "game_theory", "position"),
    "09": ("underactuated", "game_theory", "torque"),
    "10": ("fault_no_brakes", "quasi_lpv", "position"),
    "11": ("fault_no_brakes", "quasi_lpv", "torque"),
    "12": ("fault_no_brakes", "game_theory", "position"),
    "13": ("fault_no_brakes", "game_theory", "torque"),
    "14": ("fault_brakes", "quasi_lpv", "position"),
    "15": ("fault_brakes", "quasi_lpv", "torque"),
    "16": ("fault_brakes", "game_theory", "position"),
    "17": ("fault_brakes", "game_theory", "torque"),
    "18": ("markov", "uarm2", "model"),
    "19": ("markov_fault", "markovian", "position"),
    "20": ("markov_fault", "markovian", "torque"),
    "21": ("markov_fault", "markovian", "chain"),
}
"""Figure number -> (experiment or gains folder, controller or file stem, quantity)."""

CAPTIONS = {
    "02": "Joint position, quasi-LPV control, fully actuated configuration",
    "03": "Applied torque, quasi-LPV control, fully actuated configuration",
    "04": "Joint position, game theory control, fully actuated configuration",
    "05": "Applied torque, game theory control, fully actuated configuration",
    "06": "Joint position, quasi-LPV control, underactuated configuration",
    "07": "Applied torque, quasi-LPV control, underactuated configuration",
    "08": "Joint position, game theory control, underactuated configuration",
    "09": "Applied torque, game theory control, underactuated configuration",
    "10": "Joint position, quasi-LPV control, fault occurrence",
    "11": "Applied torque, quasi-LPV control, fault occurrence",
    "12": "Joint position, game theory control, fault occurrence",
    "13": "Applied torque, game theory control, fault occurrence",
    "14": "Joint position, quasi-LPV control, reconfiguration with brakes",
    "15": "Applied torque, quasi-LPV control, reconfiguration with brakes",
    "16": "Joint position, game theory control, reconfiguration with brakes",
    "17": "Applied torque, game theory control, reconfiguration with brakes",
    "18": "Markovian model of a manipulator with free joint fault",
    "19": "Joint position, H-infinity Markovian control",
    "20": "Applied torque, H-infinity Markovian control",
    "21": "Markov chain, H-infinity Markovian control",
}

JOINT_STYLES = {1: "--", 2: "-", 3: ":"}
"""Line style of each joint (Section VI-A: dashed joint 1, solid joint 2, dotted joint 3)."""

STYLE_KEYS = {"width_in": 3.5, "height_in": 2.6, "dpi": 150, "font_size": 7.0,
              "line_width": 1.0}
OPTION_KEYS = {"xlim", "ylim", "show_reference", "show_events", "legend", "title",
               "width_in", "height_in"}
SETS = ("AAA", "APA_u", "APA_l")
BLOCK_NAMES = {(0, 0): r"$\mathcal{P}_{AAA}$", (1, 1): r"$\mathcal{P}_{APA_u}$",
               (2, 2): r"$\mathcal{P}_{APA_l}$", (0, 1): r"$\mathcal{P}_f$",
               (1, 2): r"$\mathcal{P}_s$", (2, 1): r"$\mathcal{P}_s$"}
"""Names of the 8x8 blocks of P in eq. (37)."""


def _check_style(style: Mapping) -> dict:
    if not isinstance(style, Mapping):
        raise ValueError(f"figures.style = {style!r}: expected a mapping")
    out = dict(STYLE_KEYS)
    for key, val in style.items():
        if key not in STYLE_KEYS:
            raise ValueError(f"figures.style.{key}: unknown key; expected {sorted(STYLE_KEYS)}")
        if not isinstance(val, int | float) or isinstance(val, bool) or not val > 0:
            raise ValueError(f"figures.style.{key} = {val!r}: must be a number > 0")
        out[key] = float(val)
    return out


def _check_opts(opts: Mapping, fig: str) -> dict:
    if not isinstance(opts, Mapping):
        raise ValueError(f"figures.fig{fig} = {opts!r}: expected a mapping")
    for key, val in opts.items():
        if key not in OPTION_KEYS:
            raise ValueError(f"figures.fig{fig}.{key}: unknown option; expected one of "
                             f"{sorted(OPTION_KEYS)}")
        if key in ("xlim", "ylim"):
            if (not isinstance(val, list | tuple) or len(val) != 2
                    or not all(isinstance(v, int | float) for v in val) or val[0] >= val[1]):
                raise ValueError(f"figures.fig{fig}.{key} = {val!r}: needs [low, high], "
                                 f"low < high")
        if key in ("show_reference", "show_events", "legend") and not isinstance(val, bool):
            raise ValueError(f"figures.fig{fig}.{key} = {val!r}: must be true or false")
        if key in ("width_in", "height_in") and not (isinstance(val, int | float) and val > 0):
            raise ValueError(f"figures.fig{fig}.{key} = {val!r}: must be a number > 0")
    return dict(opts)


def _new_figure(style: dict, opts: dict, default_size=None):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    w, h = default_size or (style["width_in"], style["height_in"])
    fig = Figure(figsize=(opts.get("width_in", w), opts.get("height_in", h)),
                 layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def event_lines(df) -> list[tuple[float, str]]:
    """``[(t, label), ...]``: disturbance start, phase changes, first Markov mode > 8.

    >>> import pandas as pd
    >>> df = pd.DataFrame({"t": [0.0, 1.0, 2.0], "phase": ["AAA", "AAA", "APA_u"],
    ...     "taud1": [0.0, 0.1, 0.0], "taud2": [0.0] * 3, "taud3": [0.0] * 3})
    >>> event_lines(df)
    [(1.0, 'disturbance'), (2.0, 'APA_u')]
    """
    t = df["t"].to_numpy(dtype=float)
    out = []
    taud = np.abs(df[["taud1", "taud2", "taud3"]].to_numpy(dtype=float)).max(axis=1)
    k = np.nonzero(taud > 0)[0]
    if k.size:
        out.append((float(t[k[0]]), "disturbance"))
    ph = df["phase"].astype(str).to_numpy()
    for i in np.nonzero(ph[1:] != ph[:-1])[0] + 1:
        out.append((float(t[i]), str(ph[i])))
    if "mode" in df and not any(lbl != "disturbance" for _, lbl in out):
        mode = df["mode"].to_numpy(dtype=float)
        k = np.nonzero(mode > 8)[0]
        if k.size:
            out.append((float(t[k[0]]), "fault"))
    return sorted(out)


def _draw_events(ax, df, style):
    import matplotlib.transforms as mtransforms

    trans = mtransforms.blended_transform_factory(ax.transData, ax.transAxes)
    for t, label in event_lines(df):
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
    if opts.get("show_events", True):
        _draw_events(ax, df, style)


def plot_joints(df, quantity: str, style: Mapping, opts: Mapping | None = None, fig="xx"):
    """Joint positions (deg, with the grey reference) or torques (N m) against time.

    Parameters
    ----------
    df : pandas.DataFrame
        A trajectory (columns of :data:`replicate.io.TRAJECTORY_COLUMNS`, SI units).
    quantity : {"position", "torque"}
    style, opts : mapping
        ``config['figures']['style']`` and the figure's options.

    Returns
    -------
    matplotlib.figure.Figure
        One Axes whose lines labelled ``joint 1..3`` use styles ``--``, ``-``, ``:``.
    """
    style = _check_style(style)
    opts = _check_opts(opts or {}, fig)
    if quantity not in ("position", "torque"):
        raise ValueError(f"quantity = {quantity!r}: expected 'position' or 'torque'")
    figure = _new_figure(style, opts)
    ax = figure.add_subplot()
    t = df["t"].to_numpy(dtype=float)
    lw = style["line_width"]
    for j in (1, 2, 3):
        if quantity == "position":
            y = np.degrees(df[f"q{j}"].to_numpy(dtype=float))
            if opts.get("show_reference", True):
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
    if opts.get("legend", True):
        handles = [h for h in ax.get_lines() if h.get_label().startswith("joint")]
        if quantity == "position" and opts.get("show_reference", True):
            from matplotlib.lines import Line2D

            handles.append(Line2D([], [], color="0.6", lw=0.5 * lw, label="$q^d$"))
        ax.legend(handles=handles, fontsize=style["font_size"] * 0.85, frameon=False,
                  loc="best", handlelength=2.5)
    return figure


def plot_markov_chain(df, style: Mapping, opts: Mapping | None = None, fig="21"):
    """Fig. 21: the Markov mode (1-24) of the run as a step plot, with the three sets."""
    style = _check_style(style)
    opts = _check_opts(opts or {}, fig)
    if "mode" not in df:
        raise ValueError("Fig. 21 needs the 'mode' column of a Markovian trajectory")
    mode = df["mode"].to_numpy(dtype=float)
    if np.isnan(mode).any() or mode.min() < 1 or mode.max() > 24:
        raise ValueError(f"the 'mode' column must hold modes 1..24; found range "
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
    for name, y in zip(SETS, (4.5, 12.5, 20.5), strict=True):
        ax.text(1.01, y, name.replace("_u", "$_u$").replace("_l", "$_l$"), transform=trans,
                va="center", fontsize=style["font_size"] * 0.85)
    ax.set_ylim(*opts.get("ylim", (0.5, 24.5)))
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


def plot_markov_model(P, style: Mapping, opts: Mapping | None = None, fig="18"):
    """Fig. 18: the 24-mode Markov model drawn from the transition matrix ``P``.

    The sets AAA (modes 1-8), APA_u (9-16) and APA_l (17-24) are three columns of eight
    nodes. Each 8x8 block of ``P`` (eq. (37)) is drawn as: a note under its set for the
    diagonal blocks (transitions within the set); mode-to-mode arrows for a diagonal
    off-diagonal block (e.g. the fault ``P_f``: mode i -> i + 8); one thick arrow between
    the sets for a dense block; nothing for a zero block (listed as ``P_0`` at the bottom).
    """
    from matplotlib.patches import Circle, FancyArrowPatch, FancyBboxPatch

    style = _check_style(style)
    opts = _check_opts(opts or {}, fig)
    P = np.asarray(P, dtype=float)
    if P.shape != (24, 24):
        raise ValueError(f"Fig. 18: the transition matrix P has shape {P.shape}; expected "
                         f"(24, 24)")
    if (P < -1e-12).any() or not np.allclose(P.sum(axis=1), 1.0, atol=1e-6):
        raise ValueError("Fig. 18: P must be a stochastic matrix (entries >= 0, rows sum to 1)")
    fs = style["font_size"]
    figure = _new_figure(style, opts, default_size=(7.0, 4.6))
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
                zero_blocks.append(f"{SETS[a]}->{SETS[b]}")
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
            name = BLOCK_NAMES.get((a, b), f"P[{SETS[a]}, {SETS[b]}]")
            label = name + " = " + text + "  (" + f"{SETS[a]} -> {SETS[b]}".replace(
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
    folder, stem, _ = FIGURE_SPECS[fig]
    if (path.parent.name, path.stem) != (folder, stem):
        raise ValueError(f"figure {fig}: input {path} is not .../{folder}/{stem}.parquet")


def make_figure(fig: str, inputs, style: Mapping, opts: Mapping | None = None):
    """Build figure ``fig`` ('02'..'21') from its parquet input; return the Figure."""
    if fig not in FIGURE_SPECS:
        raise ValueError(f"figure {fig!r}: expected one of {sorted(FIGURE_SPECS)}")
    paths = [Path(p) for p in (inputs if isinstance(inputs, list | tuple) else [inputs])]
    if len(paths) != 1:
        raise ValueError(f"figure {fig}: exactly one input file, got {[str(p) for p in paths]}")
    _check_input(fig, paths[0])
    _, _, quantity = FIGURE_SPECS[fig]
    if quantity == "model":
        mats, _ = io.read_gains(paths[0])
        if "P" not in mats:
            raise ValueError(f"{paths[0]}: gains table has no transition matrix 'P'")
        return plot_markov_model(mats["P"], style, opts, fig)
    df, _ = io.read_trajectory(paths[0])
    if quantity == "chain":
        return plot_markov_chain(df, style, opts, fig)
    return plot_joints(df, quantity, style, opts, fig)


def cli(argv: list[str]) -> int:
    """``python -m replicate figure --fig NN --inputs F --style JSON --opts JSON --pdf --png``."""
    ap = argparse.ArgumentParser(prog="replicate figure", description=cli.__doc__)
    ap.add_argument("--fig", required=True, choices=sorted(FIGURE_SPECS))
    ap.add_argument("--inputs", nargs="+", required=True)
    ap.add_argument("--style", required=True, help="JSON of config['figures']['style']")
    ap.add_argument("--opts", default="{}", help="JSON of config['figures']['figNN']")
    ap.add_argument("--pdf", required=True)
    ap.add_argument("--png", required=True)
    args = ap.parse_args(argv)
    try:
        style, opts = json.loads(args.style), json.loads(args.opts)
    except json.JSONDecodeError as exc:
        raise ValueError(f"--style/--opts: not valid JSON ({exc})") from None
    figure = make_figure(args.fig, args.inputs, style, opts)
    dpi = _check_style(style)["dpi"]
    if not math.isfinite(dpi):
        raise ValueError(f"figures.style.dpi = {dpi!r}: must be finite")
    save_figure(figure, args.pdf, args.png, dpi)
    print(f"figure {args.fig} ({CAPTIONS[args.fig]}): wrote {args.pdf}, {args.png}")
    return 0
