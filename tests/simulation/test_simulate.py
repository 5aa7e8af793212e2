"""The sampled-data simulator: accuracy, brakes, faults, phases, disturbance, errors."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from replicate.arm import model
from replicate.arm.trajectory import Quintic
from replicate.simulation.lock import LockRule
from replicate.simulation.simulate import (
    AfterDuration,
    AtTime,
    Brakes,
    Disturbance,
    Fault,
    FixedReference,
    JointSettled,
    Phase,
    Replan,
    Simulation,
    check_period,
)

FREE = replace(model.nominal_parameters(), F=(0.0, 0.0, 0.0))


def zero(t, q, dq, ref):
    return np.zeros(3)


def test_free_arm_conserves_kinetic_energy():
    """No torque, no friction: T = dq'M dq/2 is conserved (relative drift < 1e-7 in 5 s)."""
    sim = Simulation(phases=[Phase("free", zero)], t_end=5.0, Ts=0.005, substeps=5,
                     dq0=(1.0, -2.0, 3.0), plant=FREE)
    f = sim.run().frame
    E = np.array([model.kinetic_energy(r[["q1", "q2", "q3"]].to_numpy(float),
                                       r[["dq1", "dq2", "dq3"]].to_numpy(float), FREE)
                  for _, r in f.iloc[::50].iterrows()])
    assert np.abs(E / E[0] - 1).max() < 1e-7
    # and the motion is really nonlinear (joint 2 and 3 turn by more than a radian)
    assert np.ptp(f["q3"]) > 1.0


def test_friction_dissipates_energy():
    sim = Simulation(phases=[Phase("free", zero)], t_end=2.0, Ts=0.01, dq0=(1.0, -2.0, 3.0))
    f = sim.run().frame
    e0 = model.kinetic_energy(np.zeros(3), [1.0, -2.0, 3.0])
    last = f.iloc[-1]
    e1 = model.kinetic_energy(last[["q1", "q2", "q3"]].to_numpy(float),
                              last[["dq1", "dq2", "dq3"]].to_numpy(float))
    assert e1 < 0.2 * e0


def test_zero_order_hold_keeps_torque_between_samples():
    seen = []

    def law(t, q, dq, ref):
        seen.append(t)
        return np.array([0.01 * np.sin(5 * t), 0.0, 0.0])

    f = Simulation(phases=[Phase("x", law)], t_end=0.5, Ts=0.05).run().frame
    np.testing.assert_allclose(seen, np.arange(11) * 0.05)
    np.testing.assert_allclose(f["tau1"], 0.01 * np.sin(5 * f["t"]))


def test_fault_zeroes_the_torque_of_its_joint():
    law = lambda t, q, dq, r: np.array([0.1, 0.1, 0.1])  # noqa: E731
    f = Simulation(phases=[Phase("AAA", law)], t_end=1.0, Ts=0.01,
                   faults=[Fault(joint=1, time=0.5)]).run().frame
    assert np.all(f.loc[f.t < 0.5, "tau2"] == 0.1)
    assert np.all(f.loc[f.t >= 0.5, "tau2"] == 0.0)
    assert np.all(f["tau1"] == 0.1)


def test_passive_joint_gets_no_torque():
    law = lambda t, q, dq, r: np.array([0.1, 0.1, 0.1])  # noqa: E731
    f = Simulation(phases=[Phase("x", law)], t_end=0.2, Ts=0.01, configuration="APA").run().frame
    assert np.all(f["tau2"] == 0.0) and np.all(f["tau3"] == 0.1)


