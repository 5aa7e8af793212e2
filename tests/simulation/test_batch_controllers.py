"""The batched laws and model against the single-plant ones, sample by sample.

One implementation of each law is the rule: the batched classes mirror the single-plant
controllers, and these tests are what keeps them equal (a change of a law in
``replicate.controllers`` that is not mirrored in ``replicate.simulation.batch_controllers`` fails
here).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from replicate.arm import batch_model as bm
from replicate.arm.model import coriolis, inertia, nominal_parameters
from replicate.arm.partition import PARTITIONS, reduced_dynamics
from replicate.arm.trajectory import Quintic
from replicate.core import io
from replicate.core.vocabulary import CONTROLLERS, PHASES
from replicate.paper import experiments
from replicate.simulation.batch import _done, _quintic
from replicate.simulation.batch_controllers import batched, markov_workspace
from replicate.simulation.lock import LockRule
from replicate.simulation.simulate import AfterDuration, AtTime, JointSettled, ReferenceSample
from tests.batch_gains import batch_gains, gains_of  # noqa: F401 (fixture)

ARM = nominal_parameters()
RUN_OF = {"game_theory": "fault_brakes", "quasi_lpv": "fault_brakes",
          "markovian": "markov_fault"}  # a run of each controller that needs all phases


def _states(n: int, seed: int):
    """Random states around the experiments' region (rad, rad/s), references near them."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-0.3, 0.6, (n, 3))
    dq = rng.normal(0.0, 0.5, (n, 3))
    qd = q + rng.normal(0.0, 0.2, (n, 3))
    qd[: n // 4] = q[: n // 4] + rng.normal(0.0, 1.0, (n // 4, 3))  # some far errors
    return q, dq, qd, rng.normal(0.0, 0.3, (n, 3)), rng.normal(0.0, 1.0, (n, 3))


def test_batched_inertia_coriolis_and_reduced_dynamics_equal_the_model():
    q, dq, *_ = _states(32, 1)
    M, C = bm.inertia(q, ARM), bm.coriolis(q, dq, ARM)
    for s in range(len(q)):
        np.testing.assert_allclose(M[s], inertia(q[s], ARM), rtol=0, atol=1e-15)
        np.testing.assert_allclose(C[s], coriolis(q[s], dq[s], ARM), rtol=0, atol=1e-15)
    for part in PARTITIONS.values():
        red = bm.reduced_dynamics(part, q, dq, ARM)
        assert red.ok.all()
        for s in range(len(q)):
            one = reduced_dynamics(part, q[s], dq[s], ARM)
            for key in ("Mbar", "Cbar", "Dbar", "Fbar", "bbar"):
                np.testing.assert_allclose(getattr(red, key)[s], getattr(one, key),
                                           rtol=1e-13, atol=1e-15, err_msg=key)


@pytest.mark.parametrize("controller", CONTROLLERS)
@pytest.mark.parametrize("phase", PHASES)
def test_batched_law_equals_the_single_controller(batch_gains, controller, phase):  # noqa: F811
    """32 random states: the torque of every row equals the single controller's to 1e-12
    (relative to its size), and the outside flag its own definition."""
    gains = gains_of(batch_gains, RUN_OF[controller], controller)
    single = experiments.controller_factory(controller, gains, ARM)(phase)
    meta = io.read_gains(gains.get(phase, gains.get("markov")))[1]
    law = batched(single, meta)
    q, dq, qd, dqd, ddqd = _states(32, 2)
    tau, outside = law(0.0, q, dq, qd, dqd, ddqd)
    for s in range(len(q)):
        want = single(0.0, q[s], dq[s], ReferenceSample(qd[s], dqd[s], ddqd[s]))
        np.testing.assert_allclose(tau[s], want, rtol=1e-12, atol=1e-14)
        if controller == "quasi_lpv":
            assert outside[s] == bool(single.info()["lpv_clipped"])
    if controller == "markovian":
        lo, hi = markov_workspace(meta)
        assert (lo, hi) == (0.0, pytest.approx(math.radians(20.0)))
        np.testing.assert_array_equal(outside, np.any((q < lo) | (q > hi), axis=1))
    if controller == "game_theory":  # a global law: never outside
        assert not outside.any()
    else:  # both outcomes occur among the states
        assert 0 < np.count_nonzero(outside) < len(q)


def test_a_singular_matrix_gives_a_nan_row_not_an_exception():
    A = np.stack([np.eye(2), np.zeros((2, 2)), 2 * np.eye(2)])
    x = bm.solve(A, np.ones((3, 2)))
    assert np.isnan(x[1]).all() and x[0].tolist() == [1.0, 1.0] and x[2].tolist() == [0.5, 0.5]


def test_batched_end_conditions_equal_the_single_ones():
    rng = np.random.default_rng(3)
    q, dq = rng.normal(0.3, 0.05, (64, 3)), rng.normal(0.0, 0.1, (64, 3))
    t_start = rng.uniform(0.0, 2.0, 64)
    conds = [AtTime(1.0), AfterDuration(0.7),
             JointSettled(joint=1, target=0.3, rule=LockRule(pos_tol=0.02, vel_tol=0.08),
                          min_duration=0.5)]
    for until in conds:
        for t in (0.9, 1.0, 1.5, 2.5):
            got = _done(until, t, t_start, q, dq)
            want = [until.done(t, t_start[s], q[s], dq[s]) for s in range(64)]
            assert got.tolist() == [bool(w) for w in want], (until, t)
    assert 0 < _done(conds[2], 2.5, t_start, q, dq).sum() < 64  # both outcomes occur


def test_batched_quintic_equals_the_quintic():
    rng = np.random.default_rng(4)
    q0, qf = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    T, t0 = rng.uniform(0.5, 3.0, (5, 3)), rng.uniform(0.0, 1.0, 5)
    for t in (0.0, 0.3, 1.1, 2.2, 5.0):
        pos, vel, acc = _quintic(t, q0, qf, T, t0)
        for s in range(5):
            want = Quintic(q0[s], qf[s], T[s], t0=t0[s])(t)
            for got, w in zip((pos[s], vel[s], acc[s]), want, strict=True):
                np.testing.assert_array_equal(got, w)
