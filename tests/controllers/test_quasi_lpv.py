"""Tests of the quasi-LPV H-infinity synthesis (Section IV) and its controller.

The LMI machinery is checked against an independent H-infinity Riccati computation, the
paper's designs are run on a coarse grid (L = 3) to keep the file fast.
"""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
from scipy.linalg import schur

from replicate.arm import model as arm
from replicate.arm.partition import PARTITIONS, reduced_dynamics
from replicate.cli import main as cli_main
from replicate.config import load_config
from replicate.controllers import quasi_lpv as qlpv
from replicate.core.errors import SynthesisError
from replicate.core.io import load_gains, read_gains, write_gains
from replicate.simulation.simulate import ReferenceSample
from replicate.theory import lmi, xn_iteration
from tests.conftest import ROOT
from tests.designs import quasi_lpv_synthesis

CONFIG = load_config(ROOT)  # validated, with the schema's defaults (as the workflow passes it)
SEED = 20040601
ARM = arm.nominal_parameters()  # Table I
ARM_FILE = ROOT / "data" / "uarm2_parameters.csv"
CLARABEL = CONFIG["quasi_lpv"]["AAA"]["solver_options"]["CLARABEL"]
SCHUR = CONFIG["quasi_lpv"]["AAA"]["solver_options"]["SCHUR_IPM"]
SOLVER_OPTIONS = {"SCHUR_IPM": SCHUR, "CLARABEL": CLARABEL, "CLARABEL_DIRECT": CLARABEL,
                  "SCS": CONFIG["quasi_lpv"]["AAA"]["solver_options"]["SCS"]}


def phase_params(phase: str, **over) -> dict:
    """The complete parameters of a design: the phase's config slice plus solver and seed."""
    p = copy.deepcopy({**CONFIG["quasi_lpv"][phase], "solver": CONFIG["quasi_lpv"]["solver"],
                       "seed": CONFIG["seed"]})
    p.update(over)
    return p


def lti_model(A, B1, B2, C1):
    """A one-parameter 'LPV' model whose A does not depend on rho, no rate term."""
    A = np.asarray(A, float)
    n = A.shape[0]
    B2 = np.asarray(B2, float)
    return lmi.LPVModel(
        A_of=lambda r: A[None], B1=B1, B2=B2, C1=C1, C2=np.zeros((B2.shape[1], n)),
        box=[[-1.0, 1.0]], rate_lower=[0.0], rate_upper=[0.0],
        fbasis=lmi.Basis(("one",), 1), gbasis=lmi.Basis(("one",), 1),
    )


