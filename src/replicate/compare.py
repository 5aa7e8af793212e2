"""Reference data, claim metrics and the comparison report (Sections VI-VII).

The paper's numbers are transcribed in ``data/reference/*.csv`` (each row names the
section, the place and the line of the extracted text it comes from); its qualitative
claims are in ``data/reference/claims.csv``, each with the metric that tests it and the
rule for the verdict. This module

* loads and validates those tables (:func:`load_reference`; a missing or malformed
  table raises ``ValueError`` naming the file and the problem),
* implements the metrics on trajectories (:func:`energy`, :func:`settling_time`,
  :func:`total_variation`, :func:`subsiding_time`, :func:`hysteresis_crossings`,
  :func:`disturbance_ratio`, ...), each documented and unit-tested on synthetic
  signals,
* writes ``results/comparison.md`` and ``results/comparison_headline.md``
  (:func:`cli`, ``python -m replicate compare ...``).

Trajectories are identified by their path ``.../<experiment>/<controller>.parquet`` and
gains by ``.../<controller>/<phase>.parquet`` (the documented layout).

Examples
--------
>>> import numpy as np
>>> t = np.arange(0.0, 1.0001, 0.01)
>>> round(energy(t, np.full((t.size, 3), 0.5)), 6)   # 3 joints x 0.5 N m x 1 s
1.5
>>> settling_time(t, np.where(t < 0.5, 2.0, 0.1), t0=0.0, band=0.5)
0.5
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = [
    "CONTROLLERS",
    "PHASES",
    "REFERENCE_FILES",
    "METRICS",
    "load_reference",
    "load_errata",
    "energy",
    "total_variation",
    "settling_time",
    "subsiding_time",
    "hysteresis_crossings",
    "disturbance_ratio",
    "phase_switches",
    "fault_time",
    "brake_window",
    "controlled_mask",
    "reference_numbers",
    "evaluate_claims",
    "check_assumption_ids",
    "register_entries",
    "build_report",
    "cli",
]

CONTROLLERS = ("game_theory", "quasi_lpv", "markovian")
PHASES = ("AAA", "APA_u", "APA_l")
CONTROLLED_JOINTS = {"AAA": (0, 1, 2), "APA_u": (1, 2), "APA_l": (0, 2), "brake": ()}
"""0-based controlled joints q_c of each phase (Section VI-B); none while braking."""

PROVENANCE = ("section", "location", "text_line")
ASSUMPTION_ID = re.compile(r"^A-[A-Z]+-(\d+|\*)$")


# --------------------------------------------------------------------------------------
# reference tables
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RefSpec:
    """Columns of one reference table and the rules its values must follow."""

    columns: tuple[str, ...]
    numeric: tuple[str, ...] = ()
    key: tuple[str, ...] = ()
    choices: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    json_columns: tuple[str, ...] = ()


_PROV = PROVENANCE
REFERENCE_FILES: dict[str, RefSpec] = {
    "table1_parameters.csv": RefSpec(
        ("link", "m_kg", "I_kgm2", "L_m", "lc_m", "F_kgm2_per_s", *_PROV),
        numeric=("link", "m_kg", "I_kgm2", "L_m", "lc_m", "F_kgm2_per_s", "text_line"),
        key=("link",),
    ),
    "table2_gamma.csv": RefSpec(
        ("controller", "phase", "gamma", *_PROV, "quote"),
        numeric=("gamma", "text_line"),
        key=("controller", "phase"),
        choices={"controller": ("game_theory", "quasi_lpv"), "phase": ("APA_u", "APA_l")},
    ),
    "gamma.csv": RefSpec(
        ("id", "controller", "experiment", "phase", "gamma", *_PROV, "quote"),
        numeric=("gamma", "text_line"),
        key=("id",),
        choices={"controller": CONTROLLERS, "phase": (*PHASES, "all")},
    ),
    "table3_linearization.csv": RefSpec(
        ("point_AAA", "point_APA_u", "point_APA_l", "q1_deg", "q2_deg", "q3_deg",
         "dq1_deg_s", "dq2_deg_s", "dq3_deg_s", *_PROV),
        numeric=("point_AAA", "point_APA_u", "point_APA_l", "q1_deg", "q2_deg", "q3_deg",
                 "dq1_deg_s", "dq2_deg_s", "dq3_deg_s", "text_line"),
        key=("point_AAA",),
    ),
    "table4_energy.csv": RefSpec(
        ("controller", "experiment", "figure", "energy_Nms", *_PROV, "quote"),
        numeric=("figure", "energy_Nms", "text_line"),
        key=("controller",),
        choices={"controller": CONTROLLERS},
    ),
    "disturbance_ratio.csv": RefSpec(
        ("id", "experiment", "start_s", "ratio", *_PROV, "quote"),
        numeric=("start_s", "ratio", "text_line"),
        key=("id",),
    ),
    "positions_at_fault.csv": RefSpec(
        ("id", "experiments", "t_s", "q_deg", *_PROV, "quote"),
        numeric=("t_s", "q_deg", "text_line"),
        key=("id",),
    ),
    "claims.csv": RefSpec(
        ("id", "section", "text_line", "quote", "metric", "inputs", "params", "rule",
         "assumptions"),
        numeric=("text_line",),
        key=("id",),
        json_columns=("params",),
    ),
    "explanations.csv": RefSpec(("ref_id", "explanation", "assumption_ids"), key=("ref_id",)),
}
"""Every reference table of ``data/reference``, its columns and its validation rules."""

ERRATA_COLUMNS = ("id", "location", "printed", "derived", "consequence", "evidence")


def _read_csv_rows(path: Path, columns: Sequence[str]) -> list[dict[str, str]]:
    if not path.is_file():
        raise ValueError(f"{path}: reference table missing (expected columns {list(columns)})")
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            header = reader.fieldnames or []
            rows = list(reader)
    except (csv.Error, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: not a readable CSV file ({exc})") from exc
    missing = [c for c in columns if c not in header]
    if missing:
        raise ValueError(f"{path}: missing columns {missing}; expected {list(columns)}")
    if not rows:
        raise ValueError(f"{path}: the table has no rows")
    for i, row in enumerate(rows, start=2):
        if None in row or any(v is None for v in row.values()):
            raise ValueError(f"{path}: line {i} has a different number of fields than the header")
    return rows


def load_reference(name: str, reference_dir: str | Path = "data/reference"):
    """Load and validate the reference table ``name`` (a key of :data:`REFERENCE_FILES`).

    Returns
    -------
    pandas.DataFrame
        Numeric columns as floats, JSON columns parsed, everything else as strings.

    Raises
    ------
    ValueError
        Naming the file and the problem: file missing, column missing, empty table, a
        value that is not a finite number, a duplicated key, a value outside its set,
        a malformed JSON cell.

    Examples
    --------
    >>> load_reference("table4_energy.csv", "/nonexistent")
    Traceback (most recent call last):
    ...
    ValueError: /nonexistent/table4_energy.csv: reference table missing (expected columns [...])
    """
    import pandas as pd

    if name not in REFERENCE_FILES:
        raise ValueError(f"reference table {name!r}: unknown; expected one of "
                         f"{sorted(REFERENCE_FILES)}")
    spec = REFERENCE_FILES[name]
    path = Path(reference_dir) / name
    rows = _read_csv_rows(path, spec.columns)
    out: dict[str, list] = {c: [] for c in spec.columns}
    for i, row in enumerate(rows, start=2):
        for c in spec.columns:
            raw = (row[c] or "").strip()
            if c in spec.numeric:
                try:
                    val = float(raw)
                except ValueError:
                    raise ValueError(f"{path}: line {i}, column {c!r} = {raw!r} is not a "
                                     f"number") from None
                if not math.isfinite(val):
                    raise ValueError(f"{path}: line {i}, column {c!r} = {raw!r} is not finite")
                out[c].append(val)
            elif c in spec.json_columns:
                try:
                    out[c].append(json.loads(raw) if raw else {})
                except json.JSONDecodeError as exc:
                    raise ValueError(f"{path}: line {i}, column {c!r} is not valid JSON "
                                     f"({exc})") from None
            else:
                if c in spec.choices and raw not in spec.choices[c]:
                    raise ValueError(f"{path}: line {i}, column {c!r} = {raw!r}: expected one "
                                     f"of {list(spec.choices[c])}")
                out[c].append(raw)
    df = pd.DataFrame(out)
    if "text_line" in df and (df["text_line"] < 1).any():
        raise ValueError(f"{path}: column 'text_line' must hold line numbers >= 1")
    if spec.key:
        dup = df.duplicated(list(spec.key), keep=False)
        if dup.any():
            keys = df.loc[dup, list(spec.key)].drop_duplicates().to_dict("records")
            raise ValueError(f"{path}: duplicated key {list(spec.key)}: {keys}")
    if name == "claims.csv":
        for _, row in df.iterrows():
            if row["metric"] not in METRICS:
                raise ValueError(f"{path}: claim {row['id']!r}: metric {row['metric']!r} is "
                                 f"not implemented; expected one of {sorted(METRICS)}")
            if not isinstance(row["params"], dict) or "verdict" not in row["params"]:
                raise ValueError(f"{path}: claim {row['id']!r}: params must be a JSON object "
                                 f"with a 'verdict' entry")
            _check_verdict_spec(row["params"]["verdict"], f"{path}: claim {row['id']!r}")
            if not [s for s in row["inputs"].split(";") if s.strip()]:
                raise ValueError(f"{path}: claim {row['id']!r}: no inputs")
        _check_ids(df["assumptions"], path)
    if name == "explanations.csv":
        _check_ids(df["assumption_ids"], path)
    return df


def _split_ids(cell: str) -> list[str]:
    return [s.strip() for s in str(cell).replace(",", ";").split(";") if s.strip()]


def _check_ids(column: Iterable[str], path: Path) -> None:
    for cell in column:
        for aid in _split_ids(cell):
            if not ASSUMPTION_ID.match(aid):
                raise ValueError(f"{path}: assumption id {aid!r} is malformed; expected "
                                 f"A-TOPIC-n (e.g. A-GT-1) or A-TOPIC-* ")


def load_errata(path: str | Path = "data/errata.csv"):
    """Load ``data/errata.csv`` (columns :data:`ERRATA_COLUMNS`); ValueError if malformed."""
    import pandas as pd

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: errata table missing (expected columns {list(ERRATA_COLUMNS)})")
    rows = _read_csv_rows(path, ERRATA_COLUMNS)
    df = pd.DataFrame([{c: (r[c] or "").strip() for c in ERRATA_COLUMNS} for r in rows])
    if (df["id"] == "").any() or df["id"].duplicated().any():
        raise ValueError(f"{path}: every erratum needs a unique, non-empty id")
    return df


# --------------------------------------------------------------------------------------
# metrics on signals
# --------------------------------------------------------------------------------------
def energy(t, tau, method: str = "left") -> float:
    """Energy of Table IV: ``sum_j integral |tau_j| dt`` in N m s.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times in s (increasing).
    tau : array_like, shape (n,) or (n, m)
        Torques in N m, one column per joint.
    method : {"left", "trapezoid"}
        ``"left"`` (default) is the left Riemann sum ``sum_k |tau_k| (t_{k+1} - t_k)``,
        exact for a zero-order-hold torque (the torque of sample k acts on
        ``[t_k, t_{k+1})``; the last sample acts on no interval). ``"trapezoid"`` is the
        trapezoidal rule over the samples.

    Examples
    --------
    >>> round(energy([0.0, 0.5, 1.0], [[1.0], [-1.0], [5.0]]), 6)
    1.0
    >>> round(energy([0.0, 0.5, 1.0], [[1.0], [-1.0], [5.0]], method="trapezoid"), 6)
    2.0
    """
    t = np.asarray(t, dtype=float)
    a = np.abs(np.asarray(tau, dtype=float))
    if a.ndim == 1:
        a = a[:, None]
    if t.ndim != 1 or a.shape[0] != t.size or t.size < 2:
        raise ValueError(f"energy: t has shape {t.shape} and tau {a.shape}; need n >= 2 "
                         f"samples of both")
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise ValueError("energy: sample times must be strictly increasing")
    if method == "left":
        return float((a[:-1] * dt[:, None]).sum())
    if method == "trapezoid":
        return float((0.5 * (a[:-1] + a[1:]) * dt[:, None]).sum())
    raise ValueError(f"energy: method = {method!r}; expected 'left' or 'trapezoid'")


def total_variation(x) -> float:
    """Total variation ``sum_j sum_k |x_j(k+1) - x_j(k)|`` (summed over columns).

    A measure of how much a torque oscillates: a monotone ramp has the variation of its
    net change, an oscillation adds twice its amplitude per cycle.

    >>> total_variation([0.0, 1.0, 0.0, 1.0])
    3.0
    """
    a = np.asarray(x, dtype=float)
    if a.ndim == 1:
        a = a[:, None]
    return float(np.abs(np.diff(a, axis=0)).sum())


def settling_time(t, err, t0: float, band: float) -> float:
    """Time after ``t0`` from which ``|err|`` stays within ``band`` up to the end.

    Parameters
    ----------
    t : array_like, shape (n,)
    err : array_like, shape (n,) or (n, m)
        Error signal; with several columns the largest ``|err_j|`` counts.
    t0 : float
        Start of the search (the disturbance start).
    band : float
        Half-width of the band, in the units of ``err``.

    Returns
    -------
    float
        ``t_s - t0`` where ``t_s`` is the first sample time after which the error never
        leaves the band again; 0 if it never leaves the band after ``t0``; ``inf`` if it
        is outside the band at the last sample (never settles within the run).

    >>> settling_time([0, 1, 2, 3, 4], [0, 5, 0.1, 5, 0.1], t0=0, band=1.0)
    4.0
    >>> settling_time([0, 1, 2], [0, 0, 5], t0=0, band=1.0)
    inf
    """
    t = np.asarray(t, dtype=float)
    e = np.abs(np.asarray(err, dtype=float))
    if e.ndim == 2:
        e = e.max(axis=1)
    m = t >= t0 - 1e-9
    tt, ee = t[m], e[m]
    if tt.size == 0:
        raise ValueError(f"settling_time: no sample at or after t0 = {t0}")
    above = np.nonzero(ee > band)[0]
    if above.size == 0:
        return 0.0
    k = int(above[-1])
    if k == tt.size - 1:
        return math.inf
    return float(tt[k + 1] - t0)


def subsiding_time(t, v, t0: float, t1: float, rel_band: float, floor: float,
                   quiet: float = 0.0):
    """Time an oscillation takes to subside inside the window ``[t0, t1)``.

    The oscillation has subsided once ``|v|`` (largest column) stays below
    ``max(rel_band * peak, floor)`` until the end of the window, ``peak`` being the
    largest ``|v|`` in the window.

    An oscillating signal passes through zero twice per period, so a quiet stretch
    shorter than ``quiet`` seconds before ``t1`` does not count as subsided.

    Returns
    -------
    (float, bool)
        The time after ``t0`` and a flag that is True when the oscillation had not
        subsided (stayed below the threshold for ``quiet`` s) by the end of the window;
        the time is then a lower bound, ``t1 - t0``.

    >>> t = np.arange(0, 3, 0.001)
    >>> v = 10 * np.exp(-2 * t) * np.cos(20 * t)
    >>> s, censored = subsiding_time(t, v, 0.0, 3.0, 0.1, 0.0)
    >>> round(s, 1), censored      # exp(-2 s) = 0.1 at s = 1.15
    (1.1, False)
    """
    t = np.asarray(t, dtype=float)
    a = np.abs(np.asarray(v, dtype=float))
    if a.ndim == 2:
        a = a.max(axis=1)
    m = (t >= t0 - 1e-9) & (t < t1 - 1e-9)
    idx = np.nonzero(m)[0]
    if idx.size == 0:
        raise ValueError(f"subsiding_time: no sample in [{t0}, {t1})")
    w = a[idx]
    thr = max(rel_band * float(w.max()), floor)
    above = np.nonzero(w > thr)[0]
    if above.size == 0:
        return 0.0, False
    k = int(above[-1])
    if k == idx.size - 1 or t1 - t[idx[k + 1]] < quiet - 1e-9:
        return float(t1 - t0), True
    return float(t[idx[k + 1]] - t0), False


def hysteresis_crossings(x, h: float) -> int:
    """Number of sign changes of ``x`` counted with hysteresis ``h``.

    The state becomes +1 when ``x > h`` and -1 when ``x < -h``; every change of state
    is one crossing (one half-cycle of an oscillation). Noise smaller than ``h`` never
    counts; one full oscillation cycle gives 2.

    >>> hysteresis_crossings(np.sin(np.linspace(0, 4 * np.pi, 400)), 0.1)
    3
    >>> hysteresis_crossings([0.05, -0.05, 0.05], 0.1)
    0
    """
    state = 0
    n = 0
    for v in np.asarray(x, dtype=float):
        s = 1 if v > h else (-1 if v < -h else 0)
        if s and s != state:
            if state:
                n += 1
            state = s
    return n


# --------------------------------------------------------------------------------------
# trajectory helpers
# --------------------------------------------------------------------------------------
def _col(df, prefix: str) -> np.ndarray:
    return df[[f"{prefix}{j}" for j in (1, 2, 3)]].to_numpy(dtype=float)


def phase_switches(df) -> list[tuple[float, str, str]]:
    """``[(t, from_phase, to_phase), ...]`` at every change of the ``phase`` column."""
    ph = df["phase"].astype(str).to_numpy()
    t = df["t"].to_numpy(dtype=float)
    idx = np.nonzero(ph[1:] != ph[:-1])[0] + 1
    return [(float(t[k]), str(ph[k - 1]), str(ph[k])) for k in idx]


def fault_time(df) -> float | None:
    """Time the run leaves the fully actuated phase AAA (the fault), else None.

    If the ``phase`` column never leaves AAA but a Markov ``mode`` column exists, the
    first sample with a mode above 8 (outside the AAA set) is used.
    """
    for t, a, _ in phase_switches(df):
        if a == "AAA":
            return t
    if "mode" in df:
        mode = df["mode"].to_numpy(dtype=float)
        k = np.nonzero(mode > 8)[0]
        if k.size:
            return float(df["t"].iloc[int(k[0])])
    return None


def brake_window(df) -> tuple[float, float] | None:
    """``(t_on, t_off)`` of the brake phase (``t_off``: first sample after it), else None."""
    ph = df["phase"].astype(str).to_numpy()
    t = df["t"].to_numpy(dtype=float)
    k = np.nonzero(ph == "brake")[0]
    if k.size == 0:
        return None
    after = k[-1] + 1
    return float(t[k[0]]), float(t[after] if after < t.size else t[-1])


def controlled_mask(df) -> np.ndarray:
    """Boolean (n, 3): which joints are controlled at each sample (by the ``phase``)."""
    ph = df["phase"].astype(str).to_numpy()
    mask = np.zeros((ph.size, 3), dtype=bool)
    for name in np.unique(ph):
        if name not in CONTROLLED_JOINTS:
            raise ValueError(f"trajectory phase {name!r}: expected one of "
                             f"{sorted(CONTROLLED_JOINTS)}")
        mask[np.ix_(ph == name, list(CONTROLLED_JOINTS[name]))] = True
    return mask


def _window(df, t0=None, t1=None) -> np.ndarray:
    t = df["t"].to_numpy(dtype=float)
    m = np.ones(t.size, dtype=bool)
    if t0 is not None:
        m &= t >= float(t0) - 1e-9
    if t1 is not None:
        m &= t <= float(t1) + 1e-9
    if not m.any():
        raise ValueError(f"no trajectory sample in the window [{t0}, {t1}] s")
    return m


def _joints(params, default=(1, 2, 3)) -> list[int]:
    js = params.get("joints", list(default))
    if not js or any(j not in (1, 2, 3) for j in js):
        raise ValueError(f"claim params joints = {js!r}: 1-based joints in 1..3")
    return [j - 1 for j in js]


def disturbance_ratio(df, start_s: float) -> dict:
    """Peak ``|tau_d|`` after the disturbance start over ``|tau|`` at the start sample.

    Per joint ``j``: ``max_{t >= t_s} |taud_j(t)| / |tau_j(t_s)|`` with ``t_s`` the first
    sample at or after ``start_s``; joints the disturbance does not act on (zero peak)
    give NaN. ``ratio`` is the largest per-joint ratio; ``ratio_of_maxima`` is
    ``max_j peak_j / max_j |tau_j(t_s)|`` over the acting joints.

    >>> import pandas as pd
    >>> df = pd.DataFrame({"t": [0.0, 1.0, 2.0], "tau1": [1.0, 2.0, 2.0],
    ...     "tau2": [1.0, 1.0, 1.0], "tau3": [1.0, 4.0, 4.0], "taud1": [0.0, 0.0, 1.0],
    ...     "taud2": [0.0] * 3, "taud3": [0.0, 0.0, -1.0]})
    >>> r = disturbance_ratio(df, 1.0)
    >>> r["ratio"], r["per_joint"][2], r["ratio_of_maxima"]
    (0.5, 0.25, 0.25)
    """
    t = df["t"].to_numpy(dtype=float)
    k0 = int(np.searchsorted(t, float(start_s) - 1e-9))
    if k0 >= t.size:
        raise ValueError(f"disturbance start {start_s} s is after the last sample {t[-1]} s")
    taud = np.abs(_col(df, "taud"))[k0:]
    tau0 = np.abs(_col(df, "tau")[k0])
    peak = taud.max(axis=0)
    acts = peak > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        per = np.where(acts, peak / tau0, np.nan)
    ratio = float(np.nanmax(per)) if acts.any() else math.nan
    rom = float(peak[acts].max() / tau0[acts].max()) if acts.any() and tau0[acts].max() > 0 \
        else math.nan
    return {"start_sample_s": float(t[k0]), "peak_Nm": peak.tolist(),
            "torque_at_start_Nm": tau0.tolist(), "per_joint": per.tolist(), "ratio": ratio,
            "ratio_of_maxima": rom}


# --------------------------------------------------------------------------------------
# claim metrics: f(run, params) -> (value, note); run is a trajectory DataFrame or, for
# inputs written "gains:<controller>/<phase>", the (matrices, metadata) of a gains file
# --------------------------------------------------------------------------------------
def _m_settling_time(df, p):
    t = df["t"].to_numpy(dtype=float)
    js = _joints(p)
    q = np.degrees(_col(df, "q"))
    if p.get("target", "qf") == "qf":
        if "qf_deg" not in p:
            raise ValueError("settling_time: params need qf_deg for target 'qf'")
        e = (q - np.asarray(p["qf_deg"], dtype=float))[:, js]
    else:
        e = np.where(controlled_mask(df), q - np.degrees(_col(df, "qd")), 0.0)[:, js]
    val = settling_time(t, e, float(p["t0"]), float(p["band_deg"]))
    return val, f"band {p['band_deg']} deg about {p.get('target', 'qf')}, from t0 = {p['t0']} s"


def _m_torque_tv(df, p):
    m = _window(df, p.get("t0"), p.get("t1"))
    return total_variation(_col(df, "tau")[m][:, _joints(p)]), "N m"


def _m_final_error(df, p):
    q = np.degrees(_col(df, "q")[-1])
    e = np.abs(q - np.asarray(p["qf_deg"], dtype=float))[_joints(p)]
    if not np.all(np.isfinite(e)):
        return math.inf, "non-finite final position"
    return float(e.max()), f"deg at t = {float(df['t'].iloc[-1]):g} s"


def _m_brake_oscillation(df, p):
    w = brake_window(df)
    if w is None:
        raise ValueError("brake_oscillation_time: the trajectory has no 'brake' phase")
    t = df["t"].to_numpy(dtype=float)
    v = np.degrees(_col(df, "dq"))
    s, censored = subsiding_time(t, v, w[0], w[1], float(p["rel_band"]),
                                 float(p["floor_deg_s"]), float(p.get("quiet_s", 0.0)))
    note = f"brake phase {w[0]:.3f}-{w[1]:.3f} s"
    if censored:
        note += "; still oscillating when the brakes release (lower bound)"
    return s, note


def _m_oscillation_count(df, p):
    j = int(p["joint"]) - 1
    m = _window(df, p.get("t0"), p.get("t1"))
    e = np.degrees(df[f"q{j + 1}"].to_numpy(float) - df[f"qd{j + 1}"].to_numpy(float))[m]
    n = hysteresis_crossings(e, float(p["hysteresis_deg"]))
    return float(n), (f"half-cycles of e{j + 1} = q{j + 1} - qd{j + 1} beyond "
                      f"+-{p['hysteresis_deg']} deg; peak-to-peak {np.ptp(e):.3g} deg")


def _m_rms_tracking(df, p):
    m = _window(df, p.get("t0"), p.get("t1"))
    mask = controlled_mask(df)[m]
    e = np.degrees(_col(df, "q") - _col(df, "qd"))[m]
    if not mask.any():
        raise ValueError("rms_tracking_error: no controlled joint in the window")
    return float(np.sqrt(np.mean(e[mask] ** 2))), "deg, controlled joints of each phase"


def _m_max_abs_torque(df, p):
    m = _window(df, p.get("t0"), p.get("t1"))
    return float(np.abs(_col(df, "tau")[m][:, _joints(p)]).max()), "N m"


def _zoh(df, times) -> np.ndarray:
    t = df["t"].to_numpy(dtype=float)
    k = np.clip(np.searchsorted(t, np.asarray(times) + 1e-9, side="right") - 1, 0, t.size - 1)
    return _col(df, "tau")[k]


def _m_max_torque_rate(df, p):
    tf = fault_time(df)
    if tf is None:
        raise ValueError("max_torque_rate: the trajectory has no fault (never leaves AAA)")
    dt = float(p["dt_s"])
    grid = np.arange(tf - dt, tf + float(p["window_s"]) + 1e-9, dt)
    tau = _zoh(df, grid)[:, _joints(p)]
    rate = np.abs(np.diff(tau, axis=0)).max() / dt
    return float(rate), f"N m/s on a {dt:g} s grid, {tf:g} s to {tf + p['window_s']:g} s"


def _m_restart_torque(df, p):
    w = brake_window(df)
    tf = fault_time(df)
    if w is None or tf is None:
        raise ValueError("restart_torque_ratio: the trajectory needs a fault and a brake phase")
    before = np.abs(_col(df, "tau")[_window(df, 0.0, tf - 1e-6)]).max()
    after = np.abs(_col(df, "tau")[_window(df, w[1], w[1] + float(p["window_s"]))]).max()
    if before == 0:
        return math.inf, "zero torque before the fault"
    return float(after / before), f"max|tau| {after:.3g} after release / {before:.3g} before fault"


def _mode(df):
    if "mode" not in df:
        raise ValueError("the trajectory has no 'mode' column (Markovian runs only)")
    return df["mode"].to_numpy(dtype=float)


def _m_mode_jump(df, p):
    mode = _mode(df)
    tf = fault_time(df)
    if tf is None:
        raise ValueError("mode_jump: the trajectory has no fault")
    t = df["t"].to_numpy(dtype=float)
    k = int(np.searchsorted(t, tf - 1e-9))
    if k == 0:
        raise ValueError("mode_jump: the fault is at the first sample")
    return float(mode[k] - mode[k - 1]), f"mode {mode[k - 1]:g} -> {mode[k]:g} at {t[k]:g} s"


def _m_initial_mode(df, p):
    return float(_mode(df)[0]), "mode at t = 0"


def _m_energy(df, p):
    t = df["t"].to_numpy(dtype=float)
    return energy(t, _col(df, "tau"), p.get("method", "left")), "N m s (left Riemann, ZOH)"


def _m_gamma(gains, p):
    mats, _ = gains
    if "gamma" not in mats:
        raise ValueError("gamma: the gains file has no 'gamma' entry")
    return float(np.asarray(mats["gamma"]).ravel()[0]), "attenuation level of the gains file"


METRICS: dict[str, Callable] = {
    "settling_time": _m_settling_time,
    "torque_total_variation": _m_torque_tv,
    "final_error": _m_final_error,
    "brake_oscillation_time": _m_brake_oscillation,
    "oscillation_count": _m_oscillation_count,
    "rms_tracking_error": _m_rms_tracking,
    "max_abs_torque": _m_max_abs_torque,
    "max_torque_rate": _m_max_torque_rate,
    "restart_torque_ratio": _m_restart_torque,
    "mode_jump": _m_mode_jump,
    "initial_mode": _m_initial_mode,
    "energy": _m_energy,
    "gamma": _m_gamma,
}
"""Claim metrics by name (the ``metric`` column of ``claims.csv``)."""

VERDICT_KINDS = ("greater_first", "less_first", "increasing", "all_above", "all_below",
                 "all_at_least", "all_equal")
_EPS = 1e-9


def _check_verdict_spec(spec, where: str) -> None:
    if not isinstance(spec, dict) or spec.get("kind") not in VERDICT_KINDS:
        raise ValueError(f"{where}: verdict = {spec!r}; kind must be one of {VERDICT_KINDS}")
    if spec["kind"].startswith("all_") and "value" not in spec:
        raise ValueError(f"{where}: verdict kind {spec['kind']!r} needs a 'value'")


def verdict(values: Sequence[float], spec: Mapping) -> bool:
    """Apply a verdict rule of ``claims.csv`` to the metric values (in input order).

    >>> verdict([3.0, 1.0, 2.0], {"kind": "greater_first"})
    True
    >>> verdict([1.0, 2.0, 2.0], {"kind": "increasing"})
    False
    >>> verdict([1.0, 1.0], {"kind": "all_at_least", "value": 1.0})
    True
    """
    v = [float(x) for x in values]
    kind = spec["kind"]
    if kind == "greater_first":
        ok = all(v[0] > x + _EPS for x in v[1:])
        return ok and v[0] >= float(spec.get("min_first", -math.inf))
    if kind == "less_first":
        return all(v[0] < x - _EPS for x in v[1:])
    if kind == "increasing":
        return all(a < b - _EPS for a, b in zip(v, v[1:], strict=False))
    thr = float(spec["value"])
    if kind == "all_above":
        return all(x > thr for x in v)
    if kind == "all_below":
        return all(x < thr for x in v)
    if kind == "all_at_least":
        return all(x >= thr - 1e-6 for x in v)
    if kind == "all_equal":
        return all(abs(x - thr) <= 1e-6 for x in v)
    raise ValueError(f"verdict kind {kind!r}: expected one of {VERDICT_KINDS}")


# --------------------------------------------------------------------------------------
# reference numbers and their reproduction
# --------------------------------------------------------------------------------------
@dataclass
class Context:
    """Everything reproduced: tables (by name), trajectories and gains (by 'a/b' key)."""

    tables: dict = field(default_factory=dict)
    trajectories: dict = field(default_factory=dict)
    gains: dict = field(default_factory=dict)


@dataclass
class RefNumber:
    """One number printed in the paper and how to find its reproduction."""

    id: str
    quantity: str
    unit: str
    paper: float | tuple
    source: str
    kind: str
    key: dict


@dataclass
class Row:
    """One line of the comparison: a reference number against one reproduced value."""

    ref: RefNumber
    label: str
    reproduced: float | tuple | None
    rel_diff: float | None
    verdict: str
    note: str = ""


def _src(row) -> str:
    return f"{row['section']}, {row['location']} (text line {int(row['text_line'])})"


def reference_numbers(reference_dir) -> list[RefNumber]:
    """All numbers of the reference tables, each with an id (``T1-m_kg-1``, ``G-...``)."""
    out: list[RefNumber] = []
    t1 = load_reference("table1_parameters.csv", reference_dir)
    units = {"m_kg": "kg", "I_kgm2": "kg m^2", "L_m": "m", "lc_m": "m",
             "F_kgm2_per_s": "kg m^2/s"}
    for _, r in t1.iterrows():
        for c, u in units.items():
            link = int(r["link"])
            out.append(RefNumber(f"T1-{c}-{link}", f"Table I {c.split('_')[0]}_{link}", u,
                                 float(r[c]), _src(r), "T1", {"link": link, "col": c}))
    for _, r in load_reference("gamma.csv", reference_dir).iterrows():
        out.append(RefNumber(r["id"], f"gamma {r['controller']} {r['phase']} ({r['experiment']})",
                             "-", float(r["gamma"]), _src(r), "G",
                             {"controller": r["controller"], "phase": r["phase"]}))
    for _, r in load_reference("table2_gamma.csv", reference_dir).iterrows():
        out.append(RefNumber(f"T2-{r['controller']}-{r['phase']}",
                             f"Table II gamma {r['controller']} {r['phase']}", "-",
                             float(r["gamma"]), _src(r), "T2",
                             {"controller": r["controller"], "phase": r["phase"]}))
    for _, r in load_reference("table3_linearization.csv", reference_dir).iterrows():
        p = int(r["point_AAA"])
        vec = tuple(float(r[c]) for c in ("q1_deg", "q2_deg", "q3_deg", "dq1_deg_s",
                                          "dq2_deg_s", "dq3_deg_s"))
        out.append(RefNumber(f"T3-{p}", f"Table III point {p} (modes {p}/"
                             f"{int(r['point_APA_u'])}/{int(r['point_APA_l'])}) q, dq",
                             "deg, deg/s", vec, _src(r), "T3", {"point": p}))
    for _, r in load_reference("table4_energy.csv", reference_dir).iterrows():
        out.append(RefNumber(f"T4-{r['controller']}", f"Table IV energy {r['controller']} "
                             f"(Fig. {int(r['figure'])})", "N m s", float(r["energy_Nms"]),
                             _src(r), "T4", {"controller": r["controller"],
                                             "experiment": r["experiment"]}))
    for _, r in load_reference("disturbance_ratio.csv", reference_dir).iterrows():
        out.append(RefNumber(r["id"], f"peak |tau_d| / |tau(t_s)| ({r['experiment']})", "-",
                             float(r["ratio"]), _src(r), "DR",
                             {"experiment": r["experiment"], "start_s": float(r["start_s"])}))
    for _, r in load_reference("positions_at_fault.csv", reference_dir).iterrows():
        out.append(RefNumber(r["id"], f"joint positions at t = {r['t_s']:g} s "
                             f"({r['experiments']})", "deg", float(r["q_deg"]), _src(r), "QF",
                             {"experiments": _split_ids(r["experiments"]),
                              "t_s": float(r["t_s"])}))
    return out


def _rel(rep, paper) -> float:
    rep = np.atleast_1d(np.asarray(rep, dtype=float))
    paper = np.atleast_1d(np.asarray(paper, dtype=float))
    ok = np.isfinite(paper) & np.isfinite(rep)
    if not ok.any():
        return math.inf
    num = float(np.linalg.norm(rep[ok] - paper[ok]))
    den = float(np.linalg.norm(paper[ok]))
    if den == 0:
        return 0.0 if num <= 1e-9 else math.inf
    return num / den


def _gamma_of(gains) -> float | None:
    mats = gains[0]
    return float(np.asarray(mats["gamma"]).ravel()[0]) if "gamma" in mats else None


def _runs(ctx: Context, experiment: str) -> list[str]:
    return sorted(k for k in ctx.trajectories if k.split("/")[0] == experiment)


def reproduce(ref: RefNumber, ctx: Context) -> list[tuple[str, object, str]]:
    """``[(label, reproduced value or None, note), ...]`` for one reference number."""
    k = ref.key
    if ref.kind == "T1":
        tab = ctx.tables.get("table1")
        if tab is None:
            return [("", None, "results/tables/table1.csv not given")]
        row = tab[tab["link"] == k["link"]]
        return [("data/uarm2_parameters.csv", float(row[k["col"]].iloc[0]) if len(row) else None,
                 "")]
    if ref.kind == "T2":
        tab = ctx.tables.get("table2")
        if tab is None:
            return [("", None, "results/tables/table2.csv not given")]
        row = tab[(tab["controller"] == k["controller"]) & (tab["phase"] == k["phase"])]
        return [("table2.csv", float(row["gamma"].iloc[0]) if len(row) else None, "")]
    if ref.kind == "G":
        key = "markov/uarm2" if k["controller"] == "markovian" else \
            f"{k['controller']}/{k['phase']}"
        g = ctx.gains.get(key)
        if g is None:
            return [("", None, f"gains {key} not given")]
        mats = g[0]
        note = ""
        if "gamma_infimum" in mats:
            note = f"infimum {float(np.asarray(mats['gamma_infimum']).ravel()[0]):.4g}"
        return [(f"gains {key}", _gamma_of(g), note)]
    if ref.kind == "T3":
        tab = ctx.tables.get("table3")
        if tab is None:
            return [("", None, "results/tables/table3.csv not given")]
        row = tab[tab["AAA"] == k["point"]]
        if not len(row):
            return [("", None, f"point {k['point']} not in table3.csv")]
        r = row.iloc[0]
        if str(r["source"]).startswith("paper"):
            return [("", None, "the Markov gains hold no linearization points (q_lin)")]
        vec = tuple(float(r[c]) for c in ("q1_deg", "q2_deg", "q3_deg", "dq1_deg_s",
                                          "dq2_deg_s", "dq3_deg_s"))
        return [("gains markov/uarm2 q_lin", vec, "")]
    if ref.kind == "T4":
        tab = ctx.tables.get("table4")
        if tab is None:
            return [("", None, "results/tables/table4.csv not given")]
        row = tab[tab["controller"] == k["controller"]]
        return [(f"{k['experiment']}/{k['controller']}",
                 float(row["energy_Nms"].iloc[0]) if len(row) else None, "")]
    if ref.kind == "DR":
        runs = _runs(ctx, k["experiment"])
        if not runs:
            return [("", None, f"no trajectory of {k['experiment']}")]
        out = []
        for run in runs:
            d = disturbance_ratio(ctx.trajectories[run], k["start_s"])
            per = ", ".join("-" if not np.isfinite(x) else f"{x:.3g}" for x in d["per_joint"])
            out.append((run, d["ratio"], f"per joint [{per}]; max peak / max torque "
                        f"{d['ratio_of_maxima']:.3g}"))
        return out
    if ref.kind == "QF":
        out = []
        for exp in k["experiments"]:
            for run in _runs(ctx, exp):
                df = ctx.trajectories[run]
                t = df["t"].to_numpy(dtype=float)
                i = min(int(np.searchsorted(t, k["t_s"] - 1e-9)), t.size - 1)
                q = tuple(float(x) for x in np.degrees(_col(df, "q")[i]))
                out.append((run, q, f"q at t = {t[i]:g} s"))
        return out or [("", None, f"no trajectory of {k['experiments']}")]
    raise ValueError(f"reference kind {ref.kind!r} unknown")


def compare_numbers(refs: Sequence[RefNumber], ctx: Context, rel_tol: float) -> list[Row]:
    """Every reference number against its reproduction(s), with a verdict."""
    rows = []
    for ref in refs:
        for label, rep, note in reproduce(ref, ctx):
            if rep is None or (np.isscalar(rep) and not np.isfinite(rep)):
                rows.append(Row(ref, label, rep, None, "not available", note))
                continue
            paper = ref.paper
            if ref.kind == "QF":  # "approximately 15 deg for all joints"
                rel = float(np.max(np.abs(np.asarray(rep) - paper)) / abs(paper))
            else:
                rel = _rel(rep, paper)
            rows.append(Row(ref, label, rep, rel, "match" if rel <= rel_tol else "differs",
                            note))
    return rows


# --------------------------------------------------------------------------------------
# claims
# --------------------------------------------------------------------------------------
@dataclass
class ClaimResult:
    """A claim of the paper, its metric values (one per input) and the verdict."""

    id: str
    section: str
    quote: str
    metric: str
    rule: str
    assumptions: list[str]
    values: list[tuple[str, float, str]]
    verdict: str
    problem: str = ""


def evaluate_claims(claims, ctx: Context) -> list[ClaimResult]:
    """Evaluate every row of ``claims.csv`` on the trajectories/gains of ``ctx``."""
    out = []
    for _, c in claims.iterrows():
        params = dict(c["params"])
        spec = params.pop("verdict")
        fn = METRICS[c["metric"]]
        values, problem = [], ""
        for inp in [s.strip() for s in c["inputs"].split(";") if s.strip()]:
            if inp.startswith("gains:"):
                run = ctx.gains.get(inp[len("gains:"):])
            else:
                run = ctx.trajectories.get(inp)
            if run is None:
                problem = f"input {inp} not available"
                break
            try:
                val, note = fn(run, params)
            except (ValueError, KeyError) as exc:
                problem = f"{inp}: {exc}"
                break
            values.append((inp, val, note))
        if problem:
            v = "not evaluated"
        else:
            v = "supported" if verdict([x[1] for x in values], spec) else "not supported"
        out.append(ClaimResult(c["id"], c["section"], c["quote"], c["metric"], c["rule"],
                               _split_ids(c["assumptions"]), values, v, problem))
    return out


# --------------------------------------------------------------------------------------
# assumptions register
# --------------------------------------------------------------------------------------
_HEADING = re.compile(r"^#{2,4}\s+(A-[A-Z]+-\d+)\b[^\n]*$", re.M)


def github_anchor(heading: str) -> str:
    """GitHub's anchor for a Markdown heading text.

    >>> github_anchor("A-CMP-1: Energy of Table IV (left Riemann sum)")
    'a-cmp-1-energy-of-table-iv-left-riemann-sum'
    """
    s = heading.strip().lower()
    s = re.sub(r"[^\w\- ]", "", s)
    return s.replace(" ", "-")


def register_entries(texts: Iterable[str]) -> dict[str, str]:
    """``{assumption id: anchor}`` of every ``### A-<TOPIC>-n: title`` heading in ``texts``."""
    out = {}
    for text in texts:
        for m in _HEADING.finditer(text):
            heading = m.group(0).lstrip("#").strip()
            out.setdefault(m.group(1), github_anchor(heading))
    return out


