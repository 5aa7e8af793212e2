"""Tests of the LMI cross-checks, replicate.theory.mjls_lmi, and of the coupled-Riccati
design against them (the LMI is the independent oracle of gamma).

The arm's LMI checks (24 modes) are in tests/controllers/test_markov.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from replicate.core.errors import LMIInaccurateError, SynthesisError
from replicate.theory import mjls
from replicate.theory.mjls_lmi import (
    bounded_real_margin,
    check_symmetry,
    lmi_closed_loop_norm,
    lmi_synthesis,
    lump,
)
from tests.theory.test_mjls import random_mjls, scalar_mjls


# --- closed forms -----------------------------------------------------------------------------
@pytest.mark.parametrize("a", [0.5, 1.2, -2.0])
def test_scalar_lmi_optimum_is_sqrt_1_plus_a2(a):
    s = scalar_mjls(a)
    g_star = math.sqrt(1 + a * a)
    lmi = lmi_synthesis(s)
    assert lmi["feasible"], lmi["status"]
    assert lmi["gamma"] == pytest.approx(g_star, rel=1e-5)
    assert lmi["F"].shape == (1, 1, 1)
    assert lmi["solve_time_s"] >= 0 and lmi["setup_time_s"] >= 0
    # at a fixed gamma: feasible above the optimum, infeasible below
    above = lmi_synthesis(s, gamma=g_star * 1.01)
    assert above["feasible"] and above["gamma"] == g_star * 1.01
    assert abs(a + above["F"][0, 0, 0]) < 1  # the LMI gain stabilizes
    below = lmi_synthesis(s, gamma=g_star * 0.99)
    assert not below["feasible"] and below["F"] is None


@pytest.mark.parametrize(("a", "f"), [(1.2, -1.2), (1.2, -0.7), (0.5, 0.0), (-2.0, 1.5)])
def test_scalar_closed_loop_norm_closed_form(a, f):
    """``x+ = (a + f) x + w``, ``z = [x; f x]``: norm ``sqrt(1 + f^2) / (1 - |a + f|)``."""
    s = scalar_mjls(a)
    cl = lmi_closed_loop_norm(s, [[[f]]])
    assert cl["gamma"] is not None, cl["status"]
    assert cl["gamma"] == pytest.approx(math.sqrt(1 + f * f) / (1 - abs(a + f)), rel=1e-5)


def test_closed_loop_norm_of_an_unstable_loop_is_none():
    cl = lmi_closed_loop_norm(scalar_mjls(1.2), [[[0.0]]])  # x+ = 1.2 x + w
    assert cl["gamma"] is None and cl["status"] != "optimal"


# --- the coupled Riccati against the LMI --------------------------------------------------
@pytest.mark.parametrize(("seed", "cross"), [(3, True), (5, True), (6, True), (1, False)])
def test_riccati_gamma_agrees_with_lmi_on_random_mjls(seed, cross):
    s = random_mjls(seed=seed, cross=cross)
    tol = 0.005
    res = mjls.synthesize(s, gamma_tol=tol, gamma_max=1e3)
    lmi = lmi_synthesis(s)
    assert lmi["feasible"], lmi["status"]
    g_lmi = lmi["gamma"]
    # the bisection brackets the true optimum: lo infeasible, hi feasible
    assert res.info.extra["gamma_lower"] <= g_lmi * (1 + 1e-4)
    assert g_lmi <= res.gamma * (1 + 1e-4)
    assert res.gamma <= g_lmi * (1 + tol) * (1 + 1e-4)
    # the Riccati gain achieves gamma (bounded-real lemma on the closed loop) ...
    cl = lmi_closed_loop_norm(s, res.F)
    assert cl["gamma"] is not None, cl["status"]
    assert g_lmi * (1 - 1e-3) <= cl["gamma"] <= res.gamma * (1 + 1e-5)
    # ... and slightly below the LMI optimum the Riccati conditions fail
    below = mjls.coupled_riccati(s, g_lmi * (1 - 0.003))
    assert not below.feasible
    assert below.status in ("condition_i", "max_iter", "not_stabilizing", "diverged")
    # the LMI's own gain achieves its gamma too
    cl_lmi = lmi_closed_loop_norm(s, lmi["F"])
    assert cl_lmi["gamma"] is not None
    assert cl_lmi["gamma"] <= g_lmi * (1 + 1e-3)



# --- symmetry reduction, after-check of inaccurate results ---------------------------------
def _doubled(seed=5):
    """A random 2-mode MJLS with each mode duplicated (4 modes) and a chain that treats the
    copies alike: the swap of the copies is a symmetry."""
    s = random_mjls(seed=seed, N=2, cross=True)
    idx = [0, 0, 1, 1]
    P = np.array([[0.3, 0.2, 0.4, 0.1], [0.2, 0.3, 0.1, 0.4],
                  [0.25, 0.05, 0.5, 0.2], [0.05, 0.25, 0.2, 0.5]])
    return mjls.MJLS(A=s.A[idx], B=s.B[idx], W=s.W[idx], C=s.C[idx], D=s.D[idx], P=P)


def test_lumped_lmi_equals_the_full_lmi():
    """The symmetry reduction keeps the optimum (the full LMI is the oracle)."""
    s = _doubled()
    swap = [1, 0, 3, 2]
    full = lmi_synthesis(s)
    red = lmi_synthesis(s, symmetries=[swap])
    assert full["feasible"] and red["feasible"] and red["modes_solved"] == 2
    assert red["gamma"] == pytest.approx(full["gamma"], rel=1e-5)
    # the expanded gain is the same on both copies and achieves the optimum on the full MJLS
    np.testing.assert_allclose(red["F"][0], red["F"][1], atol=1e-12)
    cl = lmi_closed_loop_norm(s, red["F"])
    assert cl["gamma"] <= red["gamma"] * (1 + 1e-4)
    small, orbit = lump(s, [swap])
    assert orbit.tolist() == [0, 0, 1, 1]
    np.testing.assert_allclose(small.P, [[0.5, 0.5], [0.3, 0.7]], atol=1e-15)


def test_check_symmetry_rejects_what_is_not_one():
    s = _doubled()
    with pytest.raises(ValueError, match="mode 1 and mode 3 have different A"):
        check_symmetry(s, [2, 3, 0, 1])
    P = s.P.copy()
    P[0] = [0.4, 0.1, 0.4, 0.1]
    bad = mjls.MJLS(A=s.A, B=s.B, W=s.W, C=s.C, D=s.D, P=P)
    with pytest.raises(ValueError, match="transition matrix is not invariant"):
        check_symmetry(bad, [1, 0, 3, 2])
    with pytest.raises(ValueError, match="not a permutation"):
        check_symmetry(s, [0, 0, 1, 2])


def test_bounded_real_margin_is_the_closed_loop_norm_test():
    """Positive above the closed-loop norm with the LMI's certificate, negative below it
    for any P (scalar closed form: sqrt(1 + f^2) / (1 - |a + f|))."""
    s = scalar_mjls(1.2)
    f = -0.7
    norm = math.sqrt(1 + f * f) / (1 - abs(1.2 + f))
    res = lmi_synthesis(s, gamma=norm * 1.01)
    assert res["feasible"] and res["margin"] > 0
    for p in (0.5, 2.0, 10.0, 100.0):
        assert bounded_real_margin(s, [[[f]]], [[[p]]], norm * 0.99) < 0


def test_inaccurate_result_is_checked_and_rejected(monkeypatch):
    """A solution the solver calls ``optimal_inaccurate`` is kept only if its certificate
    passes the numpy check; a corrupted one raises LMIInaccurateError."""
    import replicate.theory.mjls_lmi as ml

    s = random_mjls(seed=3)
    real = ml._solve_quietly

    def inaccurate(corrupt):
        def solve(prob, solver, options=None):
            real(prob, solver, options)
            x = prob.variables()[0]
            if corrupt:
                x.value = x.value * np.where(np.arange(x.size) == x.size - 1, 0.5, 1.0)
            prob._status = "optimal_inaccurate"
        return solve

    monkeypatch.setattr(ml, "_solve_quietly", inaccurate(False))
    ok = ml.lmi_synthesis(s)
    assert ok["status"] == "optimal_inaccurate" and ok["margin"] > 0
    monkeypatch.setattr(ml, "_solve_quietly", inaccurate(True))  # gamma^2 halved
    with pytest.raises(LMIInaccurateError, match="optimal_inaccurate.*bounded-real check"):
        ml.lmi_synthesis(s)
    assert issubclass(LMIInaccurateError, SynthesisError)


def test_gamma_is_proportional_to_the_disturbance_scale():
    """W -> s W scales gamma_min by s with the same controller (the W-scale account)."""
    s = random_mjls(seed=6)
    base = mjls.synthesize(s, gamma_tol=1e-4)
    scaled = mjls.synthesize(mjls.MJLS(A=s.A, B=s.B, W=7.0 * s.W, C=s.C, D=s.D, P=s.P),
                             gamma_tol=1e-4)
    assert scaled.gamma == pytest.approx(7.0 * base.gamma, rel=2e-4)
    np.testing.assert_allclose(scaled.F, base.F, rtol=1e-2, atol=1e-3)