def test_brakes_lock_moving_joints_with_a_decaying_oscillation():
    """All joints locked at speed: they stop near the engagement point and oscillate for
    about a second (Section VI-C: "oscillations ... which take at least 1 s to subside")."""
    sim = Simulation(
        phases=[Phase("move", zero, until=AtTime(0.5)),
                Phase("brake", None, locked=(0, 1, 2))],
        t_end=3.0, Ts=0.005, dq0=(0.5, 0.5, 0.5), brakes=Brakes(),
    )
    f = sim.run().frame
    at = f[f.t >= 0.5].iloc[0]
    q_lock = at[["q1", "q2", "q3"]].to_numpy(float)
    after = f[f.t >= 0.5]
    dev = np.abs(after[["q1", "q2", "q3"]].to_numpy(float) - q_lock)
    assert dev.max() < np.radians(5)  # held near the engagement position
    vel = np.abs(after[["dq1", "dq2", "dq3"]].to_numpy(float)).max(axis=1)
    t_after = after["t"].to_numpy()
    moving = t_after[vel > np.radians(1.0)]
    assert moving.max() - 0.5 >= 0.8  # still oscillating 0.8 s later
    assert vel[t_after > 2.8].max() < np.radians(1.0)  # subsided by the end
    # the joints reverse direction: an oscillation, not a creep
    assert np.sum(np.diff(np.sign(after["dq1"].to_numpy())) != 0) >= 4


def test_phase_switch_on_settling_and_replanning():
    target = np.radians([10, 10, 10])

    def pd(t, q, dq, r):  # computed torque
        acc = r.ddqd + 100 * (r.qd - q) + 20 * (r.dqd - dq)
        return model.inverse_dynamics(q, dq, acc)

    sim = Simulation(
        phases=[
            Phase("one", pd, reference=Replan(target, [1.0, 1.0, 1.0]),
                  until=JointSettled(1, float(target[1]),
                                     LockRule(np.radians(0.5), np.radians(2)), 1.0)),
            Phase("two", pd, reference=Replan(np.radians([20, 20, 20]), [1, 1, 1], hold=(1,)),
                  locked=(1,), until=AfterDuration(0.5)),
            Phase("three", pd),
        ],
        t_end=5.0, Ts=0.002, substeps=1,
    )
    out = sim.run()
    names = [e["phase"] for e in out.events]
    assert names == ["one", "two", "three"]
    t_two = out.events[1]["t"]
    assert t_two >= 1.0
    row = out.frame[out.frame.t >= t_two].iloc[0]
    assert abs(row.q2 - target[1]) <= np.radians(0.5)
    # joint 2 locked in phase two: its reference is held
    two = out.frame[out.frame.phase == "two"]
    assert np.ptp(two["qd2"]) == 0.0


def test_disturbance_time_bases():
    d_abs = Disturbance([3, -2, 2], [2, 2, 2], start=2.0, time_base="absolute")
    d_sh = Disturbance([3, -2, 2], [2, 2, 2], start=2.0, time_base="shifted")
    assert not np.any(d_abs(1.99)) and not np.any(d_sh(1.99))
    t = 2.1
    amp = np.array([3, -2, 2])
    np.testing.assert_allclose(d_abs(t), amp * np.exp(-2 * t) * np.sin(4 * np.pi * t))
    np.testing.assert_allclose(d_sh(t), np.array([3, -2, 2]) * np.exp(-0.2) * np.sin(0.4 * np.pi))
    with pytest.raises(ValueError, match="time_base"):
        Disturbance([1, 1, 1], [1, 1, 1], time_base="later")


def test_disturbance_is_recorded_and_applied():
    d = Disturbance([0.5, 0.0, -0.05], [4, 0, 6], start=0.3)
    f = Simulation(phases=[Phase("x", zero)], t_end=1.0, Ts=0.01, disturbance=d).run().frame
    k = f.index[f.t >= 0.5][0]
    np.testing.assert_allclose(f.loc[k, ["taud1", "taud2", "taud3"]].to_numpy(float), d(0.5))
    assert abs(f["q1"].iloc[-1]) > 0  # the arm moved under the disturbance alone


def test_sampling_period_must_divide_duration():
    assert check_period(10.0, 0.02) == 500
    with pytest.raises(ValueError, match="must divide the experiment duration"):
        Simulation(phases=[Phase("x", zero)], t_end=1.0, Ts=0.3)


