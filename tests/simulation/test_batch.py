"""The batched simulator against the single-plant one, and its plant and I/O effects.

Oracles: ``replicate.simulation.simulate.Simulation.run`` (one plant, exact I/O) for the batch;
hand-computed steady states for the Coulomb friction; exact left Riemann sums for the
energy of a saturated torque.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
from scipy.optimize import brentq

from replicate.arm.model import nominal_parameters
from replicate.arm.partition import PARTITIONS
from replicate.arm.plant import PlantBatch, sample_plants
from replicate.config import merge
from replicate.controllers import game_theory as gt
from replicate.core.vocabulary import RUNS
from replicate.paper import experiments
from replicate.simulation.batch import Divergence, check_step, simulate_batch
from replicate.simulation.batch_controllers import batched
from replicate.simulation.hardware import Hardware
from replicate.simulation.simulate import Fault, Phase, Simulation
from replicate.studies.robustness.metrics import plant_metrics
from replicate.studies.robustness.runs import run_batch, run_laws
from tests.batch_gains import batch_gains, gains_of, short_config  # noqa: F401 (fixture)

ARM = nominal_parameters()
CFG = short_config()
NUMERIC = [c for c in ("t", "q1", "q2", "q3", "dq1", "dq2", "dq3", "qd1", "qd2", "qd3",
                       "dqd1", "dqd2", "dqd3", "tau1", "tau2", "tau3", "taud1", "taud2",
                       "taud3")]
IDEAL = Hardware.ideal(limit=10.0 / 4.4)


def _sim(run, files, cfg=CFG):
    e, c = run
    gains = gains_of(files, e, c)
    return experiments.build_simulation(e, cfg, experiments.controller_factory(c, gains, ARM),
                                        ARM), gains


def _same(single: pd.DataFrame, batch: pd.DataFrame, tol: float = 1e-12) -> None:
    assert len(single) == len(batch)
    diff = np.abs(single[NUMERIC].to_numpy() - batch[NUMERIC].to_numpy())
    assert diff.max() <= tol, (diff.max(), NUMERIC[int(np.argmax(diff.max(axis=0)))])
    assert (single["phase"].to_numpy() == batch["phase"].to_numpy()).all()


@pytest.mark.parametrize("run", RUNS, ids=[f"{e}/{c}" for e, c in RUNS])
def test_one_plant_equals_the_single_plant_simulator(batch_gains, run):  # noqa: F811
    """N = 1, nominal plant, exact I/O: every sample of every column within 1e-12, and the
    run passes through every phase of its scenario (so the events are exercised)."""
    sim, gains = _sim(run, batch_gains)
    single = sim.run().frame
    res = simulate_batch(sim, PlantBatch.from_arms([ARM]), IDEAL, Divergence.never(),
                         laws=run_laws(sim, gains), record="full")
    _same(single, res.frame(0))
    assert set(single["phase"]) == {ph.name for ph in sim.phases}
    assert not res.diverged[0]


PER_PLANT_RUNS = [("underactuated", "quasi_lpv"), ("fault_brakes", "game_theory"),
                  ("markov_fault", "markovian")]


@pytest.mark.parametrize("run", PER_PLANT_RUNS, ids=[f"{e}/{c}" for e, c in PER_PLANT_RUNS])
def test_each_plant_of_a_batch_equals_its_own_single_run(batch_gains, run):  # noqa: F811
    """Perturbed plants (parametric error and payload: what the single simulator can model)
    in one batch; each equals ``Simulation(plant=...)`` of that plant, its own phase
    switches and brake positions included."""
    small = {"distribution": "uniform", "spread": 0.05}
    rob = merge(CFG["robustness"], {"coulomb": {"enabled": False}, "parametric": {
        k: small for k in ("m", "I", "lc", "F")}})
    plants = PlantBatch.from_table(sample_plants(rob, ARM, n=3, seed=11), 1.0, ARM)
    sim, gains = _sim(run, batch_gains)
    res = simulate_batch(sim, plants, IDEAL, Divergence.never(), laws=run_laws(sim, gains),
                         record="full")
    for i in range(plants.size):
        _same(replace(sim, plant=plants.arm(i)).run().frame, res.frame(i))
    # each plant's own phase switches are part of its frame (column phase), checked above;
    # whether they differ between these three plants depends on the design (with the
    # default quasi-LPV reading every plant locks at the first sample the rule allows)


def test_a_plant_gives_the_same_run_alone_and_in_a_batch(batch_gains):  # noqa: F811
    """With every plant and I/O effect on (Coulomb, encoder, filter, delay, DAC, noise), a
    plant's trajectory does not depend on the other plants of its batch."""
    cfg = merge(CFG, {"robustness": {"noise": {"enabled": True}}})
    table = sample_plants(cfg["robustness"], ARM, n=4, seed=5)
    run = ("fault_brakes", "quasi_lpv")
    _, whole = run_batch(*run, cfg, gains_of(batch_gains, *run), ARM, table, record="full")
    _, alone = run_batch(*run, cfg, gains_of(batch_gains, *run), ARM, table.iloc[[2]],
                         record="full")
    for key in ("q", "tau", "qd"):
        np.testing.assert_array_equal(getattr(whole, key)[:, 2], getattr(alone, key)[:, 0])
    np.testing.assert_array_equal(whole.extra["q_meas"][:, 2], alone.extra["q_meas"][:, 0])


