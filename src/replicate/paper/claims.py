"""The paper's qualitative claims, each tested by a metric with a verdict rule.

``data/reference/claims.csv`` holds every claim of Sections VI-VII with its quote, the
metric that tests it (:data:`METRICS`), the runs it is evaluated on, the metric's
parameters and the verdict rule (:func:`verdict`). :func:`evaluate_claims` applies them to
the reproduced runs in a :class:`Context`.

A claim metric is ``f(run, params) -> (value, note)`` where ``run`` is a trajectory
DataFrame or, for inputs written ``gains:<controller>/<phase>``, the ``(matrices,
metadata)`` of a gains file.

Examples
--------
>>> verdict([3.0, 1.0, 2.0], {"kind": "greater_first"})
True
>>> sorted(METRICS)[:3]
['brake_oscillation_time', 'energy', 'final_error']
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from replicate.core.errors import ConfigError
from replicate.paper.metrics import (
    brake_window,
    controlled_mask,
    energy,
    fault_time,
    hysteresis_crossings,
    joint_columns,
    settling_time,
    subsiding_time,
    total_variation,
    window,
)
from replicate.paper.reference import load_reference, split_ids

__all__ = ["METRICS", "VERDICT_KINDS", "SETTLING_TARGETS", "Context", "ClaimResult", "verdict",
           "load_claims", "merge_params", "evaluate_claims"]


def _joints(params, default=(1, 2, 3)) -> list[int]:
    js = params.get("joints", list(default))
    if not js or any(j not in (1, 2, 3) for j in js):
        raise ValueError(f"claim params joints = {js!r}: 1-based joints in 1..3")
    return [j - 1 for j in js]


SETTLING_TARGETS = ("qd", "qf")
"""Targets of the ``settling_time`` claim metric: the reference ``qd`` (tracking error) or the
final set point ``qf`` (which the reference itself reaches only at its end, A-CMP-3)."""


def _m_settling_time(df, p):
    """Settling of ``max_j |e_j|`` into ``band_deg`` after ``t0`` (A-CMP-3).

    ``target = "qd"``: ``e = q - q^d`` on the joints controlled in each phase (the
    disturbance rejection of VI-A: a perfect tracker scores 0, whatever the reference);
    ``target = "qf"``: ``e = q - qf_deg``, bounded below by the time the reference itself
    needs to enter the band.
    """
    t = df["t"].to_numpy(dtype=float)
    js = _joints(p)
    q = np.degrees(joint_columns(df, "q"))
    target = p.get("target", "qd")
    if target not in SETTLING_TARGETS:
        raise ConfigError("settling_time.target", target, f"one of {SETTLING_TARGETS}")
    if target == "qf":
        if "qf_deg" not in p:
            raise ValueError("settling_time: params need qf_deg for target 'qf'")
        e = (q - np.asarray(p["qf_deg"], dtype=float))[:, js]
        what = "|q - qf|"
    else:
        e = np.where(controlled_mask(df), q - np.degrees(joint_columns(df, "qd")), 0.0)[:, js]
        what = "tracking error |q - qd|"
    val = settling_time(t, e, float(p["t0"]), float(p["band_deg"]))
    return val, f"{what} within {p['band_deg']} deg, from t0 = {p['t0']} s"


def _m_torque_tv(df, p):
    m = window(df, p.get("t0"), p.get("t1"))
    return total_variation(joint_columns(df, "tau")[m][:, _joints(p)]), "N m"


def _m_final_error(df, p):
    q = np.degrees(joint_columns(df, "q")[-1])
    e = np.abs(q - np.asarray(p["qf_deg"], dtype=float))[_joints(p)]
    if not np.all(np.isfinite(e)):
        return math.inf, "non-finite final position"
    return float(e.max()), f"deg at t = {float(df['t'].iloc[-1]):g} s"


def _m_brake_oscillation(df, p):
    w = brake_window(df)
    if w is None:
        raise ValueError("brake_oscillation_time: the trajectory has no 'brake' phase")
    t = df["t"].to_numpy(dtype=float)
    v = np.degrees(joint_columns(df, "dq"))
    s, censored = subsiding_time(t, v, w[0], w[1], float(p["rel_band"]),
                                 float(p["floor_deg_s"]), float(p.get("quiet_s", 0.0)))
    note = f"brake phase {w[0]:.3f}-{w[1]:.3f} s"
    if censored:
        note += "; still oscillating when the brakes release (lower bound)"
    return s, note


def _m_oscillation_count(df, p):
    j = int(p["joint"]) - 1
    m = window(df, p.get("t0"), p.get("t1"))
    e = np.degrees(df[f"q{j + 1}"].to_numpy(float) - df[f"qd{j + 1}"].to_numpy(float))[m]
    n = hysteresis_crossings(e, float(p["hysteresis_deg"]))
    return float(n), (f"half-cycles of e{j + 1} = q{j + 1} - qd{j + 1} beyond "
                      f"+-{p['hysteresis_deg']} deg; peak-to-peak {np.ptp(e):.3g} deg")


def _m_rms_tracking(df, p):
    m = window(df, p.get("t0"), p.get("t1"))
    mask = controlled_mask(df)[m]
    e = np.degrees(joint_columns(df, "q") - joint_columns(df, "qd"))[m]
    if not mask.any():
        raise ValueError("rms_tracking_error: no controlled joint in the window")
    return float(np.sqrt(np.mean(e[mask] ** 2))), "deg, controlled joints of each phase"


def _m_max_abs_torque(df, p):
    m = window(df, p.get("t0"), p.get("t1"))
    return float(np.abs(joint_columns(df, "tau")[m][:, _joints(p)]).max()), "N m"


def _zoh(df, times) -> np.ndarray:
    t = df["t"].to_numpy(dtype=float)
    k = np.clip(np.searchsorted(t, np.asarray(times) + 1e-9, side="right") - 1, 0, t.size - 1)
    return joint_columns(df, "tau")[k]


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
    before = np.abs(joint_columns(df, "tau")[window(df, 0.0, tf - 1e-6)]).max()
    after = np.abs(joint_columns(df, "tau")[window(df, w[1], w[1] + float(p["window_s"]))])
    after = after.max()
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
    # absent: left (A-CMP-1); evaluate_claims sets compare.energy_method unless the claim does
    method = p.get("method", "left")
    rule = "left Riemann, ZOH" if method == "left" else method
    return energy(t, joint_columns(df, "tau"), method), f"N m s ({rule})"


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
    if kind not in VERDICT_KINDS:
        raise ValueError(f"verdict kind {kind!r}: expected one of {VERDICT_KINDS}")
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


@dataclass
class Context:
    """Everything reproduced: tables (by name), trajectories and gains (by 'a/b' key)."""

    tables: dict = field(default_factory=dict)
    trajectories: dict = field(default_factory=dict)
    gains: dict = field(default_factory=dict)
    outcomes: dict = field(default_factory=dict)
    """'a/b' -> the run's task outcome record (A-LOCK-5), from its trajectory's metadata."""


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


def merge_params(params: dict, override: Mapping | None) -> dict:
    """A claim's params with ``override`` merged in (nested mappings merged key by key).

    >>> merge_params({"t0": 2.0, "verdict": {"kind": "all_above", "value": 2.0}},
    ...              {"verdict": {"value": 4.0}})
    {'t0': 2.0, 'verdict': {'kind': 'all_above', 'value': 4.0}}
    """
    out = dict(params)
    for key, val in (override or {}).items():
        out[key] = merge_params(out[key], val) if isinstance(val, Mapping) and isinstance(
            out.get(key), Mapping) else val
    return out


def evaluate_claims(claims, ctx: Context, overrides: Mapping | None = None,
                    energy_method: str = "left") -> list[ClaimResult]:
    """Evaluate every row of ``claims.csv`` on the trajectories/gains of ``ctx``.

    ``overrides`` (config ``compare.claim_params``) maps claim ids to parameter overrides;
    ``energy_method`` (config ``compare.energy_method``) is the energy metric's integration
    rule unless a claim sets its own.
    """
    overrides = dict(overrides or {})
    unknown = sorted(set(overrides) - set(claims["id"]))
    if unknown:
        raise ValueError(f"compare.claim_params: unknown claims {unknown}; claims.csv has "
                         f"{sorted(claims['id'])}")
    out = []
    for _, c in claims.iterrows():
        params = merge_params(c["params"], overrides.get(c["id"]))
        if c["metric"] == "energy":
            params.setdefault("method", energy_method)
        _check_verdict_spec(params["verdict"], f"claim {c['id']}")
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
                               split_ids(c["assumptions"]), values, v, problem))
    return out


def load_claims(reference_dir):
    """Load ``claims.csv`` and check that every metric and verdict rule exists."""
    df = load_reference("claims.csv", reference_dir)
    path = Path(reference_dir) / "claims.csv"
    for _, row in df.iterrows():
        where = f"{path}: claim {row['id']!r}"
        if row["metric"] not in METRICS:
            raise ValueError(f"{where}: metric {row['metric']!r} is not implemented; expected "
                             f"one of {sorted(METRICS)}")
        if not isinstance(row["params"], dict) or "verdict" not in row["params"]:
            raise ValueError(f"{where}: params must be a JSON object with a 'verdict' entry")
        _check_verdict_spec(row["params"]["verdict"], where)
        if not [s for s in row["inputs"].split(";") if s.strip()]:
            raise ValueError(f"{where}: no inputs")
    return df
