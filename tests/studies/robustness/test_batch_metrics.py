"""Per-plant metrics of a batched run, on synthetic results with analytic values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from replicate.core.vocabulary import ROBUSTNESS_METRICS
from replicate.simulation.batch import BatchResult
from replicate.studies.robustness.metrics import check_metrics, plant_metrics

TS = 0.1


def _result(n: int = 11, N: int = 2) -> BatchResult:
    """Plant 0: at the set point 0 with a known error history; plant 1: diverged."""
    t = np.arange(n) * TS
    q = np.zeros((n, N, 3))
    q[:, 0, 0] = np.radians(np.where(t < 0.45, 3.0, 0.5))  # 3 deg, then within 1 deg
    tau = np.zeros((n, N, 3))
    tau[:, 0, 1] = 0.5
    tau[5:, 0, 2] = 2.0  # a step of 2 N m at t = 0.5 s
    sat, out = np.zeros((n, N), bool), np.zeros((n, N), bool)
    sat[[2, 3, n - 1], 0] = True  # the last sample acts on no interval
    out[4:7, 0] = True
    for a in (q, tau):
        a[6:, 1] = np.nan
    return BatchResult(
        t=t, ids=np.array([7, 8]), phases=("AAA",), Ts=TS, q=q, qd=np.zeros_like(q),
        tau=tau, taud=np.zeros((n, 3)), phase=np.zeros((n, N), np.int8), outside=out,
        saturated=sat, entered=np.zeros((N, 1)), diverged=np.array([False, True]),
        diverged_time=np.array([np.nan, 0.6]), diverged_joint=np.array([0, 2]),
        diverged_reason=["", "speed"], limit=1.0)


def test_metrics_of_a_synthetic_run():
    m = plant_metrics(_result(), np.zeros(3), band_deg=1.0)
    assert list(m.columns[:10]) == ["plant", *ROBUSTNESS_METRICS]
    r = m.iloc[0]
    assert r["plant"] == 7 and not r["diverged"]
    assert r["final_error_deg"] == pytest.approx(0.5)
    # RMS over 11 samples x 3 joints: 5 samples of 3 deg and 6 of 0.5 deg on one joint
    assert r["rms_error_deg"] == pytest.approx(math.sqrt((5 * 9 + 6 * 0.25) / 33))
    assert r["settling_time_s"] == pytest.approx(0.5)
    assert r["energy_Nms"] == pytest.approx(0.5 * 1.0 + 2.0 * 0.5)  # left Riemann sums
    assert r["max_torque_Nm"] == 2.0 and r["max_torque_rate_Nm_s"] == pytest.approx(20.0)
    assert r["saturated_s"] == pytest.approx(0.2) and r["outside_box_s"] == pytest.approx(0.3)


def test_a_diverged_plant_has_nan_metrics_and_its_time_and_joint():
    r = plant_metrics(_result(), np.zeros(3), band_deg=1.0).iloc[1]
    assert r["diverged"] and r["diverged_time_s"] == 0.6 and r["diverged_joint"] == 2
    assert r["diverged_reason"] == "speed"
    assert all(math.isnan(r[c]) for c in ROBUSTNESS_METRICS if c != "diverged")


def test_a_nan_metric_of_a_plant_that_did_not_diverge_is_an_error():
    m = plant_metrics(_result(), np.zeros(3), band_deg=1.0)
    m.loc[0, "energy_Nms"] = np.nan
    with pytest.raises(FloatingPointError, match="energy_Nms.*plant 7"):
        check_metrics(m)


def test_a_run_that_never_settles_has_an_infinite_settling_time():
    res = _result()
    res.q[-1, 0, 0] = np.radians(5.0)
    assert plant_metrics(res, np.zeros(3), band_deg=1.0).loc[0, "settling_time_s"] == math.inf
