"""Tests of replicate.paper.figures: every figure from synthetic parquet inputs."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from replicate.arm.fault_transition import transition_from_blocks
from replicate.cli import main as cli_main
from replicate.config import load_config
from replicate.core import io
from replicate.core.vocabulary import FIGURES
from replicate.paper import figures
from replicate.paper.metrics import events
from tests.conftest import ROOT

_FIGURES_CFG = load_config(ROOT)["figures"]
STYLE = {**_FIGURES_CFG["style"], "dpi": 40}  # every key of figures.style; low dpi: fast


def opts(fig: str, **over) -> dict:
    """The validated options of figure ``fig`` (config figures.figNN), with overrides."""
    return {**_FIGURES_CFG[f"fig{fig}"], **over}


def synthetic_trajectory(markov=False, Ts=0.01, t_end=6.0):
    t = np.arange(0.0, t_end + Ts / 2, Ts)
    s = np.clip(t / 4.0, 0, 1)
    shape = 10 * s**3 - 15 * s**4 + 6 * s**5
    cols = {"t": t}
    for j, qf in enumerate((20.0, -30.0, 30.0), start=1):
        qd = np.radians(qf) * shape
        cols[f"qd{j}"] = qd
        cols[f"dqd{j}"] = np.gradient(qd, t)
        cols[f"q{j}"] = qd + 0.01 * np.sin(5 * t + j)
        cols[f"dq{j}"] = np.gradient(cols[f"q{j}"], t)
        cols[f"tau{j}"] = 0.1 * j * np.cos(3 * t)
        cols[f"taud{j}"] = np.where(t >= 2.0, 0.05 * np.sin(4 * np.pi * t), 0.0)
    df = pd.DataFrame(cols)
    ph = np.where(t < 3.0, "AAA", np.where(t < 4.0, "APA_u", "APA_l"))
    df["phase"] = pd.Series(ph, dtype="string")
    if markov:
        df["mode"] = np.where(t < 1.0, 1, np.where(t < 3.0, 5, np.where(t < 4.0, 13, 21)))
    return df




@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    root = tmp_path_factory.mktemp("fig")
    out = {}
    for fig, spec in FIGURES.items():
        p = root / spec.input_path
        if not p.exists():
            if spec.quantity == "model":
                io.write_gains(p, {"P": transition_from_blocks(), "gamma": 10.0})
            else:
                io.write_trajectory(p, synthetic_trajectory(markov=p.stem == "markovian"))
        out[fig] = p
    return out


@pytest.mark.parametrize("fig", sorted(FIGURES))
def test_every_figure_writes_pdf_and_png(fig, inputs, tmp_path):
    pdf, png = tmp_path / f"fig{fig}.pdf", tmp_path / f"fig{fig}.png"
    assert cli_main(["figure", "--fig", fig, "--inputs", str(inputs[fig]), "--style",
                     json.dumps(STYLE), "--opts", json.dumps(opts(fig)), "--pdf", str(pdf),
                     "--png", str(png)]) == 0
    assert pdf.read_bytes()[:4] == b"%PDF" and pdf.stat().st_size > 1000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 500
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


@pytest.mark.parametrize("fig", ["02", "05", "09", "14", "19", "20"])
def test_joint_figures_use_the_paper_line_styles(fig, inputs):
    f = figures.make_figure(fig, inputs[fig], STYLE, opts(fig))
    ax = f.axes[0]
    joints = {ln.get_label(): ln for ln in ax.get_lines() if ln.get_label().startswith("joint")}
    assert {k: v.get_linestyle() for k, v in joints.items()} == {
        "joint 1": "--", "joint 2": "-", "joint 3": ":"}
    assert all(ln.get_color() in ("k", "black") for ln in joints.values())
    df, _ = io.read_trajectory(inputs[fig])
    y = joints["joint 3"].get_ydata()
    if FIGURES[fig].quantity == "position":
        assert np.allclose(y, np.degrees(df["q3"]))          # degrees
        assert ax.get_ylabel().startswith("Position (deg")
        refs = [ln for ln in ax.get_lines() if ln.get_gid() == "reference"]
        assert len(refs) == 3 and all(ln.get_linewidth() < joints["joint 1"].get_linewidth()
                                      for ln in refs)
    else:
        assert np.allclose(y, df["tau3"])                      # N m
        assert ax.get_ylabel() == "Torque (N m)"
    assert ax.get_xlabel() == "Time (s)"
    events = sorted(ln.get_xdata()[0] for ln in ax.get_lines() if ln.get_gid() == "event")
    assert events == pytest.approx([2.0, 3.0, 4.0])


def test_event_lines():
    df = synthetic_trajectory()
    assert [lbl for _, lbl in events(df)] == ["disturbance", "APA_u", "APA_l"]
    df["phase"] = pd.Series(["AAA"] * len(df), dtype="string")
    df["taud1"] = df["taud2"] = df["taud3"] = 0.0
    df["mode"] = np.where(df["t"] < 4.0, 8, 16)
    assert events(df) == [(pytest.approx(4.0), "fault")]


def test_show_events_and_legend_switch_off(inputs):
    f = figures.make_figure("02", inputs["02"], STYLE, opts("02", show_events=False,
                                                             legend=False))
    ax = f.axes[0]
    assert not [ln for ln in ax.get_lines() if ln.get_gid() == "event"]
    assert ax.get_legend() is None
    on = figures.make_figure("02", inputs["02"], STYLE, opts("02")).axes[0]
    assert on.get_legend() is not None


def test_fig21_is_a_step_plot_of_the_mode(inputs):
    f = figures.make_figure("21", inputs["21"], STYLE, opts("21"))
    ax = f.axes[0]
    (step,) = [ln for ln in ax.get_lines() if ln.get_label() == "mode"]
    assert step.get_drawstyle() == "steps-post"
    assert set(np.unique(step.get_ydata())) == {1, 5, 13, 21}
    assert ax.get_ylim() == (0.5, 24.5)


def test_fig21_rejects_a_run_without_modes(tmp_path):
    p = tmp_path / "markov_fault" / "markovian.parquet"
    io.write_trajectory(p, synthetic_trajectory())
    with pytest.raises(ValueError, match="'mode' column"):
        figures.make_figure("21", p, STYLE, opts("21"))


def test_fig18_draws_the_block_structure(inputs):
    f = figures.make_figure("18", inputs["18"], STYLE, opts("18"))
    ax = f.axes[0]
    arrows = [p.get_gid() for p in ax.patches if (p.get_gid() or "").startswith("arrow")]
    # P_f: 8 arrows AAA -> APA_u; P_s: 8 + 8 between APA_u and APA_l; no arrow for P_0
    assert arrows.count("arrow-0-1") == 8
    assert arrows.count("arrow-1-2") == 8 and arrows.count("arrow-2-1") == 8
    assert not {"arrow-1-0", "arrow-0-2", "arrow-2-0"} & set(arrows)
    texts = " ".join(t.get_text() for t in ax.texts)
    assert "0.27 on diag., 0.09 off" in texts and "0.1 I" in texts and "0.2 I" in texts
    assert all(str(m) in [t.get_text() for t in ax.texts] for m in range(1, 25))
    with pytest.raises(ValueError, match="stochastic"):
        figures.plot_markov_model(np.ones((24, 24)), STYLE, opts("18"))
    with pytest.raises(ValueError, match=r"\(24, 24\)"):
        figures.plot_markov_model(np.eye(8), STYLE, opts("18"))


def test_bad_options_and_inputs_raise(inputs, tmp_path):
    with pytest.raises(ValueError, match="figures.fig05.colour: unknown option"):
        figures.make_figure("05", inputs["05"], STYLE, opts("05", colour="red"))
    with pytest.raises(ValueError, match="ylim"):
        figures.make_figure("05", inputs["05"], STYLE, opts("05", ylim=[1, 0]))
    with pytest.raises(ValueError, match="figures.fig05.legend = 'yes': must be true or false"):
        figures.make_figure("05", inputs["05"], STYLE, opts("05", legend="yes"))
    with pytest.raises(ValueError, match="figures.style.dpi = -1: must be a number > 0"):
        figures.make_figure("05", inputs["05"], {**STYLE, "dpi": -1}, opts("05"))
    with pytest.raises(ValueError, match="is not .../fully_actuated/game_theory.parquet"):
        figures.make_figure("05", inputs["02"], STYLE, opts("05"))
    f = figures.make_figure("02", inputs["02"], STYLE, opts("02", xlim=[1.0, 3.0],
                                                             ylim=[-40, 40],
                                                             show_reference=False))
    ax = f.axes[0]
    assert ax.get_xlim() == (1.0, 3.0) and ax.get_ylim() == (-40.0, 40.0)
    assert not [ln for ln in ax.get_lines() if ln.get_gid() == "reference"]


def test_options_and_style_have_no_hidden_defaults(inputs, tmp_path, capsys):
    """Every switch and style key comes from the validated configuration: leaving one out
    is an error naming it (the defaults live in config/schema.yaml only)."""
    partial = {k: v for k, v in opts("05").items() if k != "show_reference"}
    with pytest.raises(ValueError, match=r"'figures.fig05' = \['show_reference'\]: rule"):
        figures.make_figure("05", inputs["05"], STYLE, partial)
    style = {k: v for k, v in STYLE.items() if k != "font_size"}
    with pytest.raises(ValueError, match=r"missing keys \['font_size'\]"):
        figures.make_figure("05", inputs["05"], style, opts("05"))
    # through the command: exit 1, "error: ...", no output
    pdf, png = tmp_path / "f.pdf", tmp_path / "f.png"
    assert cli_main(["figure", "--fig", "05", "--inputs", str(inputs["05"]), "--style",
                     json.dumps(STYLE), "--opts", "{}", "--pdf", str(pdf),
                     "--png", str(png)]) == 1
    assert "error: config key 'figures.fig05' = " in capsys.readouterr().err
    assert not pdf.exists() and not png.exists()


def test_figure_inputs_are_the_published_ones():
    """The figure -> input file mapping of Sections VI-VII, written out (a rename of a
    trajectory, a gains file or a quantity is caught here)."""
    traj = "results/trajectories/{}/{}.parquet".format
    expected = {
        "02": (traj("fully_actuated", "quasi_lpv"), "position"),
        "03": (traj("fully_actuated", "quasi_lpv"), "torque"),
        "04": (traj("fully_actuated", "game_theory"), "position"),
        "05": (traj("fully_actuated", "game_theory"), "torque"),
        "06": (traj("underactuated", "quasi_lpv"), "position"),
        "07": (traj("underactuated", "quasi_lpv"), "torque"),
        "08": (traj("underactuated", "game_theory"), "position"),
        "09": (traj("underactuated", "game_theory"), "torque"),
        "10": (traj("fault_no_brakes", "quasi_lpv"), "position"),
        "11": (traj("fault_no_brakes", "quasi_lpv"), "torque"),
        "12": (traj("fault_no_brakes", "game_theory"), "position"),
        "13": (traj("fault_no_brakes", "game_theory"), "torque"),
        "14": (traj("fault_brakes", "quasi_lpv"), "position"),
        "15": (traj("fault_brakes", "quasi_lpv"), "torque"),
        "16": (traj("fault_brakes", "game_theory"), "position"),
        "17": (traj("fault_brakes", "game_theory"), "torque"),
        "18": ("results/gains/markov/uarm2.parquet", "model"),
        "19": (traj("markov_fault", "markovian"), "position"),
        "20": (traj("markov_fault", "markovian"), "torque"),
        "21": (traj("markov_fault", "markovian"), "chain"),
    }
    assert {k: (f.input_path, f.quantity) for k, f in FIGURES.items()} == expected
