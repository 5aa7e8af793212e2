"""Sensors and actuators of the batched simulator (replicate.simulation.hardware)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from replicate.config import load_config, merge
from replicate.simulation.hardware import Hardware, actuator_limit, output_torque, quantize
from tests.conftest import ROOT

ROB = load_config(ROOT)["robustness"]
COUNT = 2 * math.pi / 4000


@settings(max_examples=200, deadline=None)
@given(st.floats(min_value=-20.0, max_value=20.0, allow_nan=False))
def test_quantization_moves_a_position_by_at_most_half_a_count(q):
    qm = quantize(np.array([[q, -q, 0.5 * q]]), COUNT)
    assert np.abs(qm - [[q, -q, 0.5 * q]]).max() <= COUNT / 2 * (1 + 1e-12)
    assert np.abs(qm / COUNT - np.round(qm / COUNT)).max() < 1e-9  # whole counts


def test_the_configured_io_follows_the_paper_and_the_assumptions():
    hw = Hardware.from_config(ROB)
    assert hw.limit == pytest.approx(10.0 / 4.4) and hw.saturate
    assert hw.dac_step == pytest.approx(20.0 / 2**13 / 4.4)  # one 13-bit code of +-10 V
    assert hw.count == pytest.approx(COUNT) and hw.delay == 1
    assert hw.estimator == "filtered" and hw.noise_std == 0.0
    off = merge(ROB, {k: {"enabled": False} for k in ("actuator", "dac", "encoder", "delay")})
    assert Hardware.from_config(merge(off, {"velocity": {"estimator": "exact"}})).is_ideal
    assert actuator_limit(ROB["actuator"]) == pytest.approx(2.2727, abs=1e-4)


def test_output_torque_saturates_then_rounds_to_a_dac_code():
    step = 0.01
    out = output_torque(np.array([[3.0, -2.5, 0.01234], [-0.006, 0.0, 1.999]]), 2.0, step)
    np.testing.assert_allclose(out, [[2.0, -2.0, 0.01], [-0.01, 0.0, 2.0]])
    np.testing.assert_array_equal(output_torque(np.array([[3.0, 1.0, 0.0]]), None, None),
                                  [[3.0, 1.0, 0.0]])


def test_velocity_estimates_of_a_ramp():
    """A joint at 1 rad/s: the difference gives 1 rad/s from the second sample (0 at the
    first); the filter approaches it with the factor (1 - beta)^k of its cut-off."""
    Ts, fc = 0.005, 20.0
    beta = 1 - math.exp(-2 * math.pi * fc * Ts)
    for est in ("difference", "filtered"):
        io = Hardware(limit=2.0, estimator=est, cutoff_hz=fc).start(1, Ts)
        v = [io.measure(np.array([[k * Ts, 0.0, 0.0]]), None)[1][0, 0] for k in range(40)]
        assert v[0] == 0.0
        if est == "difference":
            np.testing.assert_allclose(v[1:], 1.0, rtol=1e-9)
        else:
            k = np.arange(1, 40)
            np.testing.assert_allclose(v[1:], 1 - (1 - beta) ** k, rtol=1e-9)


def test_noise_is_reproducible_per_plant_and_has_its_standard_deviation():
    hw = Hardware(limit=2.0, noise_std=1e-3)
    a = hw.start(2, 0.005, noise_seeds=[1, 2], n_samples=4000)
    b = hw.start(1, 0.005, noise_seeds=[2], n_samples=4000)
    np.testing.assert_array_equal(a.noise[:, 1], b.noise[:, 0])  # plant 2's own stream
    assert a.noise.std() == pytest.approx(1e-3, rel=0.05)
    with pytest.raises(ValueError, match="noise seed"):
        hw.start(2, 0.005)


def test_delay_queue_returns_each_command_after_its_delay():
    io = Hardware(limit=10.0, delay=2).start(1, 0.005)
    outs = [io.apply(np.array([[float(k), 0.0, 0.0]]))[0, 0] for k in range(1, 6)]
    assert outs == [0.0, 0.0, 1.0, 2.0, 3.0]