def check_assumption_ids(cited: Iterable[str], defined: Iterable[str],
                         merged_register: bool) -> tuple[list[str], list[str]]:
    """Split cited ids into ``(missing, pending)``.

    An id is *missing* when it is not defined although its topic is (some ``A-TOPIC-n``
    exists) or the merged register ``docs/assumptions.md`` exists; it is *pending* when
    nobody has written that topic's entries yet (the register is being written). A
    topic wildcard ``A-TOPIC-*`` needs at least one entry of the topic.

    >>> check_assumption_ids(["A-GT-1", "A-GT-2", "A-LPV-1"], ["A-GT-1"], False)
    (['A-GT-2'], ['A-LPV-1'])
    >>> check_assumption_ids(["A-LPV-1"], ["A-GT-1"], True)
    (['A-LPV-1'], [])
    """
    defined = set(defined)
    topics = {d.rsplit("-", 1)[0] for d in defined}
    missing, pending = [], []
    for aid in dict.fromkeys(cited):
        topic = aid.rsplit("-", 1)[0]
        ok = (topic in topics) if aid.endswith("-*") else (aid in defined)
        if ok:
            continue
        if merged_register or topic in topics:
            missing.append(aid)
        else:
            pending.append(aid)
    return missing, pending


# --------------------------------------------------------------------------------------
# the report
# --------------------------------------------------------------------------------------
def _fmt(x, digits: int = 4) -> str:
    if x is None:
        return "n/a"
    if isinstance(x, tuple | list | np.ndarray):
        return "(" + ", ".join(_fmt(v, digits) for v in x) + ")"
    x = float(x)
    if math.isnan(x):
        return "n/a"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:.{digits}g}"


