"""L2 gains of Markov jump linear systems by class of disturbance (replicate.theory.l2gain_mjls).

The estimator's disturbances are deterministic (chosen before the chain runs). What that
implies, tested exactly on small random examples against independent oracles:

* its expectation E[T^* T] w is exact (equal to the brute-force sum over every mode path);
* deterministic gain <= adapted gain (finite horizon, Riccati game) <= norm (40) (the
  coupled Riccati equations of replicate.theory.mjls = the LMI of mjls_lmi);
* the adapted gain tends to the norm as the horizon grows (equality in the limit);
* the deterministic gain can be strictly below it (a lower bound, not an equality);
* one mode = an LTI system: every class gives its H-infinity norm (python-control).
"""

from __future__ import annotations

import numpy as np
import pytest

from replicate.theory.l2gain import GainProblem, estimate_gain, top_singular
from replicate.theory.l2gain_mjls import (
    ClosedLoopMJLS,
    MeanSquareProblem,
    PathEnsemble,
    adapted_gain,
    closed_loop,
    closed_loop_norm,
    enumerate_paths,
    path_ltv,
)
from replicate.theory.mjls import MJLS
from replicate.theory.mjls_lmi import lmi_closed_loop_norm
from tests.theory.test_hinf import pc_norm


def _random_loop(seed: int, radius: float = 0.6, N: int = 2, n: int = 2, r: int = 1,
                 p: int = 2, feedthrough: bool = False, pi0=None) -> ClosedLoopMJLS:
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(N, n, n))
    A = np.array([a * radius / max(abs(np.linalg.eigvals(a))) for a in A])
    W = rng.normal(size=(N, n, r))
    C = rng.normal(size=(N, p, n))
    D = rng.normal(size=(N, p, r)) if feedthrough else np.zeros((N, p, r))
    P = rng.uniform(0.2, 1.0, size=(N, N))
    return ClosedLoopMJLS(A, W, C, D, P / P.sum(axis=1, keepdims=True), pi0)


def _sigma(ltv, shape):
    return top_singular(lambda w: ltv.adjoint(ltv.forward(w)), shape, maxiter=shape[0])[0]


def _det_gain(cl, n_steps, n_inputs):
    return estimate_gain(MeanSquareProblem(cl, n_steps, n_inputs), [1.0], iterations=3,
                         linear_maxiter=40).gain


def test_exact_expectation_equals_the_sum_over_every_path():
    cl = _random_loop(3, feedthrough=True, pi0=[0.3, 0.7])
    paths, probs = enumerate_paths(cl, 9)
    assert probs.sum() == pytest.approx(1.0)
    exact, brute = MeanSquareProblem(cl, 9, 7), PathEnsemble(cl, paths, probs, 7)
    w = np.random.default_rng(0).normal(size=(7, 1))
    assert np.abs(exact.gram(w) - brute.gram(w)).max() < 1e-10 * np.abs(brute.gram(w)).max()
    assert exact.evaluate(w).gain == pytest.approx(brute.evaluate(w).gain, rel=1e-12)


@pytest.mark.parametrize("seed", [3, 8])
def test_estimator_reaches_the_exact_deterministic_gain_of_a_random_mjls(seed):
    """The estimator (power iteration on the exact expectation) against an oracle built by
    brute force: the largest eigenvalue of the dense Gram E[T^* T] summed over every mode
    path of a random 3-mode, 2-input loop; and below the norm (40) of the coupled Riccati
    equations."""
    cl = _random_loop(seed, N=3, n=3, r=2, pi0=[0.2, 0.3, 0.5])
    T, n_in = 7, 5
    paths, probs = enumerate_paths(cl, T)
    brute = PathEnsemble(cl, paths, probs, n_in)
    eye = np.eye(n_in * 2)
    G = np.column_stack([brute.gram(e.reshape(n_in, 2)).ravel() for e in eye])
    exact = float(np.sqrt(np.linalg.eigvalsh(0.5 * (G + G.T))[-1]))
    est = _det_gain(cl, T, n_in)
    assert est == pytest.approx(exact, rel=1e-6)
    assert est <= closed_loop_norm(cl, rtol=1e-4) * (1 + 1e-4)