def riccati_gamma(A, B1, B2, C1, lo=1e-2, hi=1e2, tol=1e-9):
    """Infimum of gamma for H-infinity state feedback with z = [C1 x; u] by bisection on the
    Hamiltonian of A'P + PA + P(B1B1'/g^2 - B2B2')P + C1'C1 = 0 (stabilising P > 0)."""
    n = A.shape[0]

    def ok(g):
        H = np.block([[A, B1 @ B1.T / g**2 - B2 @ B2.T], [-C1.T @ C1, -A.T]])
        if np.min(np.abs(np.linalg.eigvals(H).real)) < 1e-10:
            return False
        _, Z, sdim = schur(H, sort="lhp")
        if sdim != n:
            return False
        P = Z[n:, :n] @ np.linalg.inv(Z[:n, :n])
        P = 0.5 * (P + P.T)
        return bool(np.linalg.eigvalsh(P).min() > 0)

    assert ok(hi) and not ok(lo)
    while hi / lo - 1 > tol:
        mid = np.sqrt(lo * hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi


# ------------------------------------------------------------------ LMI assembly
@pytest.mark.parametrize("solver", ["SCHUR_IPM", "CLARABEL"])
def test_lmi_optimum_matches_hinf_riccati_bound(solver):
    """Constant A, constant X, no rate term: min gamma of LMI (12) = H-inf ARE bound."""
    A = np.array([[0.0, 1.0], [-1.0, -0.2]])
    B1 = np.array([[1.0], [0.5]])
    B2 = np.array([[0.0], [1.0]])  # B1 != B2: the bound is finite and > 1 here
    C1 = np.eye(2)
    g_are = riccati_gamma(A, B1, B2, C1)
    m = lti_model(A, B1, B2, C1)
    res = xn_iteration.xn_synthesis(m, lmi.grid_points(m.box, 2), x_min=1e-6, xn_iterations=0,
                                    margin=0.0, backoff=0.01, solver=solver,
                                    options=SOLVER_OPTIONS[solver])
    assert 1.0 < g_are < 10.0
    assert res.gamma_opt == pytest.approx(g_are, rel=2e-4)
    # the centred solution is a certificate of (12) at the backed-off level, and its gain
    # is a stabilising H-infinity state feedback
    assert res.gamma == pytest.approx(1.01 * res.gamma_opt)
    cert = lmi.certificate(m, np.zeros((1, 1)), res.Xc, None, res.gamma)
    assert cert.passed and cert.max_eig < 0
    K = m.gain(res.Xc[0])
    assert np.linalg.eigvals(A - B2 @ K).real.max() < 0


def test_literal_reading_infimum_is_one_only_with_unbounded_gain():
    """B1 = B2 (w and u share a channel): gamma -> 1 as the gain bound grows, never below."""
    A = np.array([[0.0, 0.0], [1.0, 0.0]])  # double integrator x = [dq~; q~]
    B = np.array([[1.0], [0.0]])
    m = lti_model(A, B, B, np.eye(2))
    grid = lmi.grid_points(m.box, 2)
    gammas = []
    for k_max in (5.0, 50.0, 5000.0):
        r = xn_iteration.xn_synthesis(m, grid, x_min=1.0 / k_max, xn_iterations=0, centre=False,
                                      options=SCHUR)
        gammas.append(r.gamma)
    assert gammas[0] > gammas[1] > gammas[2] > 1.0 - 1e-6
    assert gammas[2] < 1.001 and gammas[0] > 1.05


@pytest.mark.parametrize("solver", ["SCHUR_IPM", "CLARABEL", "CLARABEL_DIRECT", "SCS"])
def test_infeasible_problem_raises_synthesis_error(solver):
    # unstable A, B2 = 0: the (1,1) block 2X of (12) cannot be negative for X >= I
    m = lti_model([[1.0]], [[1.0]], [[0.0]], [[1.0]])
    with pytest.raises(SynthesisError, match=rf"solver {solver} returned status "
                                             r"'[a-z_]*infeasible"):
        xn_iteration.xn_synthesis(m, lmi.grid_points(m.box, 2), x_min=1.0, xn_iterations=0,
                                  centre=False, solver=solver, options=SOLVER_OPTIONS[solver])


# ------------------------------------------------------------------ bases and N(rho)
def test_basis_values_gradients_and_dX():
    b, dropped = lmi.Basis.from_names(["one", "cos_rho1", "sin_rho2", "cos_rho1"], 2)
    assert b.names == ("one", "cos_rho1", "sin_rho2") and dropped == ["cos_rho1"]
    rng = np.random.default_rng(SEED)
    rho = rng.uniform(-0.5, 0.5, (5, 2))
    assert np.allclose(b.values(rho), np.c_[np.ones(5), np.cos(rho[:, 0]), np.sin(rho[:, 1])])
    h = 1e-6
    for d in range(2):
        e = np.zeros(2)
        e[d] = h
        fd = (b.values(rho + e) - b.values(rho - e)) / (2 * h)
        assert np.allclose(b.gradients(rho)[:, :, d], fd, atol=1e-8)
    # dX/drho from the coefficients equals the finite difference of X(rho)
    m = lmi.LPVModel(A_of=lambda r: np.zeros((1, 2, 2)), B1=np.ones((2, 1)),
                     B2=np.ones((2, 1)), C1=np.eye(2), C2=np.zeros((1, 2)),
                     box=[[-1, 1], [-1, 1]], rate_lower=[-1, -1], rate_upper=[1, 1],
                     fbasis=b, gbasis=b)
    Xc = rng.standard_normal((3, 2, 2))
    Xc = Xc + np.swapaxes(Xc, 1, 2)
    X, dX = lmi.x_of(m.at(rho), Xc)
    for d in range(2):
        e = np.zeros(2)
        e[d] = h
        fd = (lmi.x_of(m.at(rho + e), Xc)[0] - lmi.x_of(m.at(rho - e), Xc)[0]) / (2 * h)
        assert np.allclose(dX[:, d], fd, atol=1e-7)
    with pytest.raises(ValueError, match="rho index"):
        lmi.Basis(("cos_rho3",), 2)
    with pytest.raises(ValueError, match="unknown"):
        lmi.Basis(("tan_rho1",), 1)


@pytest.mark.parametrize("phase", ["AAA", "APA_u", "APA_l"])
def test_N_of_rho_annihilates_the_state(phase):
    spec = qlpv.parse_params(phase, phase_params(phase))
    model, _ = qlpv.build_model(spec, ARM)
    rng = np.random.default_rng(SEED)
    x = rng.standard_normal((50, model.n))
    rho = x[:, list(model.sched_state)]  # rho is part of the state (6)
    Nc = rng.standard_normal((len(model.gbasis), model.n_pairs, model.n))
    N = lmi.n_of(model.at(rho), Nc)
    assert model.n_pairs == 1
    assert np.abs(np.einsum("kab,kb->ka", N, x)).max() < 1e-12
    assert np.abs(N).max() > 0.1  # and N is not trivially zero


def test_rate_vertices_and_grid():
    v = lmi.rate_vertices([-1, -2, -3], [1, 2, 3])
    assert v.shape == (8, 3) and len({tuple(r) for r in v}) == 8
    g = lmi.grid_points([[-1, 1], [0, 4]], 5)
    assert g.shape == (25, 2) and {0.0, 4.0} <= set(g[:, 1])
    with pytest.raises(ValueError, match="L = 1"):
        lmi.grid_points([[-1, 1]], 1)


# ------------------------------------------------------------------ paper designs
@pytest.fixture(scope="module")
def coarse_results():
    """The SynthesisResult of the paper's designs on a coarse grid (L = 3), each design made
    once per set of inputs and sources (tests/designs.py)."""
    return {ph: quasi_lpv_synthesis(ph, phase_params(ph, L=3), ARM) for ph in ("AAA", "APA_l")}


@pytest.fixture(scope="module")
def coarse_designs(coarse_results):
    return {ph: r.design for ph, r in coarse_results.items()}


def _write(res, path):
    """Write a SynthesisResult as the synthesis command does."""
    write_gains(path, res.gains, metadata=res.file_metadata())
    return path


@pytest.mark.parametrize("phase", ["AAA", "APA_l"])
def test_paper_design_coarse_grid(coarse_designs, phase):
    d = coarse_designs[phase]
    md = d.metadata
    k_max = CONFIG["quasi_lpv"][phase]["k_max"]
    assert np.all(np.isfinite(d.result.Xc)) and np.all(np.isfinite(d.K_grid))
    assert d.certificate.passed and d.certificate.max_eig < 0
    assert d.certificate.n_points == (4 * 2 + 1) ** 2 + 200  # grid 4x finer + random
    assert d.certificate.max_gain <= k_max * (1 + 1e-6)  # ||K(rho)|| <= k_max off-grid too
    # gamma: infimum (unbounded gain) ~ 1 <= X-N optimum <= certified (backed-off) level
    assert 1.0 - 1e-5 <= d.gamma_infimum < d.result.gamma_opt < d.result.gamma
    assert d.result.gamma == pytest.approx(d.result.gamma_opt * 1.01, rel=2e-3)
    xs = [h["gamma"] for h in md["gamma_history"] if h["step"] == "X"]
    assert all(b <= a * (1 + 1e-6) for a, b in zip(xs, xs[1:], strict=False))
    assert md["sampled_data"]["stable"]
    assert all(s == "optimal" for s in md["solver_status"])
    # every grid point, velocity vertex (2^free joints) and rate vertex, plus X > 0
    vertices = {"AAA": 8, "APA_l": 2}[phase]
    assert md["n_lmis"] == 9 * vertices * 4 + 9 and md["n_lmis_paper_formula"] == (4 + 1) * 9
    assert md["variant"] == "certified" and md["certified_envelope"]["certified"]
    if phase == "APA_l":
        assert md["basis_dropped_duplicates"] == ["cos_rho1"] and d.result.Xc.shape[0] == 2


def test_synthesize_returns_the_common_result(coarse_results):
    res = coarse_results["AAA"]
    d = res.design
    assert (res.controller, res.phase) == ("quasi_lpv", "AAA")
    assert res.gamma == d.result.gamma and res.info.status == "optimal"
    # every solve of the synthesis counts, the infimum solve included
    solves = [i.as_dict() for i in d.result.solver_infos] + [d.metadata["infimum_solver_info"]]
    assert res.info.iterations == sum(i["iterations"] for i in solves) > 0
    assert res.info.solve_time_s == pytest.approx(sum(i["solve_time_s"] for i in solves))
    assert set(res.gains) == set(qlpv.gains_entries(d))
    meta = res.file_metadata()
    assert (meta["controller"], meta["phase"], meta["gamma"]) == ("quasi_lpv", "AAA",
                                                                  d.result.gamma)
    assert meta["synthesis"]["status"] == "optimal"
    assert meta["params"] == phase_params("AAA", L=3)  # the complete slice is recorded


def test_gains_file_roundtrip_and_controller(coarse_results, tmp_path):
    res = coarse_results["AAA"]
    d = res.design
    path = _write(res, tmp_path / "AAA.parquet")
    g, meta = read_gains(path)
    assert g["X_i"].shape == (3, 6, 6) and g["rho"].shape == (9, 1, 2)
    assert g["K"].shape == (9, 3, 6) and g["A"].shape == (9, 6, 6)
    assert float(g["gamma"][0, 0]) == pytest.approx(d.result.gamma)
    assert float(g["certificate_passed"][0, 0]) == 1.0 and meta["certificate_passed"]
    assert meta["certificate_max_eig"] == pytest.approx(float(g["certificate_max_eig"][0, 0]))
    # the stored K at the grid equals B2' X^-1 of the stored X_i
    ctrl = qlpv.controller_from_gains(load_gains(path), "AAA", ARM)
    for k in (0, 4, 8):
        x = np.zeros(6)
        x[3:] = 0.0
        x[[4, 5]] = g["rho"][k, 0]
        u, rho, clipped = ctrl.feedback(x)
        assert np.allclose(u, -g["K"][k] @ x, atol=1e-10) and not clipped
    with pytest.raises(ValueError, match="designed for"):
        qlpv.controller_from_gains(load_gains(path), "APA_u", ARM)


def _ref(rng):
    return ReferenceSample(rng.uniform(-0.3, 0.3, 3), rng.uniform(-0.5, 0.5, 3),
                           rng.uniform(-1, 1, 3))


@pytest.mark.parametrize("phase", ["AAA", "APA_u", "APA_l"])
def test_torque_law_gives_the_error_dynamics(coarse_results, phase, tmp_path):
    """Applying tau to the nominal arm yields q~_c'' = u - Mbar^-1 Cbar q~_c' (eq. (4)/(7))."""
    if phase == "APA_u":
        res = quasi_lpv_synthesis(phase, phase_params(phase, L=2, xn_iterations=0), ARM)
    else:
        res = coarse_results[phase]
    path = _write(res, tmp_path / f"{phase}.parquet")
    ctrl = qlpv.controller_from_gains(load_gains(path), phase, ARM)
    part = PARTITIONS[phase]
    c = list(part.controlled)
    cc = np.ix_(c, c)
    rng = np.random.default_rng(SEED)
    for _ in range(5):
        q = rng.uniform(-0.6, 0.6, 3)
        dq = rng.uniform(-0.8, 0.8, 3)
        if part.locked:
            dq[list(part.locked)] = 0.0
        ref = _ref(rng)
        tau = ctrl(0.0, q, dq, ref)
        assert tau.shape == (3,)
        inactive = [j for j in range(3) if j not in part.active]
        assert np.all(tau[inactive] == 0.0)  # passive / locked joints get no torque
        x = np.concatenate((dq[c] - ref.dqd[c], q[c] - ref.qd[c]))
        u, _, _ = ctrl.feedback(x)
        if part.locked:  # joint 2 held: constrained dynamics of the free joints
            M, C = arm.inertia(q), arm.coriolis(q, dq)
            ddq_c = np.linalg.solve(M[cc], tau[c] - C[cc] @ dq[c] - arm.friction(dq)[c])
        else:
            ddq_c = arm.forward_dynamics(q, dq, tau)[c]
        rd = reduced_dynamics(part, q, dq)
        expected = ref.ddqd[c] + u - np.linalg.solve(rd.Mbar, rd.Cbar) @ x[: len(c)]
        assert np.allclose(ddq_c, expected, atol=1e-9)


def test_controller_uses_the_arm_it_is_given(coarse_results, tmp_path):
    """The torque law (4) is computed with the ``arm`` passed in, not a default model."""
    path = _write(coarse_results["AAA"], tmp_path / "AAA.parquet")
    heavy = arm.perturbed_parameters(ARM, mass_scale=2.0)
    rng = np.random.default_rng(SEED)
    q, dq, ref = rng.uniform(-0.3, 0.3, 3), rng.uniform(-0.5, 0.5, 3), _ref(rng)
    tau_n = qlpv.controller_from_gains(load_gains(path), "AAA", ARM)(0.0, q, dq, ref)
    tau_h = qlpv.controller_from_gains(load_gains(path), "AAA", heavy)(0.0, q, dq, ref)
    c = [0, 1, 2]
    x = np.concatenate((dq - ref.dqd, q - ref.qd))
    u, _, _ = qlpv.controller_from_gains(load_gains(path), "AAA", heavy).feedback(x)
    # eq. (4) with the heavy arm's M, C, F
    expect = (arm.inertia(q, heavy) @ (ref.ddqd + u) + arm.coriolis(q, dq, heavy) @ ref.dqd
              + arm.friction(dq, heavy))
    np.testing.assert_allclose(tau_h, expect[c], atol=1e-12)
    assert np.abs(tau_h - tau_n).max() > 1e-3


def test_rho_is_clipped_to_the_design_box(coarse_results, tmp_path):
    path = _write(coarse_results["AAA"], tmp_path / "AAA.parquet")
    ctrl = qlpv.controller_from_gains(load_gains(path), "AAA", ARM)
    x = np.zeros(6)
    x[4] = np.radians(45.0)  # q~2 outside [-30, 30] deg
    _, rho, clipped = ctrl.feedback(x)
    assert clipped and rho[0] == pytest.approx(np.radians(30.0))
    ctrl(0.0, np.array([0.0, np.radians(45), 0.0]), np.zeros(3),
         ReferenceSample(np.zeros(3), np.zeros(3), np.zeros(3)))
    assert ctrl.info()["lpv_clipped"] == 1.0


# ------------------------------------------------------------------ certificate check
def test_certificate_detects_a_broken_X(coarse_designs):
    d = coarse_designs["AAA"]
    model, res, spec = d.model, d.result, d.spec
    grid = d.rho_grid
    lo, h = spec.box[0, 0], (spec.box[0, 1] - spec.box[0, 0]) / (spec.L - 1)

    def broken(rho):
        """The design's X plus a bump that vanishes on the design grid."""
        X, dX = lmi.x_of(model.at(rho), res.Xc)
        phi = np.sin(np.pi * (rho[:, 0] - lo) / h) ** 2
        dphi = 2 * np.sin(np.pi * (rho[:, 0] - lo) / h) * np.cos(
            np.pi * (rho[:, 0] - lo) / h) * np.pi / h
        X = X + 5.0 * phi[:, None, None] * np.eye(model.n)
        dX = dX.copy()
        dX[:, 0] += 5.0 * dphi[:, None, None] * np.eye(model.n)
        return X, dX

    on_grid = lmi.certificate(model, grid, gamma=res.gamma, Nc=res.Nc, X_fun=broken)
    fine = lmi.certificate(model, qlpv.check_points(spec), gamma=res.gamma, Nc=res.Nc,
                           X_fun=broken)
    assert on_grid.passed and on_grid.max_eig < 0  # invisible on the design grid ...
    assert not fine.passed and fine.max_eig > 0  # ... caught by the finer check grid
    neg = lmi.certificate(model, grid, -res.Xc, res.Nc, res.gamma)
    assert not neg.passed and neg.min_eig_X < 0


# ------------------------------------------------------------------ CLI and errors
@pytest.mark.solver
def test_cli_writes_gains_and_fails_cleanly(tmp_path, capsys):
    out = tmp_path / "gains" / "APA_l.parquet"
    params = phase_params("APA_l", L=2, xn_iterations=1)
    rc = cli_main(["synth-quasi-lpv", "--phase", "APA_l", "--params", json.dumps(params),
                   "--arm", str(ARM_FILE), "--out", str(out)])
    assert rc == 0 and out.is_file()
    g, meta = read_gains(out)
    assert meta["phase"] == "APA_l" and meta["solver"] == "SCHUR_IPM"
    assert meta["controller"] == "quasi_lpv" and meta["synthesis"]["status"] == "optimal"
    assert meta["gamma"] == pytest.approx(float(g["gamma"][0, 0]))
    assert {"X_i", "N_i", "gamma", "gamma_infimum", "rho", "A", "K", "B1", "B2",
            "C1"} <= set(g)
    assert "gamma per X-N step" in capsys.readouterr().out
    # an infeasible design (gain bound far too small) writes no file and exits 1
    bad = tmp_path / "gains" / "bad.parquet"
    rc = cli_main(["synth-quasi-lpv", "--phase", "APA_l", "--params",
                   json.dumps({**params, "k_max": 0.01}), "--arm", str(ARM_FILE),
                   "--out", str(bad)])
    err = capsys.readouterr().err
    assert rc == 1 and not bad.exists()
    assert "status" in err and "infeasible" in err
    # an incomplete slice (a key left to a default) is refused, naming the missing key
    partial = {k: v for k, v in params.items() if k != "backoff"}
    rc = cli_main(["synth-quasi-lpv", "--phase", "APA_l", "--params", json.dumps(partial),
                   "--arm", str(ARM_FILE), "--out", str(bad)])
    err = capsys.readouterr().err
    assert rc == 1 and "missing keys ['backoff']" in err and not bad.exists()
    # the arm file is required and must exist
    rc = cli_main(["synth-quasi-lpv", "--phase", "APA_l", "--params", json.dumps(params),
                   "--arm", str(tmp_path / "absent.csv"), "--out", str(bad)])
    err = capsys.readouterr().err
    assert rc == 1 and "absent.csv" in err and "not found" in err and not bad.exists()


@pytest.mark.parametrize(
    ("over", "match"),
    [
        ({"scheduling": ["q2_err", "dq3_err"]}, "scheduling entry 'q2_err'"),
        ({"box_deg": [[-30.0, 30.0]]}, "box_deg"),
        ({"box_deg": [[30.0, -30.0], [-50.0, 50.0]]}, "lower < upper"),
        ({"rate_deg_s": [50.0, -1.0]}, "rate_deg_s"),
        ({"L": 1}, "L"),
        ({"k_max": -3.0}, "k_max"),
        ({"k_max": "20"}, "k_max"),
        ({"velocity": {"mode": "mean"}}, "velocity.mode"),
        ({"solver": "MOSEK"}, "solver"),
        ({"gamma": 1.8}, "unknown keys"),
        ({"basis": ["one", "cos_q3"]}, "basis function"),
    ],
)
def test_bad_parameters_raise_value_error(over, match):
    with pytest.raises(ValueError, match=match):
        qlpv.parse_params("APA_l", phase_params("APA_l", **over))


# ------------------------------------------------------------------ velocity envelope
@pytest.fixture(scope="module")
def coarse_zero_velocity():
    """The paper's zero-velocity AAA design (125-LMI reading) on the coarse grid."""
    return quasi_lpv_synthesis("AAA", phase_params("AAA", L=3), ARM, variant="zero_velocity")


def test_zero_velocity_design_is_detected_by_the_velocity_box_certificate(
        coarse_results, coarse_zero_velocity):
    """Certified at dq = 0 (its own LMIs) but not over |dq| <= bound; the velocity-robust
    design passes there, at a higher gamma."""
    zero, cert = coarse_zero_velocity.design, coarse_results["AAA"].design
    assert zero.spec.velocity_mode == "zero" and zero.metadata["n_lmis"] == 9 * 4 + 9
    assert zero.certificate.passed  # LMI (12) holds where it was imposed ...
    cv = zero.certificate_velocity
    assert cv is not None and not cv.passed and cv.max_eig > 0.1  # ... not for a moving arm
    env = zero.metadata["certified_envelope"]
    assert env["velocity_mode"] == "zero" and env["velocity_range_rad_s"][0] == [0.0, 0.0]
    assert cert.certificate_velocity is None and cert.certificate.passed  # over the box
    assert cert.result.gamma > zero.result.gamma
    bound = np.radians(CONFIG["quasi_lpv"]["AAA"]["velocity"]["bound_deg_s"])
    assert cert.metadata["certified_envelope"]["velocity_range_rad_s"] == [
        [-b, b] for b in bound.tolist()]
    # the gains files of the two are told apart by their metadata
    assert zero.metadata["variant"] == "zero_velocity" != cert.metadata["variant"]


def _frozen_A(spec, rho, dq):
    """A(rho, dq) of eq. (4)/(7) at q = design_q + rho, computed from the arm directly."""
    part = PARTITIONS[spec.phase]
    q, dqv = spec.design_q.copy(), np.array(dq, dtype=float)
    for (kind, j), r in zip(spec.sched, rho, strict=True):
        if kind == "q":
            q[j] += r
        else:
            dqv[j] = r
    rd = reduced_dynamics(part, q, dqv, ARM)
    na = part.n_controlled
    A = np.zeros((2 * na, 2 * na))
    A[:na, :na] = -np.linalg.solve(rd.Mbar, rd.Cbar)
    A[na:, :na] = np.eye(na)
    return A


def _random_envelope_points(spec, rng, count):
    part = PARTITIONS[spec.phase]
    bound = spec.velocity_bound
    rho = spec.box[:, 0] + (spec.box[:, 1] - spec.box[:, 0]) * rng.random((count, spec.m))
    dq = rng.uniform(-1.0, 1.0, (count, 3)) * bound
    dq[:, list(part.locked)] = 0.0
    return rho, dq


def test_vertex_certificate_covers_the_velocity_box(coarse_designs):
    """LMI (12) is affine in dq (C(q, dq) is linear in dq), so its largest eigenvalue is
    convex in dq: at random interior velocities it never exceeds the value at the
    vertices."""
    d = coarse_designs["AAA"]
    model, spec, res = d.model, d.spec, d.result
    rng = np.random.default_rng(SEED)
    rho, dq = _random_envelope_points(spec, rng, 40)
    pts = model.at(rho)
    X, dX = lmi.x_of(pts, res.Xc)
    N = lmi.n_of(pts, res.Nc)
    at_vertices = np.linalg.eigvalsh(lmi.lmi12(model, pts, X, dX, N, res.gamma**2))[..., -1]
    worst_vertex = at_vertices.reshape(len(rho), -1).max(axis=1)
    interior = []
    for k in range(len(rho)):
        A = _frozen_A(spec, rho[k], dq[k])
        one = lmi.PointData(rho=rho[k:k + 1], Ahat=A[None, None], f=pts.f[k:k + 1],
                            df=pts.df[k:k + 1], g=pts.g[k:k + 1], r=pts.r[k:k + 1])
        F = lmi.lmi12(model, one, X[k:k + 1], dX[k:k + 1], N[k:k + 1], res.gamma**2)
        interior.append(np.linalg.eigvalsh(F)[..., -1].max())
    assert np.all(np.array(interior) <= worst_vertex + 1e-12)
    assert np.all(worst_vertex < 0)


def hinf_norm(A, B, C, rtol=1e-7):
    """H-infinity norm of (A, B, C, 0), A Hurwitz, by bisection on the Hamiltonian
    [[A, B B'/g^2], [-C'C, -A']] (imaginary-axis eigenvalue iff g < norm), started from a
    frequency sweep evaluated by python-control."""
    import control

    sys = control.ss(A, B, C, np.zeros((C.shape[0], B.shape[1])))
    w = np.concatenate([[0.0], np.logspace(-3, 3, 400)])
    lo = max(np.linalg.svd(np.atleast_2d(sys(1j * wk)), compute_uv=False)[0] for wk in w)
    n = A.shape[0]

    def below(g):  # True if g < norm
        H = np.block([[A, B @ B.T / g**2], [-C.T @ C, -A.T]])
        ev = np.linalg.eigvals(H)
        return bool(np.any(np.abs(ev.real) < 1e-9 * max(1.0, np.abs(ev).max())))

    hi = 2.0 * lo
    while below(hi):
        hi *= 2.0
    assert n and not below(hi)
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if below(mid) else (lo, mid)
    return hi, lo


@pytest.mark.parametrize("phase", ["AAA", "APA_l"])
def test_certified_frozen_loops_have_hinf_norm_below_gamma(coarse_designs, phase):
    """At random (q, dq) in the certified envelope (rho in the box, |dq_j| <= bound) the
    frozen loop A(rho, dq) + N(rho) - B2 K(rho) from w (B1) to z = [C1 x; u] has an
    H-infinity norm in [1, gamma] (1: the DC bound of the literal weights, A-QLPV-6)."""
    d = coarse_designs[phase]
    model, spec, res = d.model, d.spec, d.result
    rng = np.random.default_rng(SEED + 1)
    rho, dq = _random_envelope_points(spec, rng, 12)
    pts = model.at(rho)
    X, _ = lmi.x_of(pts, res.Xc)
    N = lmi.n_of(pts, res.Nc)
    K = model.gain(X)
    norms = []
    for k in range(len(rho)):
        Acl = _frozen_A(spec, rho[k], dq[k]) + N[k] - model.B2 @ K[k]
        assert np.linalg.eigvals(Acl).real.max() < 0
        C = np.vstack([model.C1, -K[k]])
        hi, lo = hinf_norm(Acl, model.B1, C)
        assert lo <= hi <= lo * (1 + 1e-6)
        norms.append(hi)
    assert 1.0 - 1e-6 <= min(norms) and max(norms) <= res.gamma


def test_controller_flags_velocities_outside_the_certified_range(coarse_results,
                                                                 coarse_zero_velocity,
                                                                 tmp_path):
    """``lpv_outside_velocity``: a joint faster than the certified bound (the zero-velocity
    design: any motion); ``lpv_outside_envelope``: that or rho outside the box."""
    ref = ReferenceSample(np.zeros(3), np.zeros(3), np.zeros(3))
    ctrl = qlpv.controller_from_gains(
        load_gains(_write(coarse_results["AAA"], tmp_path / "c.parquet")), "AAA", ARM)
    bound = np.radians(CONFIG["quasi_lpv"]["AAA"]["velocity"]["bound_deg_s"][0])
    cases = [  # (q, dq, outside velocity, outside envelope)
        (np.zeros(3), np.array([0.9, -0.9, 0.5]) * bound, 0.0, 0.0),
        (np.zeros(3), np.array([0.0, 1.05, 0.0]) * bound, 1.0, 1.0),
        (np.radians([0.0, 40.0, 0.0]), np.zeros(3), 0.0, 1.0),  # rho outside the box
    ]
    for q, dq, vel, env in cases:
        ctrl(0.0, q, dq, ref)
        info = ctrl.info()
        assert (info["lpv_outside_velocity"], info["lpv_outside_envelope"]) == (vel, env)
    zero = qlpv.controller_from_gains(
        load_gains(_write(coarse_zero_velocity, tmp_path / "z.parquet")), "AAA", ARM)
    zero(0.0, np.zeros(3), np.array([0.0, 1e-3, 0.0]), ref)
    assert zero.info()["lpv_outside_velocity"] == 1.0
    zero(0.0, np.zeros(3), np.zeros(3), ref)
    assert zero.info()["lpv_outside_envelope"] == 0.0


def test_zero_velocity_gamma_is_exceeded_by_frozen_loops_of_the_moving_arm(
        coarse_zero_velocity):
    """The paper's zero-velocity gamma is not even a frozen-time bound of the moving arm:
    at velocities on the box the frozen loop's H-infinity norm exceeds it."""
    d = coarse_zero_velocity.design
    model, spec, res = d.model, d.spec, d.result
    rng = np.random.default_rng(SEED + 2)
    rho, dq = _random_envelope_points(spec, rng, 12)
    dq = np.sign(dq) * spec.velocity_bound  # velocity vertices
    pts = model.at(rho)
    X, _ = lmi.x_of(pts, res.Xc)
    N = lmi.n_of(pts, res.Nc)  # the loop LMI (12) is about: A + N - B2 K
    K = model.gain(X)
    norms = [hinf_norm(_frozen_A(spec, rho[k], dq[k]) + N[k] - model.B2 @ K[k], model.B1,
                       np.vstack([model.C1, -K[k]]))[0] for k in range(len(rho))]
    assert max(norms) > res.gamma * 1.05
