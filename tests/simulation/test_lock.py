"""The passive joint's lock rules and every run's task outcome (issue 20).

Oracles: the closed form of joint 1's zero dynamics with q2, q3 held (from the Appendix's
M and C, written out here, not taken from the kernel); the rules' stated lock instants; the
single-plant simulator for the batched outcome.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from replicate.arm import model
from replicate.arm.model import nominal_parameters, perturbed_parameters
from replicate.arm.plant import PlantBatch
from replicate.config import merge
from replicate.core.errors import ConfigError
from replicate.paper import experiments
from replicate.simulation.batch import Divergence, simulate_batch
from replicate.simulation.hardware import Hardware
from replicate.simulation.lock import LOCK_RULES, LockRule, task_outcome
from replicate.simulation.outcome import batch_outcomes, lock_phases, run_outcome
from replicate.simulation.simulate import FixedReference, Phase, Simulation
from replicate.studies.robustness.runs import run_laws
from tests.batch_gains import batch_gains, gains_of, short_config  # noqa: F401 (fixture)

ARM = nominal_parameters()


def _exact_law(controlled, passive, kp=400.0, kd=40.0, offset=(0.0, 0.0, 0.0), w=None):
    """A computed-torque law on the true model: the ``controlled`` joints get the PD
    acceleration towards ``qd + offset``, the ``passive`` joint no torque (it feels the
    constant external torque ``w``); solved from eq. (1) for the active torques and the
    free joint's acceleration."""
    w = np.zeros(3) if w is None else np.asarray(w, dtype=float)
    off = np.asarray(offset, dtype=float)
    free = [j for j in range(3) if j not in controlled]

    def law(t, q, dq, ref):
        M, C = model.inertia(q), model.coriolis(q, dq)
        h = C @ dq + model.friction(dq) - w
        ddq = np.zeros(3)
        ddq[controlled] = (kp * (ref.qd + off - q) + kd * (ref.dqd - dq))[controlled]
        # unknowns: the free joints' accelerations and the torques of the other joints
        active = [j for j in range(3) if j != passive]
        A = np.zeros((3, 3))
        A[:, :len(free)] = M[:, free]
        for k, j in enumerate(active):
            A[j, len(free) + k] = -1.0
        sol = np.linalg.solve(A, -(M[:, controlled] @ ddq[controlled] + h))
        tau = np.zeros(3)
        tau[active] = sol[len(free):]
        return tau

    return law


def test_zero_dynamics_of_joint_1_with_q2_q3_held():
    """Issue 20: with q2, q3 held and joint 2 passive, q1'' = -k q1'^2 - d2/M21, with
    k = h/M21 (h = m2 l1 lc2 s2 + m3 l1 l2 s2 + m3 l1 lc3 s23, C21 = h q1') and d2 a torque
    opposing joint 2; k = 0.169 rad^-1 at q2 = q3 = 20 deg. Within 1 % on a single run."""
    q0 = np.radians([0.0, 20.0, 20.0])
    d2 = 0.005  # N m, opposing joint 2 (as a Coulomb friction of a joint at rest would)
    law = _exact_law(controlled=[1, 2], passive=1, w=[0.0, -d2, 0.0])
    hold = FixedReference(lambda t: (q0, np.zeros(3), np.zeros(3)))
    sim = Simulation(phases=[Phase("APA_u", law, reference=hold)], t_end=0.6, Ts=0.001,
                     q0=tuple(q0), dq0=(-0.5, 0.0, 0.0), configuration="APA", substeps=4,
                     disturbance=lambda t: np.array([0.0, -d2, 0.0]))
    f = sim.run().frame
    p = ARM
    m2, m3, l1, l2, c2, c3 = p.m[1], p.m[2], p.L[0], p.L[1], p.lc[1], p.lc[2]
    q2, q3 = q0[1], q0[2]
    h = (m2 * l1 * c2 * math.sin(q2) + m3 * l1 * l2 * math.sin(q2)
         + m3 * l1 * c3 * math.sin(q2 + q3))
    M21 = (m2 * (c2**2 + l1 * c2 * math.cos(q2)) + m3 * (l2**2 + l1 * l2 * math.cos(q2))
           + m3 * (c3**2 + l1 * c3 * math.cos(q2 + q3) + 2 * l2 * c3 * math.cos(q3))
           + p.I[1] + p.I[2])
    k = h / M21
    assert k == pytest.approx(0.169, abs=5e-4)
    dq1 = f["dq1"].to_numpy()
    acc = (dq1[2:] - dq1[:-2]) / (2 * sim.Ts)  # central differences at the samples
    want = -k * dq1[1:-1] ** 2 - d2 / M21
    assert np.degrees(np.abs(f[["q2", "q3"]].to_numpy() - q0[1:]).max()) < 0.01
    assert np.max(np.abs(acc - want) / np.abs(want)) < 0.01
    assert dq1[-1] < dq1[0] < 0  # it escapes for q1' < 0