def test_numba_and_numpy_engines_agree(batch_gains):  # noqa: F811
    run = ("fully_actuated", "quasi_lpv")
    cfg = merge(CFG, {"experiments": {"fully_actuated": {"t_end_s": 0.6,
                                                         "disturbance": {"start_s": 0.2}}}})
    table = sample_plants(cfg["robustness"], ARM, n=3, seed=2)
    out = {eng: run_batch(*run, cfg, gains_of(batch_gains, *run), ARM, table, engine=eng)[1]
           for eng in ("numba", "numpy")}
    assert np.nanmax(np.abs(out["numba"].q - out["numpy"].q)) <= 1e-12


# ------------------------------------------------------------------ plant effects
def _constant(torque):
    """A batched law that commands the same torque to every plant."""
    tau = np.asarray(torque, dtype=float)

    def law(t, q, dq, qd, dqd, ddqd):
        return np.tile(tau, (len(q), 1)), np.zeros(len(q), dtype=bool)

    return law


def _push(torque, plants, hw=IDEAL, t_end=2.0):
    sim = Simulation(phases=[Phase("AAA", None)], t_end=t_end, Ts=0.005, substeps=5)
    return simulate_batch(sim, plants, hw, Divergence.never(), laws=[_constant(torque)],
                          record="full")


def _creep(tau: float, Fc: float, F: float, vs: float) -> float:
    """Hand computation: the steady speed where ``Fc tanh(v / vs) + F v = tau``."""
    return brentq(lambda v: Fc * math.tanh(v / vs) + F * v - tau, 0.0, tau / F)


def test_coulomb_friction_holds_the_arm_under_a_small_torque():
    """Half the Coulomb torque on joint 3: the arm creeps at the hand-computed steady speed
    of the smooth law (0.3 deg/s scale), about 50 times slower than with viscous friction
    alone; twice the Coulomb torque breaks it away to the hand-computed sliding speed."""
    Fc, vs = 0.02, math.radians(0.3)
    sticky = PlantBatch.from_arms([ARM], Fc=[[Fc, Fc, Fc]], smoothing=vs)
    smooth = PlantBatch.from_arms([ARM])
    F3 = ARM.F[2]
    held = _push([0.0, 0.0, 0.5 * Fc], sticky)
    v_held = _creep(0.5 * Fc, Fc, F3, vs)
    assert held.extra["dq"][-1, 0, 2] == pytest.approx(v_held, rel=0.01)
    assert np.abs(held.extra["dq"][-1, 0, :2]).max() < 1e-3 * v_held  # 1 and 2 at rest
    free = _push([0.0, 0.0, 0.5 * Fc], smooth)
    assert free.extra["dq"][-1, 0, 2] == pytest.approx(0.5 * Fc / F3, rel=0.05)
    moved = abs(held.q[-1, 0, 2] - held.q[0, 0, 2])
    assert moved < 0.05 * abs(free.q[-1, 0, 2] - free.q[0, 0, 2])
    assert math.degrees(moved) < 0.5
    slide = _push([0.0, 0.0, 2.0 * Fc], sticky)
    assert slide.extra["dq"][-1, 0, 2] == pytest.approx(_creep(2 * Fc, Fc, F3, vs), rel=0.01)