def _md_cell(s) -> str:
    return str(s).replace("|", "\\|").replace("\n", " ")


def _md_table(header: Sequence[str], rows: Iterable[Sequence]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    for r in rows:
        lines.append("| " + " | ".join(_md_cell(c) for c in r) + " |")
    return lines


NOT_REPRODUCED = [
    ("Fig. 1", "Photograph of the UArm II; a photograph of hardware cannot be reproduced."),
    ("Hardware experiments (Figs. 2-17, 19-21)",
     "Every figure here is a simulation of the rigid-body model (replicate.simulate), not a "
     "measurement; sensor noise, actuator limits, cogging and unmodelled friction are absent."),
    ("Motor model V = alpha tau, alpha = 4.4 V/N m (Section VI)",
     "Voltages are not modelled; the simulated motors deliver the commanded torque."),
    ("Servo-To-Go board, MATLAB dlls, DTMJLS toolbox [18]",
     "Implementation details of the authors' setup; the Markovian design is recomputed "
     "by this project's own code."),
    ("Constrained Markovian controllers [7], [12] (Section VII-C)",
     "The paper reports they 'do not work for this system'; not attempted."),
    ("Fault detection system [21]",
     "Assumed ideal, as in the paper: the fault is known at the instant it occurs."),
]


def build_report(rows: Sequence[Row], claims: Sequence[ClaimResult], errata,
                 explanations, register: dict[str, str], merged_register: bool,
                 rel_tol: float, sources: Mapping[str, str]) -> tuple[str, str]:
    """Return ``(comparison.md, comparison_headline.md)`` texts."""
    expl = {r["ref_id"]: r for _, r in explanations.iterrows()} if explanations is not None \
        else {}

    def explanation_for(ref_id: str):
        if ref_id in expl:
            return expl[ref_id]
        best = None
        for key, r in expl.items():
            if key.endswith("*") and ref_id.startswith(key[:-1]):
                if best is None or len(key) > len(best[0]):
                    best = (key, r)
        return best[1] if best else None

    def link(aid: str) -> str:
        if aid.endswith("-*"):
            return f"[{aid}](../docs/assumptions.md)"
        if aid in register:
            return f"[{aid}](../docs/assumptions.md#{register[aid]})"
        return f"{aid} (not yet in the register)"

    L = ["# Comparison with Siqueira & Terra (2004), Sections VI-VII", ""]
    L += ["Generated by `python -m replicate compare` from the reproduced tables, trajectories "
          "and gains and the reference data transcribed from the paper in `data/reference/`. "
          f"A reproduced number **matches** when its relative difference to the paper's is at "
          f"most {rel_tol:g} (config `compare.rel_tol`); for vectors the relative difference "
          "is ||reproduced - paper|| / ||paper|| (for the positions at the fault: the largest "
          "joint difference over the paper's value). \"Text line\" is the line of the "
          "extracted paper text (`siqueira-terra-2004.md`); the journal's page numbers are "
          "not recoverable from the extraction.", ""]
    if sources:
        L += ["Inputs: " + "; ".join(f"{k}: {len(v.split())} file(s)" for k, v in sources.items()),
              ""]
    n_match = sum(r.verdict == "match" for r in rows)
    n_diff = sum(r.verdict == "differs" for r in rows)
    n_na = sum(r.verdict == "not available" for r in rows)
    n_sup = sum(c.verdict == "supported" for c in claims)
    n_not = sum(c.verdict == "not supported" for c in claims)
    n_ne = sum(c.verdict == "not evaluated" for c in claims)
    L += [f"**Summary:** {n_match} numbers match, {n_diff} differ, {n_na} not available; "
          f"{n_sup} claims supported, {n_not} not supported, {n_ne} not evaluated.", ""]

    # numbers
    L += ["## 1. Reference numbers", ""]
    table = []
    unexplained = []
    cited: list[str] = []
    for r in rows:
        e = explanation_for(r.ref.id)
        note = r.note
        if r.verdict == "differs":
            if e is not None:
                ids = _split_ids(e["assumption_ids"])
                cited += ids
                note = "; ".join(x for x in (note, e["explanation"],
                                             " ".join(link(a) for a in ids)) if x)
            else:
                unexplained.append(r.ref.id)
                note = "; ".join(x for x in (note, "**unexplained**: add a row to "
                                             "data/reference/explanations.csv") if x)
        table.append((r.ref.id, r.ref.quantity, r.ref.source, _fmt(r.ref.paper),
                      _fmt(r.reproduced) + (f" [{r.label}]" if r.label else ""),
                      _fmt(r.rel_diff, 3), r.verdict, note))
    L += _md_table(["id", "quantity", "source", "paper", "reproduced", "rel. diff", "verdict",
                    "explanation / note"], table)
    L += [""]
    if unexplained:
        L += ["Differences without an explanation: " + ", ".join(sorted(set(unexplained))), ""]

    # claims
    L += ["## 2. Claims", "",
          "Each claim of Sections VI-VII is tested by a metric on the reproduced runs "
          "(`replicate.compare.METRICS`, parameters in `data/reference/claims.csv`).", ""]
    ctab = []
    for c in claims:
        cited += c.assumptions
        vals = "; ".join(f"{inp}: {_fmt(v)} ({note})" for inp, v, note in c.values)
        if c.problem:
            vals = (vals + "; " if vals else "") + c.problem
        ctab.append((c.id, c.section, f"\"{c.quote}\"", c.metric, vals, c.rule, c.verdict,
                     " ".join(link(a) for a in c.assumptions)))
    L += _md_table(["id", "section", "claim", "metric", "value(s)", "rule", "verdict",
                    "assumptions"], ctab)
    L += [""]

    # errata
    L += ["## 3. Errata of the printed paper", "",
          "Differences between the printed equations and a consistent derivation "
          "(`data/errata.csv`); the code follows the *derived* column.", ""]
    if errata is not None:
        L += _md_table(list(ERRATA_COLUMNS), errata[list(ERRATA_COLUMNS)].itertuples(
            index=False))
    L += [""]

    # not reproduced
    L += ["## 4. Not reproduced", ""]
    nr = list(NOT_REPRODUCED)
    for r in rows:
        if r.verdict == "not available":
            nr.append((r.ref.id, f"no reproduced value: {r.note or 'input missing'}"))
    for c in claims:
        if c.verdict == "not evaluated":
            nr.append((c.id, f"claim not evaluated: {c.problem}"))
    L += _md_table(["item", "reason"], nr)
    L += [""]

    # register status
    missing, pending = check_assumption_ids(cited, register, merged_register)
    L += ["## 5. Assumptions cited", ""]
    if not cited:
        L += ["No assumption entries cited."]
    else:
        L += ["Cited: " + ", ".join(link(a) for a in dict.fromkeys(cited)) + "."]
        if missing:
            L += ["", "**Cited but not defined in the register:** " + ", ".join(missing)]
        if pending:
            L += ["", "Pending (their topic has no entries in the register yet): "
                  + ", ".join(pending)]
    L += [""]

    # headline
    H = ["| quantity | paper | reproduced | verdict |", "|---|---|---|---|"]
    for r in rows:
        if r.ref.kind in ("G", "T4", "DR"):
            H.append(f"| {_md_cell(r.ref.quantity)}"
                     f"{' [' + r.label + ']' if r.ref.kind == 'DR' else ''} | "
                     f"{_fmt(r.ref.paper)} | {_fmt(r.reproduced)} | {r.verdict} |")
    H.append(f"| claims of Sections VI-VII | {len(claims)} | {n_sup} supported, {n_not} not "
             f"supported, {n_ne} not evaluated | - |")
    headline = "\n".join(H) + "\n"
    return "\n".join(L).rstrip() + "\n", headline


# --------------------------------------------------------------------------------------
# command line
# --------------------------------------------------------------------------------------
def _load_context(tables, trajectories, gains) -> Context:
    import pandas as pd

    from replicate import io

    ctx = Context()
    for p in tables or []:
        p = Path(p)
        if not re.fullmatch(r"table[1-4]", p.stem) or p.suffix != ".csv":
            raise ValueError(f"--tables {p}: expected results/tables/tableN.csv (N = 1..4)")
        ctx.tables[p.stem] = pd.read_csv(p)
    for p in trajectories or []:
        p = Path(p)
        df, _ = io.read_trajectory(p)
        ctx.trajectories[f"{p.parent.name}/{p.stem}"] = df
    for p in gains or []:
        p = Path(p)
        ctx.gains[f"{p.parent.name}/{p.stem}"] = io.read_gains(p)
    return ctx


def _register_texts(paths) -> tuple[list[str], bool]:
    texts, merged = [], False
    for p in paths or []:
        p = Path(p)
        if p.is_dir():
            for f in sorted(p.glob("*.md")):
                texts.append(f.read_text(encoding="utf-8"))
        elif p.is_file():
            texts.append(p.read_text(encoding="utf-8"))
            merged = merged or p.name == "assumptions.md"
    return texts, merged


def cli(argv: list[str]) -> int:
    """``python -m replicate compare --params JSON --tables ... --trajectories ... --out MD``.

    Writes the comparison report and its headline (atomically).
    """
    from replicate import io

    ap = argparse.ArgumentParser(prog="replicate compare", description=cli.__doc__)
    ap.add_argument("--params", required=True,
                    help="JSON of config['compare'] (reference_dir, rel_tol)")
    ap.add_argument("--reference-dir", help="overrides params reference_dir")
    ap.add_argument("--reference", nargs="*", default=[],
                    help="reference tables (their folder overrides params reference_dir)")
    ap.add_argument("--tables", nargs="*", default=[])
    ap.add_argument("--trajectories", nargs="*", default=[])
    ap.add_argument("--gains", nargs="*", default=[])
    ap.add_argument("--errata", required=True)
    ap.add_argument("--assumptions", nargs="*", default=[],
                    help="docs/assumptions.md and/or docs/assumptions.d (files or folders)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--headline", required=True)
    args = ap.parse_args(argv)
    params = json.loads(args.params)
    if not isinstance(params, dict):
        raise ValueError(f"--params {args.params!r}: expected a JSON object")
    rel_tol = params.get("rel_tol")
    if not isinstance(rel_tol, int | float) or not (0 < rel_tol < 1):
        raise ValueError(f"compare.rel_tol = {rel_tol!r}: must be a number in (0, 1)")
    if args.reference:
        from replicate.tables import reference_folder

        refdir = reference_folder(args.reference)
    else:
        refdir = Path(args.reference_dir or params.get("reference_dir", "data/reference"))
    if not refdir.is_dir():
        raise ValueError(f"compare.reference_dir = {str(refdir)!r}: not a folder")

    refs = reference_numbers(refdir)
    claims = load_reference("claims.csv", refdir)
    explanations = load_reference("explanations.csv", refdir)
    errata = load_errata(args.errata)
    ctx = _load_context(args.tables, args.trajectories, args.gains)
    texts, merged = _register_texts(args.assumptions)
    register = register_entries(texts)
    known = {r.id for r in refs}
    for key in explanations["ref_id"]:
        if not (key in known or (key.endswith("*") and any(k.startswith(key[:-1])
                                                           for k in known))):
            raise ValueError(f"{refdir / 'explanations.csv'}: ref_id {key!r} matches no "
                             f"reference number")
    rows = compare_numbers(refs, ctx, float(rel_tol))
    results = evaluate_claims(claims, ctx)
    sources = {"tables": " ".join(args.tables), "trajectories": " ".join(args.trajectories),
               "gains": " ".join(args.gains)}
    report, headline = build_report(rows, results, errata, explanations, register, merged,
                                    float(rel_tol), sources)
    with io.atomic_write(args.out) as tmp:
        tmp.write_text(report, encoding="utf-8")
    with io.atomic_write(args.headline) as tmp:
        tmp.write_text(headline, encoding="utf-8")
    n = {v: sum(r.verdict == v for r in rows) for v in ("match", "differs", "not available")}
    print(f"compare: {len(rows)} rows ({n}); {len(results)} claims; wrote {args.out}")
    return 0