@pytest.mark.parametrize("seed", [1, 2])
def test_deterministic_below_adapted_below_the_norm(seed):
    cl = _random_loop(seed)
    norm = closed_loop_norm(cl, rtol=1e-4)  # coupled Riccati equations of the closed loop
    N = len(cl.A)
    lmi = lmi_closed_loop_norm(
        MJLS(A=cl.A, B=np.zeros((N, 2, 1)), W=cl.W, C=cl.C, D=np.zeros((N, 2, 1)), P=cl.P),
        np.zeros((N, 1, 2)))
    assert lmi["gamma"] == pytest.approx(norm, rel=1e-3)  # two independent oracles agree
    for T in (10, 40):
        det, ad = _det_gain(cl, T, T), adapted_gain(cl, T, T)
        assert det <= ad * (1 + 1e-6)
        assert ad <= norm * (1 + 1e-4)
    assert adapted_gain(cl, 150, 150) == pytest.approx(norm, rel=5e-3)  # equality in the limit


def test_deterministic_gain_is_only_a_lower_bound():
    """Two modes that amplify different input directions and swap fast: a disturbance that
    knows the mode does better than any that does not (here by about 10 %)."""
    A = np.array([[[0.5, 0.0], [0.0, 0.1]], [[0.1, 0.0], [0.0, 0.5]]])
    W = np.array([[[1.0], [0.0]], [[0.0], [1.0]]])
    C = np.tile(np.eye(2), (2, 1, 1))
    D = np.zeros((2, 2, 1))
    cl = ClosedLoopMJLS(A, W, C, D, [[0.5, 0.5], [0.5, 0.5]])
    det, ad = _det_gain(cl, 100, 100), adapted_gain(cl, 100, 100)
    norm = closed_loop_norm(cl, rtol=1e-4)
    assert ad == pytest.approx(norm, rel=1e-3)
    assert det < 0.95 * norm


def test_a_known_path_beats_the_chain():
    """Anticipative disturbances (w knows the whole path): the worst path's LTV gain is an
    upper bound of the adapted gain on the same horizon."""
    cl = _random_loop(4)
    T = 8
    paths, _ = enumerate_paths(cl, T)
    worst = max(_sigma(path_ltv(cl, pth, T), (T, 1)) for pth in paths)
    assert worst >= adapted_gain(cl, T, T) * (1 - 1e-6)


def test_one_mode_is_an_lti_system():
    cl = _random_loop(5, N=1, n=3, r=2, p=2)
    norm = pc_norm(cl.A[0], cl.W[0], cl.C[0], cl.D[0], dt=1.0)
    assert closed_loop_norm(cl, rtol=1e-4) == pytest.approx(norm, rel=2e-4)
    assert adapted_gain(cl, 150, 150) == pytest.approx(norm, rel=2e-3)
    det = _det_gain(cl, 150, 150)
    assert 0.98 * norm <= det <= norm * (1 + 1e-9)
    # the same through the generic estimator on the LTI path
    ltv = path_ltv(cl, np.zeros(150, dtype=int), 150)
    assert estimate_gain(GainProblem(ltv, Ts=1.0), [1.0]).gain == pytest.approx(det, rel=1e-3)


def test_closed_loop_of_a_design():
    """u = F x: A + B F and C + D F; the synthesis' gamma bounds the closed-loop norm."""
    from replicate.theory.mjls import synthesize

    s = MJLS(A=[[[1.2]]], B=[[[1.0]]], W=[[[1.0]]], C=[[[1.0], [0.0]]],
             D=[[[0.0], [1.0]]], P=[[1.0]])
    res = synthesize(s, gamma_tol=1e-4)
    cl = closed_loop(s, res.F)
    assert cl.A[0, 0, 0] == pytest.approx(1.2 + res.F[0, 0, 0])
    norm = closed_loop_norm(cl, rtol=1e-4)
    assert norm <= res.gamma * (1 + 1e-4)
    assert norm == pytest.approx(1.56205, rel=2e-3)  # the LMI optimum


def test_bad_mjls_input_is_rejected():
    cl = _random_loop(6)
    with pytest.raises(ValueError, match="n_inputs"):
        MeanSquareProblem(cl, 5, 6)
    with pytest.raises(ValueError, match="n_steps"):
        MeanSquareProblem(cl, 0, 0)
    with pytest.raises(ValueError, match="pi0"):
        cl.with_initial([0.5, 0.6])
    with pytest.raises(ValueError, match="limit"):
        enumerate_paths(cl, 40)
    with pytest.raises(ValueError, match="D = 0"):
        closed_loop_norm(_random_loop(6, feedthrough=True))