def test_saturation_caps_the_torque_and_energy_counts_the_applied_torque():
    """5 N m commanded on joint 1, 1 N m on joint 3: the plant gets 10 V / 4.4 = 2.27 N m on
    joint 1; energy = (2.27 + 1) N m x 0.2 s exactly (left Riemann sum of the applied
    torque), and saturated_s = 0.2 s; without saturation the energy is (5 + 1) x 0.2."""
    limit = 10.0 / 4.4
    plants = PlantBatch.from_arms([ARM])
    capped = _push([5.0, 0.0, 1.0], plants, Hardware(limit=limit, saturate=True), t_end=0.2)
    assert np.all(capped.tau[:, 0, 0] == limit) and np.all(capped.tau[:, 0, 2] == 1.0)
    m = plant_metrics(capped, np.zeros(3), 1.0).iloc[0]
    assert m["energy_Nms"] == pytest.approx((limit + 1.0) * 0.2, rel=1e-12)
    assert m["max_torque_Nm"] == limit and m["saturated_s"] == pytest.approx(0.2)
    raw = plant_metrics(_push([5.0, 0.0, 1.0], plants, Hardware(limit=limit), t_end=0.2),
                        np.zeros(3), 1.0).iloc[0]
    assert raw["energy_Nms"] == pytest.approx(6.0 * 0.2, rel=1e-12)
    assert raw["saturated_s"] == pytest.approx(0.2)  # the command exceeds the limit


def test_delay_applies_the_command_one_sample_later():
    """One sample of delay; and a faulty motor gives no torque from the fault on, although
    a command computed before the fault is still queued."""
    plants = PlantBatch.from_arms([ARM])
    res = _push([0.01, 0.0, 0.0], plants, Hardware(limit=2.27, delay=1), t_end=0.1)
    assert res.tau[0, 0, 0] == 0.0 and np.all(res.tau[1:, 0, 0] == 0.01)
    sim = Simulation(phases=[Phase("AAA", None)], t_end=0.1, Ts=0.005, substeps=5,
                     faults=[Fault(joint=0, time=0.05)])
    res = simulate_batch(sim, plants, Hardware(limit=2.27, delay=1), Divergence.never(),
                         laws=[_constant([0.01, 0.0, 0.02])])
    assert np.all(res.tau[res.t >= 0.05, 0, 0] == 0.0) and res.tau[9, 0, 0] == 0.01
    assert np.all(res.tau[1:, 0, 2] == 0.02)


def test_measured_positions_are_within_half_a_count(batch_gains):  # noqa: F811
    run = ("fully_actuated", "game_theory")
    table = sample_plants(CFG["robustness"], ARM, n=3, seed=3)
    _, res = run_batch(*run, CFG, gains_of(batch_gains, *run), ARM, table, record="full")
    count = 2 * math.pi / CFG["robustness"]["encoder"]["counts_per_rev"]
    err = np.abs(res.extra["q_meas"] - res.q)
    assert err.max() <= count / 2 * (1 + 1e-9)
    assert err.max() > 0.25 * count  # the quantization really acted
    counts = res.extra["q_meas"] / count
    assert np.abs(counts - np.round(counts)).max() < 1e-6


