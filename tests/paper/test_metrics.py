"""Tests of replicate.paper.metrics on synthetic signals with analytic answers.

:func:`synthetic_run` (a run shaped like the experiments' trajectories) is also used by
``tests/paper/test_claims.py`` and ``tests/paper/test_report.py``.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from replicate.paper.metrics import (
    brake_window,
    controlled_mask,
    disturbance_ratio,
    energy,
    events,
    fault_time,
    hysteresis_crossings,
    joint_columns,
    phase_switches,
    settling_time,
    subsiding_time,
    total_variation,
    window,
)


# --------------------------------------------------------------------------------------
# synthetic runs shaped like the experiments' trajectories
# --------------------------------------------------------------------------------------
def quintic(t, T):
    s = np.clip(t / T, 0.0, 1.0)
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def synthetic_run(t_end=10.0, Ts=0.01, qf_deg=(20.0, 20.0, 20.0), T=4.0, phases=(("AAA", 0.0),),
                  lag_deg=0.0, final_offset_deg=0.0, osc_deg=0.0, osc_window=(0.0, 0.0),
                  tau_level=0.2, tau_osc=0.0, dist=None, mode=None, brake_osc=0.0):
    """A plausible run: quintic reference, a position = reference - lag + offset, torques.

    ``dist = (start, amplitudes)`` adds ``taud_j = a_j exp(-2 t) sin(4 pi t)`` from ``start``
    on (the absolute reading of the time base); the torque is ``tau_level`` (plus
    ``tau_osc sin(10 pi t)``) and zero in the brake phase.
    """
    t = np.arange(0.0, t_end + Ts / 2, Ts)
    n = t.size
    qd = np.radians(np.asarray(qf_deg))[None, :] * quintic(t, T)[:, None]
    q = qd.copy()
    q -= np.radians(lag_deg) * np.exp(-t)[:, None]
    q += np.radians(final_offset_deg) * quintic(t, t_end)[:, None]
    a, b = osc_window
    win = (t >= a) & (t <= b)
    q[win, 2] += np.radians(osc_deg) * np.sin(2 * np.pi * 3 * (t[win] - a))
    ph = np.empty(n, dtype=object)
    for name, start in phases:
        ph[t >= start - 1e-9] = name
    dq = np.gradient(q, t, axis=0)
    if brake_osc:
        kb = np.nonzero(ph == "brake")[0]
        if kb.size:
            tb = t[kb] - t[kb[0]]
            dq[kb, 0] = np.radians(brake_osc) * np.exp(-1.5 * tb) * np.cos(20 * tb)
    tau = tau_level * np.ones((n, 3)) + tau_osc * np.sin(2 * np.pi * 5 * t)[:, None]
    tau[ph == "brake"] = 0.0
    taud = np.zeros((n, 3))
    if dist is not None:
        start, amp = dist
        on = t >= start - 1e-9
        taud[on] = np.asarray(amp)[None, :] * np.exp(-2 * t[on])[:, None] * np.sin(
            4 * np.pi * t[on])[:, None]
    cols = {"t": t}
    for key, arr in (("q", q), ("dq", dq), ("qd", qd), ("dqd", np.gradient(qd, t, axis=0)),
                     ("tau", tau), ("taud", taud)):
        for j in range(3):
            cols[f"{key}{j + 1}"] = arr[:, j]
    df = pd.DataFrame(cols)
    df["phase"] = pd.Series(list(ph), dtype="string")
    if mode is not None:
        df["mode"] = mode(t, ph)
    return df


def peak_of_decaying_sine(t0: float, shift: float = 0.0, t1: float = 60.0) -> float:
    """``max_{t >= t0} exp(-2 (t - shift)) |sin(4 pi (t - shift))|`` on a fine grid (oracle)."""
    t = np.linspace(t0, t1, 2_000_001)
    return float(np.max(np.exp(-2 * (t - shift)) * np.abs(np.sin(4 * np.pi * (t - shift)))))


# --------------------------------------------------------------------------------------
# signal metrics
# --------------------------------------------------------------------------------------
def test_energy_constant_torque_is_analytic():
    t = np.arange(0.0, 2.5 + 1e-12, 0.005)
    tau = np.column_stack([np.full(t.size, 0.3), np.full(t.size, -0.2), np.full(t.size, 0.1)])
    expected = (0.3 + 0.2 + 0.1) * 2.5
    assert energy(t, tau) == pytest.approx(expected, rel=1e-12)
    assert energy(t, tau, method="trapezoid") == pytest.approx(expected, rel=1e-12)


def test_energy_left_riemann_is_exact_for_zoh_torque():
    # torque held constant on each sample interval: sum |tau_k| Ts exactly
    t = np.arange(0, 11) * 0.1
    tau = np.array([1, -2, 3, -4, 5, -6, 7, -8, 9, -10, 99], dtype=float)
    assert energy(t, tau) == pytest.approx(0.1 * sum(range(1, 11)), rel=1e-12)
    with pytest.raises(ValueError, match="method"):
        energy(t, tau, method="simpson")
    with pytest.raises(ValueError, match="increasing"):
        energy(t[::-1], tau)
    with pytest.raises(ValueError, match="n >= 2"):
        energy(t, tau[:-1])


def test_total_variation_of_a_sine():
    t = np.linspace(0, 3, 30001)  # three full cycles of amplitude 2
    assert total_variation(2 * np.sin(2 * np.pi * t)) == pytest.approx(3 * 4 * 2, rel=1e-4)
    assert total_variation(np.linspace(0, 5, 11)) == pytest.approx(5.0)
    # columns add up
    two = np.column_stack([np.linspace(0, 5, 11), np.linspace(0, -2, 11)])
    assert total_variation(two) == pytest.approx(7.0)


def test_settling_time_of_exponential_decay():
    t = np.arange(0, 10, 0.001)
    err = np.where(t < 2.0, 0.0, 5.0 * np.exp(-(t - 2.0)))
    ts = settling_time(t, err, t0=2.0, band=0.5)
    assert ts == pytest.approx(math.log(10.0), abs=2e-3)
    assert settling_time(t, np.zeros_like(t), 2.0, 0.5) == 0.0
    assert math.isinf(settling_time(t, np.ones_like(t), 2.0, 0.5))
    # several columns: the worst joint counts
    two = np.column_stack([err, 2 * err])
    assert settling_time(t, two, 2.0, 0.5) == pytest.approx(math.log(20.0), abs=2e-3)
    with pytest.raises(ValueError, match="no sample"):
        settling_time(t, err, t0=20.0, band=0.5)


def test_subsiding_time_of_a_damped_oscillation():
    t = np.arange(0, 3, 0.0005)
    zeta_w, w = 1.6, 20.0
    v = np.exp(-zeta_w * t) * np.cos(w * t)
    s, censored = subsiding_time(t, v, 0.0, 3.0, rel_band=0.1, floor=0.0)
    assert not censored
    # the envelope reaches 10 % at ln(10)/1.6 = 1.44 s; the last peak above it is within
    # half a period (pi/20 s) before that
    assert math.log(10) / zeta_w - math.pi / w <= s <= math.log(10) / zeta_w + 1e-3
    s2, censored2 = subsiding_time(t, v, 0.0, 1.0, rel_band=0.1, floor=0.0, quiet=0.2)
    assert censored2 and s2 == pytest.approx(1.0)
    assert subsiding_time(t, 1e-3 * v, 0.0, 3.0, 0.1, floor=0.01) == (0.0, False)


def test_hysteresis_crossings_counts_half_cycles_not_noise():
    t = np.linspace(0, 1.5, 1501)
    osc = np.sin(2 * np.pi * 2 * t)  # 3 cycles -> 5 sign changes
    assert hysteresis_crossings(osc, 0.1) == 5
    rng = np.random.default_rng(0)
    assert hysteresis_crossings(0.05 * rng.standard_normal(1000), 0.2) == 0


# --------------------------------------------------------------------------------------
# the disturbance ratio (the one implementation)
# --------------------------------------------------------------------------------------
def _ramped_torque_run():
    """A run whose torque varies in time and across joints: tau_j = (0.5 + 0.1 t) c_j."""
    df = synthetic_run(t_end=6.0, dist=(2.0, (3.0, -2.0, 0.0)), tau_level=0.5)
    t = df["t"].to_numpy()
    for j, c in enumerate((1.0, 2.0, 3.0), start=1):
        df[f"tau{j}"] = (0.5 + 0.1 * t) * c
    return df


def test_disturbance_ratio_from_trajectory():
    df = _ramped_torque_run()
    peak1 = 3 * peak_of_decaying_sine(2.0)
    r = disturbance_ratio(df, 2.0)
    tau0 = 0.5 + 0.1 * 2.0  # torque of joint 1 at the start sample
    assert r["start_sample_s"] == pytest.approx(2.0)
    assert r["torque_at_start_Nm"] == pytest.approx([tau0, 2 * tau0, 3 * tau0])
    assert r["peak_Nm"][:2] == pytest.approx([peak1, 2 / 3 * peak1], rel=1e-3)
    assert r["peak_Nm"][2] == 0.0
    assert r["per_joint"][0] == pytest.approx(peak1 / tau0, rel=1e-3)
    assert r["per_joint"][1] == pytest.approx(2 / 3 * peak1 / (2 * tau0), rel=1e-3)
    assert math.isnan(r["per_joint"][2])  # the disturbance does not act on joint 3
    assert r["ratio"] == pytest.approx(peak1 / tau0, rel=1e-3)
    # max peak over max torque of the joints it acts on (joint 3 excluded): 2 tau0
    assert r["ratio_of_maxima"] == pytest.approx(peak1 / (2 * tau0), rel=1e-3)


def test_disturbance_ratio_starts_at_the_first_sample_at_or_after_the_start():
    df = _ramped_torque_run()
    r = disturbance_ratio(df, 2.004)  # between the samples 2.00 and 2.01
    assert r["start_sample_s"] == pytest.approx(2.01)
    assert r["torque_at_start_Nm"][0] == pytest.approx(0.5 + 0.1 * 2.01)
    with pytest.raises(ValueError, match="after the last sample"):
        disturbance_ratio(df, 7.0)


def test_disturbance_ratio_taud_override_is_another_time_base():
    """The shifted reading exp(-2 (t - t_s)) sin(4 pi (t - t_s)) sampled at the trajectory
    times: its own (larger) peak over the same torque at the start."""
    df = _ramped_torque_run()
    t = df["t"].to_numpy()
    s = np.clip(t - 2.0, 0.0, None)
    amp = np.array([3.0, -2.0, 0.0])
    shifted = np.where((t >= 2.0 - 1e-9)[:, None],
                       amp[None, :] * (np.exp(-2 * s) * np.sin(4 * np.pi * s))[:, None], 0.0)
    base = disturbance_ratio(df, 2.0)
    r = disturbance_ratio(df, 2.0, taud=shifted)
    peak1 = 3 * peak_of_decaying_sine(2.0, shift=2.0)
    assert peak1 > 10 * base["peak_Nm"][0]  # exp(4) ~ 55 times the absolute reading
    assert r["torque_at_start_Nm"] == base["torque_at_start_Nm"]
    assert r["start_sample_s"] == base["start_sample_s"]
    assert r["peak_Nm"][:2] == pytest.approx([peak1, 2 / 3 * peak1], rel=1e-3)
    assert r["ratio"] == pytest.approx(peak1 / 0.7, rel=1e-3)
    assert r["ratio_of_maxima"] == pytest.approx(peak1 / 1.4, rel=1e-3)
    assert math.isnan(r["per_joint"][2])
    with pytest.raises(ValueError, match="shape"):
        disturbance_ratio(df, 2.0, taud=shifted[:-1])


def test_disturbance_ratio_without_disturbance_is_nan():
    r = disturbance_ratio(synthetic_run(t_end=3.0), 1.0)
    assert math.isnan(r["ratio"]) and math.isnan(r["ratio_of_maxima"])
    assert all(math.isnan(x) for x in r["per_joint"])


# --------------------------------------------------------------------------------------
# trajectory helpers and events (the figures' event lines)
# --------------------------------------------------------------------------------------
def test_phase_switches_fault_time_and_brake_window():
    df = synthetic_run(phases=(("AAA", 0.0), ("brake", 2.5), ("APA_u", 3.5), ("APA_l", 5.0)))
    assert phase_switches(df) == [(pytest.approx(2.5), "AAA", "brake"),
                                  (pytest.approx(3.5), "brake", "APA_u"),
                                  (pytest.approx(5.0), "APA_u", "APA_l")]
    assert fault_time(df) == pytest.approx(2.5)
    assert brake_window(df) == pytest.approx((2.5, 3.5))
    plain = synthetic_run(t_end=2.0)
    assert phase_switches(plain) == [] and fault_time(plain) is None
    assert brake_window(plain) is None


def test_controlled_mask_follows_the_phase():
    df = synthetic_run(t_end=3.0, phases=(("AAA", 0.0), ("APA_u", 1.0), ("APA_l", 2.0)))
    m = controlled_mask(df)
    t = df["t"].to_numpy()
    assert m[t < 1.0 - 1e-9].all()
    # APA_u: joint 1 is passive (q_c = [q2, q3]); APA_l: joint 2 locked (q_c = [q1, q3])
    assert (m[(t >= 1.0 - 1e-9) & (t < 2.0 - 1e-9)] == [False, True, True]).all()
    assert (m[t >= 2.0 - 1e-9] == [True, False, True]).all()
    df.loc[0, "phase"] = "nonsense"
    with pytest.raises(ValueError, match="nonsense"):
        controlled_mask(df)


def test_joint_columns_are_the_three_joints_in_order():
    df = synthetic_run(t_end=1.0, dist=(0.5, (1.0, 2.0, 3.0)))
    tau = joint_columns(df, "taud")
    assert tau.shape == (df.shape[0], 3)
    k = int(np.argmax(np.abs(tau[:, 0])))
    assert tau[k] == pytest.approx(tau[k, 0] * np.array([1.0, 2.0, 3.0]))


def test_window_selects_samples_inclusively():
    df = synthetic_run(t_end=1.0)
    m = window(df, 0.25, 0.5)
    assert m.sum() == 26  # 0.25, 0.26, ..., 0.50
    assert window(df).all()
    with pytest.raises(ValueError, match="no trajectory sample"):
        window(df, 2.0, 3.0)


def test_events_disturbance_start_and_phase_switches():
    df = synthetic_run(t_end=6.0, phases=(("AAA", 0.0), ("brake", 2.5), ("APA_u", 3.5)))
    t = df["t"].to_numpy()
    df["taud2"] = np.where(t >= 4.2 - 1e-9, -0.3, 0.0)  # starts after two switches
    ev = events(df)
    assert [label for _, label in ev] == ["brake", "APA_u", "disturbance"]
    assert [x for x, _ in ev] == pytest.approx([2.5, 3.5, 4.2])
    # no disturbance, no switch, no mode column: no event at all
    assert events(synthetic_run(t_end=2.0)) == []


def test_events_markov_fault_from_the_mode_column():
    # the phase column never leaves AAA; the Markov mode leaves the AAA set (1..8) at 3.0 s
    df = synthetic_run(t_end=5.0, Ts=0.02,
                       mode=lambda t, ph: np.where(t < 3.0 - 1e-9, 2.0, 10.0))
    df["taud1"] = np.where(df["t"] >= 1.0 - 1e-9, 0.1, 0.0)
    ev = events(df)
    assert [label for _, label in ev] == ["disturbance", "fault"]
    assert [x for x, _ in ev] == pytest.approx([1.0, 3.0])
    # once the phase column switches, the switches are the events (no extra "fault")
    sw = synthetic_run(t_end=5.0, Ts=0.02, phases=(("AAA", 0.0), ("APA_u", 4.0)),
                       mode=lambda t, ph: np.where(t < 3.0 - 1e-9, 2.0, 10.0))
    assert events(sw) == [(pytest.approx(4.0), "APA_u")]
    # a mode column that stays in AAA: no fault
    calm = synthetic_run(t_end=2.0, mode=lambda t, ph: np.full(t.size, 8.0))
    assert events(calm) == []