def test_nonfinite_torque_stops_the_run():
    bad = lambda t, q, dq, r: np.array([np.nan, 0, 0])  # noqa: E731
    with pytest.raises(FloatingPointError, match="non-finite torque"):
        Simulation(phases=[Phase("x", bad)], t_end=0.1, Ts=0.01).run()


def test_trajectory_columns(tmp_path):
    from replicate.core import io

    ref = FixedReference(Quintic(np.zeros(3), np.ones(3) * 0.1, [1, 1, 1]))
    f = Simulation(phases=[Phase("AAA", zero, reference=ref)], t_end=0.1, Ts=0.01).run().frame
    # the public columns of a trajectory, written out: a rename is caught here
    assert list(f.columns) == [
        "t", "q1", "q2", "q3", "dq1", "dq2", "dq3", "qd1", "qd2", "qd3",
        "dqd1", "dqd2", "dqd3", "tau1", "tau2", "tau3", "taud1", "taud2", "taud3", "phase",
    ]
    io.write_trajectory(tmp_path / "t.parquet", f, {"a": 1})
    g, meta = io.read_trajectory(tmp_path / "t.parquet")
    assert meta == {"a": 1} and len(g) == 11


def _state(frame):
    """Recorded states ``x = (q, dq)`` of a run, one row per sample, shape (n, 6)."""
    return frame[["q1", "q2", "q3", "dq1", "dq2", "dq3"]].to_numpy(float)


def _reference_solution(x0, taud, t_eval, breaks=(), rtol=1e-12):
    """Independent solution of eq. (1) with zero motor torque, ``tau = tau_d(t)``.

    Integrates ``dq/dt = M(q)^-1 (tau_d(t) - C(q, dq) dq - F dq)`` with scipy's DOP853,
    restarting at the instants in ``breaks`` (where ``tau_d`` has a kink), and returns the
    states at ``t_eval`` (shape (len(t_eval), 6)).
    """
    from scipy.integrate import solve_ivp

    def rhs(t, x):
        return np.concatenate((x[3:], model.forward_dynamics(x[:3], x[3:], taud(t))))

    edges = [float(t_eval[0]), *breaks, float(t_eval[-1])]
    out = np.empty((len(t_eval), 6))
    x = np.asarray(x0, dtype=float)
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        sel = (t_eval >= a - 1e-12) & (t_eval <= b + 1e-12)
        sol = solve_ivp(rhs, (a, b), x, method="DOP853", rtol=rtol, atol=rtol,
                        t_eval=np.clip(t_eval[sel], a, b))
        assert sol.success, sol.message
        out[sel] = sol.y.T
        x = sol.y[:, -1]
    return out