def test_same_seed_gives_the_same_plants_and_metrics(batch_gains):  # noqa: F811
    cfg = merge(CFG, {"robustness": {"noise": {"enabled": True}}})
    run = ("markov_fault", "markovian")
    a, b = (sample_plants(cfg["robustness"], ARM, n=4, seed=9) for _ in range(2))
    pd.testing.assert_frame_equal(a, b)
    ma, mb = (run_batch(*run, cfg, gains_of(batch_gains, *run), ARM, t)[0] for t in (a, b))
    pd.testing.assert_frame_equal(ma, mb)
    c = sample_plants(cfg["robustness"], ARM, n=4, seed=10)
    assert not np.allclose(a["m1_kg"], c["m1_kg"])


# ------------------------------------------------------------------ divergence
def test_an_unstable_gain_is_flagged_diverged_not_crashed():
    """The game-theory law with the sign of R^-1 flipped (positive feedback): every plant
    is flagged with a time and a joint, the batch returns, and the metrics are NaN exactly
    for the flagged plants."""
    p = CFG["game_theory"]["AAA"]
    d = gt.design(p["Q1"], p["Q2"], p["Q12"], p["R"], p["gamma"], 3)
    bad = gt.GameTheoryController(d.T0, -d.R, PARTITIONS["AAA"], ARM)
    cfg = merge(CFG, {"experiments": {"fully_actuated": {"t_end_s": 3.0}}})
    sim = experiments.build_simulation("fully_actuated", cfg, lambda ph: bad, ARM)
    with pytest.raises(FloatingPointError):  # the single-plant simulator crashes here
        sim.run()
    plants = PlantBatch.from_table(sample_plants(cfg["robustness"], ARM, 3, seed=4), 0.005)
    res = simulate_batch(sim, plants, Hardware.from_config(cfg["robustness"]),
                         Divergence.from_config(cfg["robustness"]), laws=[batched(bad)])
    assert res.diverged.all()
    assert np.all((res.diverged_time > 0) & (res.diverged_time <= 3.0))
    assert set(res.diverged_joint) <= {1, 2, 3} and all(res.diverged_reason)
    m = plant_metrics(res, np.radians([-20.0, 30.0, -30.0]), 1.0)
    assert m["diverged"].all() and m["energy_Nms"].isna().all()


def test_a_diverging_plant_does_not_stop_the_others():
    """2 N m on joint 1 spins the light, frictionless plant (a tenth of the masses and
    inertias) past 1000 deg/s; the nominal plant's viscous friction holds it below 2 / F1 =
    410 deg/s. The light plant is flagged for speed, the nominal one runs to the end with
    finite metrics."""
    light = replace(ARM, m=tuple(0.1 * v for v in ARM.m), I=tuple(0.1 * v for v in ARM.I),
                    F=(0.0, 0.0, 0.0))
    plants = PlantBatch.from_arms([ARM, light])
    sim = Simulation(phases=[Phase("AAA", None)], t_end=1.0, Ts=0.005, substeps=5)
    res = simulate_batch(sim, plants, IDEAL, Divergence(math.radians(1000.0), math.inf),
                         laws=[_constant([2.0, 0.0, 0.0])])
    assert res.diverged.tolist() == [False, True]
    assert res.diverged_reason[1] == "speed" and 0.0 < res.diverged_time[1] < 1.0
    assert res.diverged_joint[1] in (1, 2, 3)
    m = plant_metrics(res, np.zeros(3), 1.0)
    assert np.isfinite(m.loc[0, "energy_Nms"]) and np.isnan(m.loc[1, "energy_Nms"])
    assert np.isnan(res.q[-1, 1]).all() and np.isfinite(res.q[-1, 0]).all()


def test_a_too_stiff_coulomb_law_is_rejected_before_the_run():
    plants = PlantBatch.from_arms([ARM], Fc=[[0.02, 0.02, 0.02]], smoothing=1e-5)
    with pytest.raises(ValueError, match="smoothing_deg_s.*too stiff"):
        check_step(plants, 0.001)
    check_step(replace(plants, smoothing=math.radians(0.3)), 0.001)
