"""Metrics of signals and trajectories, each documented and tested on synthetic signals.

Signal metrics: :func:`energy` (Table IV), :func:`total_variation`, :func:`settling_time`,
:func:`subsiding_time`, :func:`hysteresis_crossings` and :func:`disturbance_ratio`.
Trajectory helpers (a trajectory is a DataFrame with the columns of
:data:`replicate.core.io.TRAJECTORY_COLUMNS`): :func:`phase_switches`, :func:`fault_time`,
:func:`brake_window`, :func:`events`, :func:`controlled_mask`, :func:`window`. The figures,
the tables, the claims and the workflow's disturbance table all use these, so each quantity
has one implementation.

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

import math

import numpy as np

from replicate.core.vocabulary import BRAKE_PHASE, CONTROLLED_JOINTS, OPERATION_POINTS, PHASES

__all__ = [
    "energy",
    "total_variation",
    "settling_time",
    "subsiding_time",
    "hysteresis_crossings",
    "disturbance_ratio",
    "joint_columns",
    "phase_switches",
    "fault_time",
    "brake_window",
    "events",
    "controlled_mask",
    "window",
]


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


def joint_columns(df, prefix: str) -> np.ndarray:
    """The (n, 3) array of the columns ``<prefix>1..3`` (``q``, ``dq``, ``tau``, ...)."""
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
    first sample with a mode outside the AAA set (above 8) is used.
    """
    for t, a, _ in phase_switches(df):
        if a == PHASES[0]:
            return t
    if "mode" in df:
        mode = df["mode"].to_numpy(dtype=float)
        k = np.nonzero(mode > OPERATION_POINTS)[0]
        if k.size:
            return float(df["t"].iloc[int(k[0])])
    return None


def brake_window(df) -> tuple[float, float] | None:
    """``(t_on, t_off)`` of the brake phase (``t_off``: first sample after it), else None."""
    ph = df["phase"].astype(str).to_numpy()
    t = df["t"].to_numpy(dtype=float)
    k = np.nonzero(ph == BRAKE_PHASE)[0]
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


def window(df, t0=None, t1=None) -> np.ndarray:
    t = df["t"].to_numpy(dtype=float)
    m = np.ones(t.size, dtype=bool)
    if t0 is not None:
        m &= t >= float(t0) - 1e-9
    if t1 is not None:
        m &= t <= float(t1) + 1e-9
    if not m.any():
        raise ValueError(f"no trajectory sample in the window [{t0}, {t1}] s")
    return m


def events(df) -> list[tuple[float, str]]:
    """``[(t, label), ...]``: the disturbance start, every phase switch, else the fault.

    The disturbance starts at the first sample with a non-zero ``taud``; each change of
    the ``phase`` column is labelled with the new phase. A run whose ``phase`` never
    changes but that has a Markov ``mode`` column gets the :func:`fault_time` (first mode
    outside AAA) labelled ``fault``.

    >>> import pandas as pd
    >>> df = pd.DataFrame({"t": [0.0, 1.0, 2.0], "phase": ["AAA", "AAA", "APA_u"],
    ...     "taud1": [0.0, 0.1, 0.0], "taud2": [0.0] * 3, "taud3": [0.0] * 3})
    >>> events(df)
    [(1.0, 'disturbance'), (2.0, 'APA_u')]
    """
    t = df["t"].to_numpy(dtype=float)
    out = []
    k = np.flatnonzero(np.abs(joint_columns(df, "taud")).max(axis=1) > 0)
    if k.size:
        out.append((float(t[k[0]]), "disturbance"))
    switches = phase_switches(df)
    out += [(ts, new) for ts, _, new in switches]
    if not switches:
        tf = fault_time(df)
        if tf is not None:
            out.append((tf, "fault"))
    return sorted(out)


def disturbance_ratio(df, start_s: float, taud=None) -> dict:
    """Peak ``|tau_d|`` after the disturbance start over ``|tau|`` at the start sample.

    Per joint ``j``: ``max_{t >= t_s} |taud_j(t)| / |tau_j(t_s)|`` with ``t_s`` the first
    sample at or after ``start_s``; joints the disturbance does not act on (zero peak)
    give NaN. ``ratio`` is the largest per-joint ratio; ``ratio_of_maxima`` is
    ``max_j peak_j / max_j |tau_j(t_s)|`` over the acting joints (A-CMP-2).

    Parameters
    ----------
    df : DataFrame
        A trajectory.
    start_s : float
        Disturbance start in s.
    taud : array_like (n, 3), optional
        Disturbance samples at the trajectory's times to use instead of its ``taud``
        columns (for the other reading of the time base, A-EXP-1).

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
    samples = joint_columns(df, "taud") if taud is None else np.asarray(taud, dtype=float)
    if samples.shape != (t.size, 3):
        raise ValueError(f"taud has shape {samples.shape}; expected ({t.size}, 3)")
    peak = np.abs(samples[k0:]).max(axis=0)
    tau0 = np.abs(joint_columns(df, "tau")[k0])
    acts = peak > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        per = np.where(acts, peak / tau0, np.nan)
    ratio = float(np.nanmax(per)) if acts.any() else math.nan
    rom = float(peak[acts].max() / tau0[acts].max()) if acts.any() and tau0[acts].max() > 0 \
        else math.nan
    return {"start_sample_s": float(t[k0]), "peak_Nm": peak.tolist(),
            "torque_at_start_Nm": tau0.tolist(), "per_joint": per.tolist(), "ratio": ratio,
            "ratio_of_maxima": rom}


def pinned_numbers(df, qf_deg, settle_band_deg: float = 1.0) -> dict:
    """The key numbers of one run that ``tests/data/pinned_runs.csv`` pins and the
    cross-kernel check compares: ``final_error_deg`` (max_j |q_j(t_end) - qf_j|),
    ``peak_torque_Nm`` (max |tau|), ``energy_Nms`` (Table IV's sum_j int |tau_j| dt) and
    ``settling_time_s`` (from when max_j |q_j - qf_j| stays within ``settle_band_deg``).

    >>> import pandas as pd
    >>> t = np.linspace(0.0, 1.0, 11)
    >>> cols = {f"q{j}": np.radians(np.full(11, 10.0)) for j in (1, 2, 3)}
    >>> cols.update({f"tau{j}": np.zeros(11) for j in (1, 2, 3)})
    >>> got = pinned_numbers(pd.DataFrame({"t": t, **cols}), [10.0, 10.0, 10.0])
    >>> [round(got[k], 9) for k in sorted(got)]
    [0.0, 0.0, 0.0, 0.0]
    """
    t = df["t"].to_numpy(dtype=float)
    err = np.degrees(joint_columns(df, "q")) - np.asarray(qf_deg, dtype=float)
    tau = joint_columns(df, "tau")
    return {"final_error_deg": float(np.abs(err[-1]).max()),
            "peak_torque_Nm": float(np.abs(tau).max()),
            "energy_Nms": energy(t, tau),
            "settling_time_s": settling_time(t, err, 0.0, settle_band_deg)}
