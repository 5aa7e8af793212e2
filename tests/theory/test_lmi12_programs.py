"""LMI (12) as congruence programs: the programs are the Schur complement of (12) as
:func:`replicate.theory.lmi.lmi12` writes it, and they reach the optimum of (12) as
printed, solved by cvxpy (an independent oracle)."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from replicate.arm import model as arm
from replicate.config import load_config
from replicate.controllers import quasi_lpv as qlpv
from replicate.theory import lmi, lmi12_programs, xn_iteration
from tests.conftest import ROOT

CONFIG = load_config(ROOT)
ARM = arm.nominal_parameters()
SEED = 20040601


def small_model(phase: str, L: int = 2):
    p = copy.deepcopy({**CONFIG["quasi_lpv"][phase], "solver": CONFIG["quasi_lpv"]["solver"],
                       "seed": CONFIG["seed"], "L": L})
    spec = qlpv.parse_params(phase, p)
    model, _ = qlpv.build_model(spec, ARM)
    return spec, model, lmi.grid_points(spec.box, spec.L)


def _random_sym(rng, shape):
    a = rng.standard_normal(shape)
    return a + np.swapaxes(a, -1, -2)


@pytest.mark.parametrize("phase", ["AAA", "APA_l"])
def test_programs_are_the_schur_complement_of_lmi12(phase):
    """At random X_i, N_i and mu, each reduced program's F equals the leading block of (12)
    plus mu [B1; 0][B1; 0]' (the Schur complement of its -gamma^2 I block) plus the margin;
    each literal program's F is (12) itself plus the margin."""
    spec, model, grid = small_model(phase)
    pts = model.at(grid)
    rng = np.random.default_rng(SEED)
    M, Q, n = len(model.fbasis), len(model.gbasis), model.n
    Xc = _random_sym(rng, (M, n, n))
    Nc = rng.standard_normal((Q, model.n_pairs, n))
    mu, margin, s = 0.7, 1e-3, n + model.C1.shape[0]
    X, dX = lmi.x_of(pts, Xc)
    N = lmi.n_of(pts, Nc)
    full = lmi.lmi12(model, pts, X, dX, N, 1.0 / mu)  # (K, V, R, s+p, s+p)
    schur = full[..., :s, :s] - full[..., :s, s:] @ np.linalg.inv(full[..., s:, s:]) @ \
        full[..., s:, :s]
    S = full.shape[-1]
    want = {"reduced": schur.reshape(-1, s, s) + margin * np.eye(s),
            "literal": full.reshape(-1, S, S) + margin * np.eye(S)}
    last = {"reduced": mu, "literal": 1.0 / mu}
    for form in lmi12_programs.FORMS:
        prog = lmi12_programs.x_program(model, pts, Nc, spec.x_min, margin, form)
        theta = np.concatenate([Xc[i][np.triu_indices(n)] for i in range(M)] + [[last[form]]])
        got = [g.C + a for g, a in zip(prog.groups, prog.apply(theta), strict=True)]
        np.testing.assert_allclose(got[0], want[form], atol=1e-10)
        np.testing.assert_allclose(got[1], spec.x_min * np.eye(n) - X, atol=1e-12)
        if form == "reduced":
            assert got[2] == pytest.approx(-mu)  # mu >= 0
        assert lmi12_programs.gamma_of(last[form], form) == pytest.approx(mu ** -0.5)
        # N-step: X fixed, the N_i and the last variable free
        nprog = lmi12_programs.n_program(model, pts, Xc, margin, form)
        theta_n = np.concatenate([Nc.reshape(-1), [last[form]]])
        np.testing.assert_allclose(nprog.groups[0].C + nprog.apply(theta_n)[0], want[form],
                                   atol=1e-10)
        # centring: gamma fixed at mu^-1/2, t I added
        cprog = lmi12_programs.centre_program(model, pts, Nc, spec.x_min, 1.0 / mu, form)
        theta_c = theta.copy()
        theta_c[-1] = 0.25
        size = want[form].shape[-1]
        np.testing.assert_allclose(cprog.groups[0].C + cprog.apply(theta_c)[0],
                                   want[form] + (0.25 - margin) * np.eye(size), atol=1e-10)


