"""Tests of the robot-agnostic MJLS H-infinity solver, replicate.theory.mjls.

Independent oracles: closed forms of scalar examples, scipy's LQ DARE, the printed formulas
of Section VII-B, the Kronecker matrix of the operator L against its batched (Arnoldi,
reduced dense) evaluations and power iteration. The LMI cross-checks are in
tests/theory/test_mjls_lmi.py; the arm's 24-mode model in tests/controllers/test_markov.py.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from scipy.linalg import solve_discrete_are

from replicate.core.errors import ConfigError, SynthesisError
from replicate.theory import mjls


def random_mjls(seed=3, N=3, n=3, m=2, r=2, cross=True):
    """A small random MJLS (seeded) with D'D = I and, optionally, C'D != 0."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(N, n, n))
    A *= 1.1 / np.abs(np.linalg.eigvals(A)).max(axis=1)[:, None, None]  # unstable modes
    B = rng.normal(size=(N, n, m))
    W = 0.5 * rng.normal(size=(N, n, r))
    Cx = rng.normal(size=(N, n, n))
    Cu = rng.normal(size=(N, m, n)) if cross else np.zeros((N, m, n))
    C = np.concatenate((Cx, Cu), axis=1)
    D = np.concatenate((np.zeros((N, n, m)), np.tile(np.eye(m), (N, 1, 1))), axis=1)
    P = rng.uniform(0.1, 1.0, size=(N, N))
    P /= P.sum(axis=1, keepdims=True)
    return mjls.MJLS(A=A, B=B, W=W, C=C, D=D, P=P)


def scalar_mjls(a, P=None):
    """``x+ = a_i x + u + w``, ``z = [x; u]``; one mode per entry of ``a``."""
    a = np.atleast_1d(np.asarray(a, dtype=float))
    N = a.size
    return mjls.MJLS(A=a.reshape(N, 1, 1), B=np.ones((N, 1, 1)), W=np.ones((N, 1, 1)),
                     C=np.tile([[[1.0], [0.0]]], (N, 1, 1)),
                     D=np.tile([[[0.0], [1.0]]], (N, 1, 1)),
                     P=np.eye(N) if P is None else P)


# --- the MJLS container ---------------------------------------------------------------------
def test_mjls_shapes_and_checks():
    s = random_mjls(N=3, n=4, m=2, r=3)
    assert (s.N, s.n) == (3, 4)
    assert s.A.dtype == float and s.P.shape == (3, 3)
    good = {k: getattr(s, k) for k in "ABWCDP"}
    cases = [
        ({"A": s.A[:, :, :3]}, "A must have shape (N, n, n)"),
        ({"B": s.B[:2]}, "B must have shape (N=3"),
        ({"W": s.W[:, :3]}, "B, W need n rows and C n columns"),
        ({"C": s.C[:, :, :3]}, "B, W need n rows and C n columns"),
        ({"D": s.D[:, :, :1]}, "D must have shape (N, 6, 2)"),
        ({"C": np.where(s.C > 0.5, np.nan, s.C)}, "C holds non-finite entries"),
    ]
    for change, match in cases:
        with pytest.raises(ValueError, match=re.escape(f"MJLS: {match}")):
            mjls.MJLS(**{**good, **change})
    bad_P = s.P.copy()
    bad_P[1, 1] += 0.1
    with pytest.raises(ConfigError, match=r"config key 'MJLS\.P' row 2 = .*each row sums to 1"):
        mjls.MJLS(**{**good, "P": bad_P})
    with pytest.raises(ConfigError, match=re.escape("'MJLS.P' = [2, 2]: rule 'a 3x3 matrix")):
        mjls.MJLS(**{**good, "P": np.eye(2)})


