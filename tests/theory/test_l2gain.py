"""The general L2-gain estimator (replicate.theory.l2gain) on systems with a known answer.

Oracles: the H-infinity norm of python-control (Hamiltonian bisection, ``pc_norm``)
cross-checked by a dense frequency sweep; exact adjoints; analytic Jacobians.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sl

from replicate.theory.l2gain import (
    LTV,
    GainProblem,
    StepMap,
    chirp,
    estimate_gain,
    fd_jacobian,
    power_iteration,
    strided_samples,
    top_singular,
)
from tests.theory.test_hinf import pc_norm


def _sweep(A, B, C, D, dt=None, n=4000):
    """Largest singular value on a frequency grid: a lower bound of the H-inf norm."""
    top = 0.0
    wmax = math.pi / dt if dt else 1e3
    for w in np.concatenate(([0.0], np.logspace(-4, math.log10(wmax), n))):
        s = np.exp(1j * w * dt) if dt else 1j * w
        G = C @ np.linalg.solve(s * np.eye(len(A)) - A, B) + D
        top = max(top, np.linalg.svd(G, compute_uv=False)[0])
    return top


def _sigma(ltv, shape, maxiter=60):
    return top_singular(lambda w: ltv.adjoint(ltv.forward(w)), shape, maxiter=maxiter)[0]


def _zoh(A, B, Ts):
    n, m = B.shape
    M = sl.expm(np.block([[A, B], [np.zeros((m, n + m))]]) * Ts)
    return M[:n, :n], M[:n, n:]


@pytest.fixture(scope="module")
def mimo():
    """A stable 2-input, 3-output sampled system with a resonance (zeta = 0.3 at 1 Hz)."""
    wn, z = 2 * math.pi, 0.3
    A = np.array([[0, 1, 0], [-wn**2, -2 * z * wn, 0.5], [0, 0, -3.0]])
    B = np.array([[0.0, 0.0], [wn**2, 0.0], [1.0, 2.0]])
    C = np.array([[1.0, 0, 0], [0, 0.1, 0], [0, 0, 1.0]])
    D = np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 0.1]])
    Ts = 0.02
    Ad, Bd = _zoh(A, B, Ts)
    return Ad, Bd, C, D, Ts


def test_hinf_norm_oracle_agrees_with_a_frequency_sweep(mimo):
    Ad, Bd, C, D, Ts = mimo
    norm = pc_norm(Ad, Bd, C, D, dt=Ts)
    sweep = _sweep(Ad, Bd, C, D, dt=Ts)
    assert sweep <= norm * (1 + 1e-6)
    assert norm <= sweep * (1 + 1e-3)


def test_adjoint_is_exact():
    """<T w, v> = <w, T* v> on a random LTV (catches a transposed or shifted adjoint)."""
    rng = np.random.default_rng(0)
    N, n, m, p = 30, 3, 2, 4
    ltv = LTV(rng.normal(size=(N, n, n)) * 0.4, rng.normal(size=(N, n, m)),
              rng.normal(size=(N, p, n)), rng.normal(size=(N, p, m)), n_inputs=25)
    w, v = rng.normal(size=(25, m)), rng.normal(size=(N, p))
    assert np.sum(ltv.forward(w) * v) == pytest.approx(np.sum(w * ltv.adjoint(v)), rel=1e-12)


def test_estimate_reaches_the_hinf_norm_of_an_lti_system(mimo):
    """The issue's test: within 2 % of the H-infinity norm on a long horizon, and never
    above it (every estimate is the ratio of a run: a lower bound)."""
    Ad, Bd, C, D, Ts = mimo
    norm = pc_norm(Ad, Bd, C, D, dt=Ts)
    lti = LTV.lti(Ad, Bd, C, D, n_steps=600, n_inputs=500)
    est = estimate_gain(GainProblem(lti, Ts=Ts), [1.0], iterations=5)
    assert est.gain <= norm * (1 + 1e-9)
    assert est.gain >= 0.98 * norm
    ev = est.worst  # the reported value is the ratio of that disturbance's run
    z = lti.forward(ev.w)
    assert est.gain == pytest.approx(math.sqrt(np.sum(z**2) / np.sum(ev.w**2)), rel=1e-12)


def test_plain_power_iteration_converges_too(mimo):
    """Without the Lanczos acceleration: forward run, adjoint run, alternate, from a chirp."""
    Ad, Bd, C, D, Ts = mimo
    norm = pc_norm(Ad, Bd, C, D, dt=Ts)
    lti = LTV.lti(Ad, Bd, C, D, n_steps=600, n_inputs=500)
    evs = power_iteration(GainProblem(lti, Ts=Ts), chirp(500, Ts, 2, (0.05, 5.0)), 40)
    gains = [e.gain for e in evs]
    assert gains[-1] >= 0.98 * norm and gains[-1] <= norm * (1 + 1e-9)
    assert all(b >= a * (1 - 1e-9) for a, b in zip(gains, gains[1:], strict=False))  # monotone
    assert gains[0] < 0.9 * norm  # the chirp alone is a floor, not the answer


def test_short_horizon_is_a_lower_bound_that_grows(mimo):
    Ad, Bd, C, D, Ts = mimo
    norm = pc_norm(Ad, Bd, C, D, dt=Ts)
    g = [_sigma(LTV.lti(Ad, Bd, C, D, N, N), (N, 2)) for N in (20, 60, 300)]
    assert g[0] < g[1] < g[2] <= norm * (1 + 1e-9)


def test_sampled_continuous_system_approaches_its_continuous_norm():
    """A continuous LTI system sampled with a ZOH: the discrete norm -> the continuous one."""
    wn, z = 2.0, 0.3
    A = np.array([[0, 1.0], [-wn**2, -2 * z * wn]])
    B, C, D = np.array([[0.0], [wn**2]]), np.array([[1.0, 0.0]]), np.zeros((1, 1))
    cont = pc_norm(A, B, C, D)
    assert cont == pytest.approx(1 / (2 * z * math.sqrt(1 - z**2)), rel=1e-6)  # resonance
    Ts = 0.02
    Ad, Bd = _zoh(A, B, Ts)
    est = estimate_gain(GainProblem(LTV.lti(Ad, Bd, C, D, 2000, 2000), Ts=Ts), [1.0],
                        iterations=3, linear_maxiter=40)
    assert est.gain == pytest.approx(cont, rel=0.02)


def _saturating(k, x, w):
    return np.array([0.8 * x[0] + math.tanh(w[0])])


def test_step_map_with_fd_jacobians_matches_the_analytic_ones():
    jac = lambda k, x, w: (np.array([[0.8]]), np.array([[1 / math.cosh(w[0]) ** 2]]),  # noqa: E731
                           np.array([[1.0]]), np.array([[0.0]]))
    common = dict(f=_saturating, h=lambda k, x, w: x.copy(), x0=np.zeros(1), Ts=0.1,
                  n_steps=80, n_inputs=60, w_dim=1)
    fd, an = StepMap(**common), StepMap(**common, jacobian=jac)
    w = np.random.default_rng(1).normal(size=(60, 1))
    a, b = fd.linearize(fd.simulate(w), w), an.linearize(an.simulate(w), w)
    for M1, M2 in zip((a.A, a.B, a.C, a.D), (b.A, b.B, b.C, b.D), strict=True):
        assert np.abs(M1 - M2).max() < 1e-6


def test_amplitude_scaling_sees_the_nonlinearity():
    """x+ = 0.8 x + tanh(w): the small-signal gain is the linear norm 1/(1-0.8) = 5; a
    large disturbance saturates and the ratio falls."""
    loop = StepMap(f=_saturating, h=lambda k, x, w: x.copy(), x0=np.zeros(1), Ts=0.1,
                   n_steps=120, n_inputs=100, w_dim=1, stride=5)
    est = estimate_gain(GainProblem(loop), [0.01, 10.0], iterations=3)
    small, large = (lv["best"] for lv in est.levels)
    assert small == pytest.approx(5.0, rel=0.02) and small <= 5.0 + 1e-9
    assert large < 0.7 * small
    assert est.gain == pytest.approx(small)


def test_fd_jacobian_guard_takes_the_smooth_side():
    f = lambda x, w: np.array([2 * x[0] + 10.0 * (x[0] > 0.5)])  # noqa: E731
    Jx, _ = fd_jacobian(f, [0.5], [0.0])
    assert Jx[0, 0] == pytest.approx(2.0, rel=1e-6)
    Jx, _ = fd_jacobian(f, [0.5], [0.0], guard=False)  # the forward difference jumps
    assert Jx[0, 0] > 1e5


@pytest.mark.parametrize("bad, match", [
    (dict(amplitudes=[]), "amplitudes"),
    (dict(amplitudes=[0.0]), "amplitudes"),
    (dict(amplitudes=[1.0], band_hz=(5.0, 1.0)), "band_hz"),
    (dict(amplitudes=[1.0], floors="some"), "floors"),
])
def test_bad_estimator_input_is_rejected(mimo, bad, match):
    Ad, Bd, C, D, Ts = mimo
    problem = GainProblem(LTV.lti(Ad, Bd, C, D, 20, 20), Ts=Ts)
    args = dict(bad)
    with pytest.raises(ValueError, match=match):
        estimate_gain(problem, args.pop("amplitudes"), **args)


def test_bad_horizons_are_rejected(mimo):
    Ad, Bd, C, D, Ts = mimo
    with pytest.raises(ValueError, match="n_steps"):
        LTV.lti(Ad, Bd, C, D, n_steps=0, n_inputs=1)
    with pytest.raises(ValueError, match="n_inputs"):
        LTV.lti(Ad, Bd, C, D, n_steps=10, n_inputs=11)
    with pytest.raises(ValueError, match="Ts"):
        GainProblem(LTV.lti(Ad, Bd, C, D, 10, 10), Ts=0.0)
    with pytest.raises(ValueError, match="iterations"):
        power_iteration(GainProblem(LTV.lti(Ad, Bd, C, D, 10, 10), Ts=Ts),
                        np.ones((10, 2)), -1)
    with pytest.raises(ValueError, match="stride"):
        strided_samples(10, 0)