def literal_lmi12_gamma(model, pts, x_min, margin) -> float:
    """min gamma^2 s.t. (12) <= -margin I and X(rho_k) >= x_min I, N = 0, written with
    :func:`lmi.lmi12` in cvxpy (the printed LMI, not its Schur complement)."""
    import cvxpy as cp

    M, n, q, p = len(model.fbasis), model.n, model.C1.shape[0], model.B1.shape[1]
    Xs = [cp.Variable((n, n), symmetric=True) for _ in range(M)]
    g2 = cp.Variable()
    K = pts.f.shape[0]
    zero = np.zeros((K, n, n))
    F0 = lmi.lmi12(model, pts, zero, np.zeros((K, model.m, n, n)), zero, 0.0)
    size = F0.shape[-1]
    cons = []
    for k in range(K):
        X = sum(pts.f[k, i] * Xs[i] for i in range(M))
        cons.append(X >> x_min * np.eye(n))
        for v in range(pts.Ahat.shape[1]):
            A = pts.Ahat[k, v]
            for r, nu in enumerate(model.rates):
                dX = sum((nu @ pts.df[k, i]) * Xs[i] for i in range(M))
                E = A @ X + X @ A.T - dX
                top = cp.hstack([E, X @ model.C1.T, np.zeros((n, p))])
                mid = cp.hstack([model.C1 @ X, np.zeros((q, q + p))])
                bot = cp.hstack([np.zeros((p, n + q)), -g2 * np.eye(p)])
                F = F0[k, v, r] + cp.vstack([top, mid, bot])
                cons.append(0.5 * (F + F.T) << -margin * np.eye(size))
    prob = cp.Problem(cp.Minimize(g2), cons)
    prob.solve(solver="CLARABEL")
    assert prob.status == "optimal"
    return float(np.sqrt(g2.value))


def _literal_gamma_of_small_model(phase: str, oracle_digest: str) -> float:
    spec, model, grid = small_model(phase)
    return literal_lmi12_gamma(model, model.at(grid), spec.x_min, spec.lmi_margin)


def kept_literal_gamma(phase: str) -> float:
    """:func:`literal_lmi12_gamma` of :func:`small_model` ``(phase)`` (6 s in cvxpy), kept
    between sessions like the tests' designs (tests.designs.cached_call) until the model's
    or the LMI's code, the libraries or this oracle's own source change."""
    import hashlib
    import inspect

    from tests.designs import cached_call

    digest = hashlib.sha256("".join(inspect.getsource(f) for f in (
        small_model, literal_lmi12_gamma, _literal_gamma_of_small_model)).encode()).hexdigest()
    return cached_call(_literal_gamma_of_small_model, phase, digest,
                       modules=(qlpv.__name__, lmi.__name__))


@pytest.mark.solver
def test_reduced_programs_reach_the_optimum_of_lmi12_as_printed():
    spec, model, grid = small_model("APA_l")
    want = kept_literal_gamma("APA_l")
    res = xn_iteration.xn_synthesis(model, grid, x_min=spec.x_min, xn_iterations=0,
                                    centre=False, margin=spec.lmi_margin,
                                    options=spec.solver_options)
    assert res.gamma_opt == pytest.approx(want, rel=1e-5)


@pytest.mark.solver
def test_schur_ipm_and_cvxpy_clarabel_give_the_same_design():
    """The whole X-N iteration (X-step, centring, N-step, second pass) by two routes, each
    on its own form of the programs (reduced / literal): the same X-step optima and the same
    certified gamma; the centred X differ (the centring measure t is on F' or on (12))."""
    spec, model, grid = small_model("APA_l")
    out = {}
    for solver in ("SCHUR_IPM", "CLARABEL"):
        opts = spec.raw["solver_options"][solver]
        out[solver] = xn_iteration.xn_synthesis(
            model, grid, x_min=spec.x_min, xn_iterations=2, solver=solver, options=opts,
            margin=spec.lmi_margin, backoff=spec.backoff, xn_rtol=spec.xn_rtol)
    a, b = out["SCHUR_IPM"], out["CLARABEL"]
    assert xn_iteration.form_for("SCHUR_IPM") == "reduced"
    assert xn_iteration.form_for("CLARABEL") == "literal"
    assert a.gamma_opt == pytest.approx(b.gamma_opt, rel=1e-5)
    assert a.gamma == pytest.approx(b.gamma, rel=1e-5)
    assert a.history[0]["step"] == b.history[0]["step"] == "X"
    assert a.history[0]["gamma"] == pytest.approx(b.history[0]["gamma"], rel=1e-5)
    assert a.margin > 0 and b.margin > 0


@pytest.mark.parametrize("form", ["reduced", "literal"])
def test_both_forms_reach_the_same_x_step_optimum_by_the_schur_method(form):
    spec, model, grid = small_model("AAA")
    pts = model.at(grid)
    from replicate.theory import hsd_ipm

    prog = lmi12_programs.x_program(model, pts, np.zeros((3, 1, 6)), spec.x_min,
                                    spec.lmi_margin, form)
    res = hsd_ipm.solve(prog, **spec.solver_options)
    assert res.status == "optimal"
    gamma = lmi12_programs.gamma_of(res.x[-1], form)
    assert gamma == pytest.approx(kept_literal_gamma("AAA"), rel=1e-5)