# --- scalar examples: closed forms ----------------------------------------------------------
@pytest.mark.parametrize("a", [0.0, 0.5, 1.2, -2.0])
def test_scalar_example_has_gamma_sqrt_1_plus_a2(a):
    """For ``x+ = a x + u + w``, ``z = [x; u]``: ``gamma* = sqrt(1 + a^2)``, F = -a, X = 1 + a^2.

    (The Riccati ``X = 1 + a^2 / (1/X + 1 - 1/gamma^2)`` meets condition i) ``X < gamma^2``
    exactly when ``gamma^2 > 1 + a^2``; at the optimum ``a + F = 0``: deadbeat.)
    """
    s = scalar_mjls(a)
    g_star = math.sqrt(1 + a * a)
    res = mjls.synthesize(s, gamma_tol=1e-6)
    assert res.info.extra["gamma_lower"] <= g_star <= res.gamma
    assert res.gamma <= g_star * (1 + 2e-6)
    np.testing.assert_allclose(res.F[0, 0, 0], -a, atol=1e-5)
    np.testing.assert_allclose(res.X[0, 0, 0], 1 + a * a, rtol=1e-5)
    # scalar, one mode: r_sigma(L) = Acl^2 with Acl = a + F + G / gamma (worst-case w)
    acl = a + res.F[0, 0, 0] + res.G[0, 0, 0] / res.gamma
    assert res.rho_L == pytest.approx(acl**2, rel=1e-9, abs=1e-15) and res.rho_L < 1
    # the Riccati conditions straddle the closed form
    assert mjls.coupled_riccati(s, g_star * (1 + 1e-3)).feasible
    below = mjls.coupled_riccati(s, g_star * (1 - 1e-3))
    assert below.status == "condition_i"


def test_scalar_two_mode_operator_L_is_diag_a2_times_P():
    """Scalar modes: ``L_i(V) = a_i^2 sum_j p_ij V_j``, the matrix ``diag(a^2) P``."""
    a = np.array([1.3, 0.4, -0.8])
    P = np.array([[0.2, 0.5, 0.3], [0.6, 0.1, 0.3], [0.0, 0.5, 0.5]])
    Acl = a.reshape(3, 1, 1)
    M = np.diag(a**2) @ P
    np.testing.assert_allclose(mjls.operator_L_matrix(Acl, P), M, rtol=1e-15)
    rho = float(np.abs(np.linalg.eigvals(M)).max())
    for method in ("arnoldi", "dense", "kronecker"):
        assert mjls.spectral_radius_L(Acl, P, method=method) == pytest.approx(rho, rel=1e-12)
    assert rho < 1 and mjls.mean_square_stable(Acl, P)  # mode 1 alone is unstable
    assert not mjls.mean_square_stable(1.01 * Acl / math.sqrt(rho), P)
    # deterministic alternation: r_sigma(L) = |a1 a2|
    alt = np.array([[0.0, 1.0], [1.0, 0.0]])
    for pair, stable in (((2.0, 0.4), True), ((2.0, 0.6), False)):
        A2 = np.array(pair).reshape(2, 1, 1)
        assert mjls.spectral_radius_L(A2, alt) == pytest.approx(abs(pair[0] * pair[1]))
        assert mjls.mean_square_stable(A2, alt) is stable


def test_stable_modes_can_switch_to_an_unstable_mjls():
    """Two Schur-stable modes alternating deterministically: r_sigma(L) = r(A2 A1) > 1."""
    A1 = np.array([[0.5, 2.0], [0.0, 0.5]])
    A2 = np.array([[0.5, 0.0], [2.0, 0.5]])
    Acl = np.array([A1, A2])
    P = np.array([[0.0, 1.0], [1.0, 0.0]])
    r = float(np.abs(np.linalg.eigvals(A2 @ A1)).max())
    assert r > 1
    assert mjls.spectral_radius_L(Acl, P) == pytest.approx(r, rel=1e-10)
    assert not mjls.mean_square_stable(Acl, P)
    scale = 1 / math.sqrt(1.05 * r)  # r_sigma of the scaled loop: 1 / 1.05
    assert mjls.spectral_radius_L(scale * Acl, P) == pytest.approx(1 / 1.05, rel=1e-10)
    assert mjls.mean_square_stable(scale * Acl, P)


# --- coupled Riccati vs independent checks ------------------------------------------------
def test_single_mode_large_gamma_is_the_lq_dare():
    s = random_mjls(seed=5, N=1)
    out = mjls.coupled_riccati(s, 1e7, tol=1e-13)
    assert out.feasible
    Q = s.C[0].T @ s.C[0]
    R = s.D[0].T @ s.D[0]
    S = s.C[0].T @ s.D[0]
    X = solve_discrete_are(s.A[0], s.B[0], Q, R, s=S)
    np.testing.assert_allclose(out.X[0], X, rtol=1e-6)
    F = -np.linalg.solve(R + s.B[0].T @ X @ s.B[0], s.B[0].T @ X @ s.A[0] + S.T)
    np.testing.assert_allclose(out.F[0], F, rtol=1e-5, atol=1e-8)