def test_disturbance_enters_the_acceleration_with_its_sign():
    """The disturbance is an external joint torque of eq. (1): ``tau_d = M ddq + C dq + F dq``.

    Zero motor torque, a disturbance with distinct amplitudes and decays on the three
    joints (so a permuted or sign-flipped ``tau_d`` gives a different motion), starting at
    ``t = 0.02 s`` on a sample instant, and nonzero initial velocities so that the Coriolis
    and friction terms of eq. (1) act as well. Two independent checks:

    * the eq. (1) residual: with ``ddq`` from central differences of the recorded
      velocities, ``inverse_dynamics(q, dq, ddq)`` (M, C and F, not ``forward_dynamics``)
      equals ``tau_d(t)`` at every sample (0 before the start), to 1e-4 N m against a peak
      of 0.23 N m (the difference quotient is accurate to about 2e-5 N m here);
    * the whole run agrees with DOP853 (rtol = atol = 1e-12) applied to
      ``forward_dynamics(q, dq, tau_d(t))`` to 1e-9 (RK4 at h = 0.25 ms: about 1e-11).
    """
    Ts, start = 1e-3, 0.02
    d = Disturbance([0.3, -0.2, 0.1], [1.0, 2.0, 3.0], start=start, time_base="shifted")
    q0, dq0 = (0.1, -0.4, 0.7), (0.2, -0.3, 0.4)
    f = Simulation(phases=[Phase("free", zero)], t_end=0.1, Ts=Ts, substeps=4,
                   q0=q0, dq0=dq0, disturbance=d).run().frame
    t, x = f["t"].to_numpy(), _state(f)
    np.testing.assert_array_equal(f[["tau1", "tau2", "tau3"]].to_numpy(), 0.0)

    # eq. (1) residual at the interior samples, except the one at the kink of tau_d
    ddq = (x[2:, 3:] - x[:-2, 3:]) / (2 * Ts)
    inner = np.arange(1, len(t) - 1)
    keep = np.abs(t[inner] - start) > Ts / 2
    tau_eq1 = np.array([model.inverse_dynamics(x[k, :3], x[k, 3:], ddq[k - 1])
                        for k in inner[keep]])
    taud = np.array([d(tk) for tk in t[inner[keep]]])
    assert np.abs(taud).max(axis=0).min() > 0.05  # every joint is really disturbed
    np.testing.assert_allclose(
        tau_eq1, taud, rtol=0, atol=1e-4,
        err_msg="M ddq + C dq + F dq of the simulated motion is not the disturbance torque",
    )

    # the whole run against an independent integration of eq. (1)
    ref = _reference_solution(np.r_[q0, dq0], d, t, breaks=(start,))
    np.testing.assert_allclose(
        x, ref, rtol=0, atol=1e-9,
        err_msg="the simulated run differs from DOP853 on forward_dynamics(q, dq, tau_d(t))",
    )


def test_rk4_converges_with_fourth_order():
    """Classical RK4: halving the step divides the global error by about 2^4 = 16.

    Open loop (the zero-order-hold controller returns zeros, so the right-hand side is
    smooth within and across samples), no brakes, nominal viscous friction, initial
    velocities of 1..3 rad/s (Coriolis and centripetal terms of eq. (1) act) and a smooth,
    time-dependent disturbance ``tau_d(t)`` as forcing (``time_base="absolute"`` from
    ``t = 0``). The state at ``t = 1 s`` with ``Ts = 10 ms`` and ``substeps = 1, 2, 4, 8``
    (h = 10, 5, 2.5, 1.25 ms) is compared with DOP853 at rtol = atol = 1e-13. The errors
    (about 1.2e-6, 6.8e-8, 4.0e-9, 2.4e-10) lie well above the reference's accuracy and
    round-off; their ratios (about 17.8, 16.9, 16.5) must lie in [12, 20]. A 1 % error in
    a stage's argument, time or weight makes the method first order (or inconsistent),
    which this detects.
    """
    T, Ts = 1.0, 0.01
    d = Disturbance([0.3, -0.2, 0.1], [1.0, 2.0, 3.0], omega=2 * np.pi, start=0.0)
    x0 = np.array([0.1, -0.4, 0.7, 1.0, -2.0, 3.0])
    x_ref = _reference_solution(x0, d, np.array([0.0, T]), rtol=1e-13)[-1]
    errors = []
    for m in (1, 2, 4, 8):
        f = Simulation(phases=[Phase("free", zero)], t_end=T, Ts=Ts, substeps=m,
                       q0=x0[:3], dq0=x0[3:], disturbance=d).run().frame
        assert len(f) == 101 and f["t"].iloc[-1] == pytest.approx(T)
        errors.append(np.abs(_state(f)[-1] - x_ref).max())
    errors = np.array(errors)
    ratios = errors[:-1] / errors[1:]
    msg = f"RK4 is not of fourth order: errors {errors}, ratios {ratios}"
    # asymptotic regime, and well above round-off and the reference's error (about 1e-14)
    assert errors[0] < 1e-5 and errors[-1] > 2e-11, msg
    assert np.all((ratios > 12) & (ratios < 20)), msg
