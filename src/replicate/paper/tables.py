"""Tables I-IV of the paper from the reproduced data (CSV + Markdown).

* Table I: the robot parameters, read through :func:`replicate.arm.model.load_parameters`.
* Table II: gamma of each method and phase from the gains files
  (``results/gains/<controller>/<phase>.parquet``, entry ``gamma``); CSV columns exactly
  ``controller, phase, gamma, paper_gamma``. ``gamma_infimum`` (when a gains file holds
  it) appears only in the Markdown.
* Table III: the linearization points of the Markov model (entries ``q_lin`` and
  ``dq_lin`` of ``results/gains/markov/uarm2.parquet``, in rad and rad/s, shown in degrees).
* Table IV: the energy ``sum_j integral |tau_j| dt`` of the runs of Figs. 15, 17, 20; CSV
  columns exactly ``controller, energy_Nms, paper_energy_Nms``. The integral is the left
  Riemann sum over the samples, exact for the zero-order-hold torque (A-CMP-1).

Markdown is rendered by :func:`replicate.core.markdown.markdown_table`.

Examples
--------
>>> TABLE4_COLUMNS
('controller', 'energy_Nms', 'paper_energy_Nms')
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from replicate.core import io
from replicate.core.markdown import markdown_table
from replicate.core.vocabulary import PHASES, TABLE2_CONTROLLERS, TABLE4_RUNS
from replicate.paper.metrics import energy
from replicate.paper.reference import load_reference

__all__ = [
    "TABLE2_COLUMNS",
    "TABLE3_COLUMNS",
    "TABLE4_COLUMNS",
    "table1",
    "table2",
    "table3",
    "table4",
    "write_table",
]

TABLE2_COLUMNS = ("controller", "phase", "gamma", "paper_gamma")
TABLE4_COLUMNS = ("controller", "energy_Nms", "paper_energy_Nms")
TABLE3_COLUMNS = (*PHASES, "q1_deg", "q2_deg", "q3_deg", "dq1_deg_s", "dq2_deg_s",
                  "dq3_deg_s", "source")
"""One column per phase (the mode numbers of the point), then the point itself."""


def write_table(df, csv_path, md_path, title: str, md_frame=None, notes: Sequence[str] = (),
                formats: dict | None = None) -> None:
    """Write ``df`` as CSV and (``md_frame`` or ``df``) as a Markdown table, atomically."""
    with io.atomic_write(csv_path) as tmp:
        df.to_csv(tmp, index=False, float_format="%.10g")
    md = md_frame if md_frame is not None else df
    text = [f"# {title}", "", markdown_table(list(md.columns), md.itertuples(index=False),
                                               formats)]
    if notes:
        text += [""] + [f"{n}" for n in notes]
    with io.atomic_write(md_path) as tmp:
        tmp.write_text("\n".join(text) + "\n", encoding="utf-8")


# --------------------------------------------------------------------------------------
def table1(parameters_path):
    """Table I (robot parameters) from the parameter CSV, one row per link."""
    import pandas as pd

    from replicate.arm.model import load_parameters

    p = load_parameters(parameters_path)
    return pd.DataFrame({"link": [1, 2, 3], "m_kg": p.m, "I_kgm2": p.I, "L_m": p.L,
                         "lc_m": p.lc, "F_kgm2_per_s": p.F})


def _scalar(mats: dict, name: str, path) -> float | None:
    if name not in mats:
        return None
    arr = np.asarray(mats[name], dtype=float)
    if arr.size != 1:
        raise ValueError(f"{path}: entry {name!r} has shape {arr.shape}; expected a scalar")
    return float(arr.ravel()[0])


def table2(gains_paths: Sequence, reference_dir):
    """Table II: ``(csv_frame, md_frame)`` of gamma per controller and phase.

    ``gains_paths`` must be the six files ``<controller>/<phase>.parquet`` of
    ``quasi_lpv`` and ``game_theory``. ``paper_gamma`` comes from Table II (APA_u, APA_l)
    and from the text of Section VI-A (AAA).
    """
    import pandas as pd

    ref2 = load_reference("table2_gamma.csv", reference_dir)
    refg = load_reference("gamma.csv", reference_dir)
    paper, where = {}, {}
    for _, r in refg.iterrows():
        paper[(r["controller"], r["phase"])] = float(r["gamma"])
        where[(r["controller"], r["phase"])] = f"text, {r['section']}"
    for _, r in ref2.iterrows():
        paper[(r["controller"], r["phase"])] = float(r["gamma"])
        where[(r["controller"], r["phase"])] = "Table II"
    found = {}
    for p in gains_paths:
        p = Path(p)
        key = (p.parent.name, p.stem)
        if key[0] not in TABLE2_CONTROLLERS or key[1] not in PHASES:
            raise ValueError(f"gains file {p}: expected results/gains/<controller>/<phase>."
                             f"parquet with controller in {TABLE2_CONTROLLERS} and phase in "
                             f"{PHASES}")
        if key in found:
            raise ValueError(f"gains file {p}: {key} given twice")
        mats, _ = io.read_gains(p)
        gamma = _scalar(mats, "gamma", p)
        if gamma is None:
            raise ValueError(f"{p}: gains table has no 'gamma' entry")
        found[key] = (gamma, _scalar(mats, "gamma_infimum", p))
    need = [(c, ph) for c in TABLE2_CONTROLLERS for ph in PHASES]
    missing = [f"{c}/{ph}" for c, ph in need if (c, ph) not in found]
    if missing:
        raise ValueError(f"table 2: gains files missing for {missing}")
    rows, md = [], []
    for c, ph in need:
        g, ginf = found[(c, ph)]
        pg = paper.get((c, ph), math.nan)
        rows.append({"controller": c, "phase": ph, "gamma": g, "paper_gamma": pg})
        md.append({"controller": c, "phase": ph, "gamma": g, "gamma_infimum": ginf,
                   "paper_gamma": pg, "paper source": where.get((c, ph), "-")})
    csv_df = pd.DataFrame(rows, columns=list(TABLE2_COLUMNS))
    md_df = pd.DataFrame(md)
    if md_df["gamma_infimum"].isna().all():
        md_df = md_df.drop(columns="gamma_infimum")
    return csv_df, md_df


def _points(q_lin, path) -> np.ndarray:
    arr = np.asarray(q_lin, dtype=float)
    arr = arr.reshape(arr.shape[0], -1) if arr.ndim == 3 else arr
    if arr.ndim != 2:
        raise ValueError(f"{path}: q_lin has shape {np.shape(q_lin)}; expected (points, 3|6)")
    if arr.shape[1] not in (3, 6) and arr.shape[0] in (3, 6):
        arr = arr.T
    if arr.shape[1] not in (3, 6) or arr.shape[0] not in (8, 24):
        raise ValueError(f"{path}: q_lin has shape {np.shape(q_lin)}; expected 8 or 24 points "
                         f"of 3 positions (or positions and velocities)")
    if np.abs(arr).max() > 2 * math.pi:
        raise ValueError(f"{path}: q_lin values up to {np.abs(arr).max():.3g} look like "
                         f"degrees; gains files hold SI units (rad, rad/s)")
    if arr.shape[0] == 24:
        for i in range(8):
            if not (np.allclose(arr[i], arr[i + 8]) and np.allclose(arr[i], arr[i + 16])):
                raise ValueError(f"{path}: modes {i + 1}, {i + 9}, {i + 17} have different "
                                 f"linearization points; Section VII-A keeps the point "
                                 f"across the sets AAA, APA_u, APA_l")
        arr = arr[:8]
    return arr


def table3(markov_gains_path):
    """Table III: the eight linearization points (degrees) and their three mode numbers."""
    import pandas as pd

    mats, _ = io.read_gains(markov_gains_path)
    for key in ("q_lin", "dq_lin"):
        if key not in mats:
            raise ValueError(f"{markov_gains_path}: the Markov gains hold no {key!r} "
                             "(linearization points)")
    deg = np.degrees(_points(mats["q_lin"], markov_gains_path))
    vel = np.degrees(_points(mats["dq_lin"], markov_gains_path))
    n = deg.shape[0]
    rows = [[i + 1, i + 1 + n, i + 1 + 2 * n, *deg[i, :3], *vel[i, :3], "gains q_lin"]
            for i in range(n)]
    return pd.DataFrame(rows, columns=list(TABLE3_COLUMNS))


def table4(trajectory_paths: Sequence, reference_dir, method: str = "left"):
    """Table IV: ``(csv_frame, md_frame)`` of the energy of Figs. 15, 17 and 20 in N m s."""
    import pandas as pd

    ref = load_reference("table4_energy.csv", reference_dir)
    paper = {r["controller"]: float(r["energy_Nms"]) for _, r in ref.iterrows()}
    found = {}
    for p in trajectory_paths:
        p = Path(p)
        exp, ctrl = p.parent.name, p.stem
        if ctrl not in TABLE4_RUNS or TABLE4_RUNS[ctrl][0] != exp:
            raise ValueError(f"trajectory {p}: Table IV uses "
                             f"{[f'{e}/{c}' for c, (e, _) in TABLE4_RUNS.items()]}")
        if ctrl in found:
            raise ValueError(f"trajectory {p}: {exp}/{ctrl} given twice")
        df, _ = io.read_trajectory(p)
        tau = df[["tau1", "tau2", "tau3"]].to_numpy(dtype=float)
        found[ctrl] = (energy(df["t"].to_numpy(dtype=float), tau, method),
                       float(df["t"].iloc[-1]))
    missing = [c for c in TABLE4_RUNS if c not in found]
    if missing:
        raise ValueError(f"table 4: trajectories missing for {missing}")
    rows, md = [], []
    for c, (exp, fig) in TABLE4_RUNS.items():
        e, t_end = found[c]
        rows.append({"controller": c, "energy_Nms": e, "paper_energy_Nms": paper.get(c)})
        md.append({"controller": c, "experiment": exp, "figure": f"Fig. {fig}", "t_end_s": t_end,
                   "energy_Nms": e, "paper_energy_Nms": paper.get(c, math.nan),
                   "ratio": e / paper[c] if paper.get(c) else math.nan})
    return pd.DataFrame(rows, columns=list(TABLE4_COLUMNS)), pd.DataFrame(md)