def test_solution_satisfies_the_printed_formulas():
    """With C'D = 0, D'D = I: F, G and X of Section VII-B, conditions i)-iii)."""
    s = random_mjls(seed=11, cross=False)
    res = mjls.synthesize(s, gamma_max=1e3)
    g = res.gamma
    E = np.einsum("ij,jab->iab", s.P, res.X)
    for i in range(s.N):
        A, B, W, Ei = s.A[i], s.B[i], s.W[i], E[i]
        Q = s.C[i].T @ s.C[i]
        F, G = res.F[i], res.G[i]
        I_r = np.eye(W.shape[1])
        F_p = -np.linalg.solve(np.eye(B.shape[1]) + B.T @ Ei @ B, B.T @ Ei @ (A + W @ G / g))
        G_p = np.linalg.solve(I_r - W.T @ Ei @ W / g**2, W.T @ Ei @ (A + B @ F) / g)
        np.testing.assert_allclose(F, F_p, rtol=1e-7, atol=1e-9)
        np.testing.assert_allclose(G, G_p, rtol=1e-7, atol=1e-9)
        Acl = A + B @ F + W @ G / g
        X_p = Q + F.T @ F - G.T @ G + Acl.T @ Ei @ Acl
        np.testing.assert_allclose(res.X[i], X_p, rtol=1e-8, atol=1e-8)
        assert np.linalg.eigvalsh(I_r - W.T @ Ei @ W / g**2).min() > 0  # condition i)
    assert res.rho_L < 1  # condition iii)
    assert res.cond_i_margin > 0
    assert min(np.linalg.eigvalsh(res.X).min(axis=1)) > -1e-9


def test_bad_gamma_is_rejected():
    s = scalar_mjls(1.2)
    for g in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ValueError, match="must be a finite number > 0"):
            mjls.coupled_riccati(s, g)


def test_dead_inputs_get_zero_gain():
    """An input with D_i n = 0 and B_i n = 0 is removed: same gamma, gain exactly 0."""
    base = random_mjls(seed=3, N=3, n=3, m=2)
    N, n = base.N, base.n
    # a third input that moves the state and is weighted (its own row of z) in mode 1 only
    B = np.concatenate((base.B, np.zeros((N, n, 1))), axis=2)
    B[0, :, 2] = 1.0
    D = np.concatenate((base.D, np.zeros((N, base.D.shape[1], 1))), axis=2)
    D = np.concatenate((D, np.zeros((N, 1, 3))), axis=1)
    D[0, -1, 2] = 1.0
    C = np.concatenate((base.C, np.zeros((N, 1, n))), axis=1)
    ext = mjls.MJLS(A=base.A, B=B, W=base.W, C=C, D=D, P=base.P)
    res = mjls.synthesize(ext, gamma_max=1e3, gamma_tol=1e-3)
    assert res.info.extra["dead_inputs_per_mode"] == [0, 1, 1]
    np.testing.assert_array_equal(res.F[1:, 2, :], 0.0)
    out = mjls.coupled_riccati(ext, 2 * res.gamma)
    assert out.feasible and np.all(out.F[1:, 2, :] == 0.0)
    # weighting the dead input too (D'D regular everywhere) gives the same design
    D_w = D.copy()
    D_w[1:, -1, 2] = 1.0
    reg = mjls.MJLS(A=base.A, B=B, W=base.W, C=C, D=D_w, P=base.P)
    res_w = mjls.synthesize(reg, gamma_max=1e3, gamma_tol=1e-3)
    assert res_w.info.extra["dead_inputs_per_mode"] == [0, 0, 0]
    assert res_w.gamma == pytest.approx(res.gamma, rel=1e-12)
    np.testing.assert_allclose(res_w.F, res.F, atol=1e-8)
    # an unweighted input that moves the state is rejected, naming the mode
    B_bad = B.copy()
    B_bad[2, 0, 2] = 0.3
    bad = mjls.MJLS(A=base.A, B=B_bad, W=base.W, C=C, D=D, P=base.P)
    with pytest.raises(ValueError, match="mode 3: D_i'D_i is singular"):
        mjls.coupled_riccati(bad, 2.0)