def test_rules_on_scalars_and_arrays():
    rule = LockRule(math.radians(1.0), math.radians(5.0), "timeout", margin=0.5)
    e = np.radians([0.5, 3.0, 3.0])
    v = np.radians([1.0, 1.0, 1.0])
    el = np.array([1.2, 1.2, 1.6])
    assert rule.reached(el, 1.0, e, v).tolist() == [True, False, True]
    assert [bool(rule.reached(a, 1.0, b, c)) for a, b, c in zip(el, e, v, strict=True)] == \
        [True, False, True]
    vel = LockRule(math.radians(1.0), math.radians(5.0), "velocity")
    assert vel.reached(el, 1.0, e, v).tolist() == [True, True, True]
    assert not vel.reached(0.5, 1.0, 0.0, 0.0)
    assert LockRule(0.1, 0.1, "retry", max_cycles=4).cycles == 4
    assert LockRule(0.1, 0.1, "timeout", max_cycles=4).cycles == 1
    for bad in ({"name": "sometimes"}, {"margin": -1.0}, {"max_cycles": 0}):
        with pytest.raises(ConfigError):
            LockRule(0.1, 0.1, **bad)


def test_task_outcome_order():
    assert task_outcome(True, True, 1.0, 0.0, 0.02) == "diverged"
    assert task_outcome(False, True, math.nan, 0.0, 0.02) == "never_locked"
    assert task_outcome(False, True, 1.0, 0.03, 0.02) == "off_target"
    assert task_outcome(False, True, 1.0, 0.01, 0.02) == "completed"
    assert task_outcome(False, False, math.nan, math.nan, 0.02) == "off_target"


def _offset_run(rule: str, offset_deg: float = 3.0, max_cycles: int = 3):
    """VI-B with laws that leave joint 2 at a steady offset in APA_u (an exact law towards
    ``qf2 + offset``) and hold the active joints in APA_l."""
    cfg = merge(short_config(), {"experiments": {"underactuated": {
        "t_end_s": 6.0, "lock_rule": rule, "lock_margin_s": 0.5,
        "lock_max_cycles": max_cycles}}})
    off = np.radians([0.0, offset_deg, 0.0])
    laws = {"APA_u": _exact_law([1, 2], passive=1, offset=off),
            "APA_l": _exact_law([0, 2], passive=1, kp=100.0, kd=20.0)}
    sim = experiments.build_simulation("underactuated", cfg, laws.get, ARM)
    sim.disturbance = None
    res = sim.run()
    exp = cfg["experiments"]["underactuated"]
    out = run_outcome(sim, res.frame, res.events, np.radians(exp["qf_deg"]), math.radians(1))
    return sim, res, out


def test_a_steady_passive_offset_under_each_rule():
    """Issue 20: joint 2 stops 3 deg off. tolerance: never locked; timeout: locked at the
    stated time (the reference's T1 = 1 s plus the 0.5 s margin); velocity: locked once at
    rest after T1; retry: at most lock_max_cycles locks, and more than one."""
    _, res, out = _offset_run("tolerance")
    assert out["outcome"] == "never_locked" and math.isnan(out["lock_time_s"])
    assert [e["phase"] for e in res.events] == ["APA_u"]
    sim, res, out = _offset_run("timeout")
    assert out["lock_time_s"] == pytest.approx(1.5, abs=sim.Ts / 2)
    assert out["outcome"] == "off_target" and out["lock_cycles"] == 1
    _, _, out = _offset_run("velocity")
    assert 1.0 - 1e-9 <= out["lock_time_s"] < 1.5
    for cycles in (2, 3):
        sim, res, out = _offset_run("retry", max_cycles=cycles)
        locks = [e for e in res.events if e["phase"] == "APA_l"]
        assert out["lock_cycles"] == len(locks) == cycles  # bounded, and repeated
        assert len(sim.phases) == 2 * cycles and len(lock_phases(sim.phases)) == cycles
        assert out["lock_time_s"] == pytest.approx(1.5, abs=sim.Ts / 2)


@pytest.mark.parametrize("rule", LOCK_RULES)
def test_batched_and_single_outcomes_agree_for_every_rule(batch_gains, rule):  # noqa: F811
    """The batched and single-plant simulators give the same outcome, lock time and lock
    count, with the same divergence limits (the uncontrolled box included), on the nominal
    plant and on a perturbed one."""
    cfg = merge(short_config(), {"experiments": {"underactuated": {
        "t_end_s": 4.0, "lock_rule": rule, "lock_margin_s": 0.5, "lock_max_cycles": 2}}})
    gains = gains_of(batch_gains, "underactuated", "game_theory")
    div = Divergence.from_config(cfg["robustness"])
    exp = cfg["experiments"]["underactuated"]
    qf, band = np.radians(exp["qf_deg"]), math.radians(1.0)
    arms = [ARM, perturbed_parameters(ARM, mass_scale=1.1, friction_scale=1.5)]
    for arm in arms:
        sim = experiments.build_simulation(
            "underactuated", cfg, experiments.controller_factory("game_theory", gains, ARM),
            ARM)
        sim.plant = arm
        single = sim.run()
        want = run_outcome(sim, single.frame, single.events, qf, band, div)
        res = simulate_batch(sim, PlantBatch.from_arms([arm]), Hardware.ideal(10.0 / 4.4),
                             div, laws=run_laws(sim, gains), record="metrics")
        got = batch_outcomes(sim, res, qf, band)
        assert got["outcome"][0] == want["outcome"], (rule, want)
        assert got["lock_cycles"][0] == want["lock_cycles"]
        if math.isnan(want["lock_time_s"]):
            assert math.isnan(got["lock_time_s"][0])
        else:
            assert got["lock_time_s"][0] == pytest.approx(want["lock_time_s"], abs=1e-12)