# --- the operator L and mean-square stability ----------------------------------------------
def test_operator_L_representations_agree():
    s = random_mjls(seed=7, N=4, n=5)  # N n^2 = 100 > 64: the Arnoldi path runs
    out = mjls.coupled_riccati(s, 50.0)
    assert out.feasible
    Acl = out.Acl
    M = mjls.operator_L_matrix(Acl, s.P)
    assert M.shape == (s.N * s.n**2,) * 2
    rng = np.random.default_rng(0)
    V = rng.normal(size=(s.N, s.n, s.n))
    LV = np.array([Acl[i].T @ sum(s.P[i, j] * V[j] for j in range(s.N)) @ Acl[i]
                   for i in range(s.N)])
    np.testing.assert_allclose(M @ V.ravel(), LV.ravel(), rtol=1e-12, atol=1e-12)
    rho_k = mjls.spectral_radius_L(Acl, s.P, method="kronecker")
    assert mjls.spectral_radius_L(Acl, s.P) == pytest.approx(rho_k, rel=1e-8)
    assert mjls.spectral_radius_L(Acl, s.P, method="arnoldi") == pytest.approx(rho_k, rel=1e-8)
    assert mjls.spectral_radius_L(Acl, s.P, method="dense") == pytest.approx(rho_k, rel=1e-8)
    # power iteration on PSD matrices: ||L^k(I)||^(1/k) -> rho
    W = np.tile(np.eye(s.n), (s.N, 1, 1))
    logn = 0.0
    for _ in range(400):
        W = np.array([Acl[i].T @ sum(s.P[i, j] * W[j] for j in range(s.N)) @ Acl[i]
                      for i in range(s.N)])
        nrm = np.abs(W).max()
        logn += math.log(nrm)
        W /= nrm
    assert math.exp(logn / 400) == pytest.approx(rho_k, rel=2e-2)
    assert rho_k < 1 and mjls.mean_square_stable(Acl, s.P)
    scale = 1.02 / math.sqrt(rho_k)  # r_sigma(L) of the scaled loop is 1.02^2 > 1
    assert not mjls.mean_square_stable(scale * Acl, s.P)
    with pytest.raises(ValueError, match="method = 'eig'"):
        mjls.spectral_radius_L(Acl, s.P, method="eig")


def test_reduced_L_drops_zero_columns_but_keeps_the_spectral_radius():
    """Zero columns of Acl_i (the arm's zero padding) shrink the dense matrix, not r_sigma."""
    s = random_mjls(seed=2, N=3, n=4)
    Acl = np.array(s.A) * 0.6
    Acl[0][:, 3] = 0.0
    Acl[2][:, [0, 2]] = 0.0
    rho_k = mjls.spectral_radius_L(Acl, s.P, method="kronecker")
    M = mjls._reduced_L(Acl, s.P)
    assert M.shape == (6 + 10 + 3,) * 2  # sum_i n_i (n_i + 1) / 2 with n_i = 3, 4, 2
    assert float(np.abs(np.linalg.eigvals(M)).max()) == pytest.approx(rho_k, rel=1e-10)
    assert mjls.spectral_radius_L(Acl, s.P, method="dense") == pytest.approx(rho_k, rel=1e-10)
    assert mjls.spectral_radius_L(np.zeros((2, 3, 3)), np.eye(2), method="dense") == 0.0


# --- the bisection --------------------------------------------------------------------------
def test_bisection_brackets_the_optimum():
    s = random_mjls(seed=3)
    tol = 0.005
    res = mjls.synthesize(s, gamma_tol=tol, gamma_max=1e3)
    lo, hi = res.info.extra["gamma_lower"], res.gamma
    assert 0 < lo < hi and hi - lo <= tol * hi
    assert not mjls.coupled_riccati(s, lo).feasible
    again = mjls.coupled_riccati(s, hi)
    assert again.feasible
    np.testing.assert_allclose(again.F, res.F, rtol=1e-6, atol=1e-8)
    assert res.rho_L == pytest.approx(mjls.spectral_radius_L(again.Acl, s.P), rel=1e-6)
    assert res.rho_L < 1 and res.cond_i_margin > 0
    info = res.info
    assert info.status == "optimal" and info.iterations > 0
    assert info.extra["bisection_steps"] == len(res.history)
    assert res.history[0] == {"gamma": 1e3, "status": "converged",
                              "iterations": res.history[0]["iterations"]}
    assert {h["gamma"] for h in res.history if h["status"] == "converged"} >= {hi}
    assert info.extra["gamma_tol"] == tol and info.extra["gamma_max"] == 1e3
    # a tighter tolerance only narrows the bracket
    fine = mjls.synthesize(s, gamma_tol=tol / 10, gamma_max=1e3)
    assert lo <= fine.info.extra["gamma_lower"] < fine.gamma <= hi


def test_synthesis_errors_carry_status_gamma_settings():
    s = scalar_mjls(1.2)
    with pytest.raises(SynthesisError, match=r"'condition_i'.*gamma = gamma_max = 0\.5.*settings"):
        mjls.synthesize(s, gamma_max=0.5)
    with pytest.raises(SynthesisError, match=r"'max_iter' after 3 iterations.*'max_iter': 3"):
        mjls.synthesize(random_mjls(seed=3), max_iter=3)
