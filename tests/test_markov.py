"""Tests of the Markov-jump H-infinity design (Section VII), replicate.controllers.markov."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.linalg import solve_discrete_are

from replicate.controllers import markov as mk
from replicate.controllers.base import SynthesisError
from replicate.io import read_gains
from replicate.linearize import linearize
from replicate.partition import PHASES
from replicate.simulate import FixedReference, Phase, ReferenceSample, Simulation
from replicate.trajectory import Quintic

ROOT = Path(__file__).resolve().parents[1]
CFG = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["markov"]
DATA = ROOT / "data" / "markov_transition.csv"


# --- fixtures -----------------------------------------------------------------------
@pytest.fixture(scope="module")
def transition():
    return mk.read_transition(DATA)


@pytest.fixture(scope="module")
def arm(transition):
    return mk.build_markov_model(CFG, transition)


@pytest.fixture(scope="module")
def arm_result(arm):
    return mk.synthesize(
        arm.system,
        gamma_tol=CFG["gamma_bisection_tol"],
        gamma_max=CFG["gamma_max"],
    )


@pytest.fixture(scope="module")
def gains_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("markov") / "uarm2.parquet"
    rc = mk.cli(["--params", json.dumps(CFG), "--transition", str(DATA), "--out", str(out)])
    assert rc == 0
    return out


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
    return mk.MJLS(A=A, B=B, W=W, C=C, D=D, P=P)


# --- operation points and modes -----------------------------------------------------
def test_linearization_points_follow_table_iii():
    pts = np.degrees(mk.linearization_points([5.0, 15.0]))
    table_iii = [
        [5, 5, 5], [15, 5, 5], [5, 15, 5], [15, 15, 5],
        [5, 5, 15], [15, 5, 15], [5, 15, 15], [15, 15, 15],
    ]
    np.testing.assert_allclose(pts, table_iii)
    for p, q in enumerate(table_iii, start=1):
        assert mk.operation_point(np.radians(q)) == p


@pytest.mark.parametrize(
    ("q_deg", "point"),
    [
        ((0.0, 0.0, 0.0), 1),
        ((9.99, 9.99, 9.99), 1),
        ((10.0, 0.0, 0.0), 2),  # the boundary belongs to area 2
        ((-30.0, 12.0, 0.0), 3),  # below 0 deg: area 1
        ((25.0, 25.0, 40.0), 8),  # above 20 deg: area 2
        ((12.0, 3.0, 18.0), 6),
    ],
)
def test_operation_point_rule(q_deg, point):
    assert mk.operation_point(np.radians(q_deg)) == point


def test_mode_numbering():
    assert [mk.mode_of(ph, 1) for ph in mk.PHASE_ORDER] == [1, 9, 17]
    assert mk.mode_of("APA_l", 8) == 24
    with pytest.raises(ValueError, match="phase"):
        mk.mode_of("PAA", 1)
    with pytest.raises(ValueError, match="point"):
        mk.mode_of("AAA", 9)


# --- transition matrix --------------------------------------------------------------
def test_data_file_matches_block_form(transition):
    np.testing.assert_allclose(transition, mk.transition_from_blocks(), atol=1e-15)
    P = transition
    assert P[0, 0] == 0.27 and P[0, 1] == 0.09 and P[0, 8] == 0.10 and P[0, 16] == 0.0
    assert P[8, 8] == 0.24 and P[8, 16] == 0.20 and P[16, 8] == 0.20 and P[8, 0] == 0.0
    np.testing.assert_allclose(P.sum(axis=1), 1.0, atol=1e-12)


def test_bad_transition_rows_are_named(tmp_path):
    P = mk.transition_from_blocks()
    mk.validate_transition(P)  # the good matrix passes
    bad = P.copy()
    bad[8, 9] += 0.01
    with pytest.raises(ValueError, match=r"row 9 sums to 1\.01"):
        mk.validate_transition(bad)
    neg = P.copy()
    neg[3, 0], neg[3, 1] = -0.01, 0.19
    with pytest.raises(ValueError, match=r"entry \(4, 1\) = -0\.01"):
        mk.validate_transition(neg)
    with pytest.raises(ValueError, match=r"shape \(23, 23\): must be 24x24"):
        mk.validate_transition(P[:23, :23])
    with pytest.raises(ValueError, match="must be square"):
        mk.validate_transition(P[:, :23], n_modes=None)
    # the same checks through the file reader, which names the file
    path = tmp_path / "p.csv"
    mk.write_transition(path, P)
    np.testing.assert_allclose(mk.read_transition(path), P)
    text = path.read_text().splitlines()
    text[5] = text[5].replace("0.27", "0.30", 1)  # row of mode 5
    path.write_text("\n".join(text) + "\n")
    with pytest.raises(ValueError, match=r"p\.csv: transition matrix row 5 sums to 1\.03"):
        mk.read_transition(path)
    path.write_text("mode,1\n1,1.0\n")
    with pytest.raises(ValueError, match="from_mode"):
        mk.read_transition(path)
    with pytest.raises(FileNotFoundError):
        mk.read_transition(tmp_path / "missing.csv")


# --- the Markov model -------------------------------------------------------------
def test_model_structure_and_embedding(arm):
    s = arm.system
    assert s.A.shape == (24, 6, 6) and s.B.shape == (24, 6, 3) and s.C.shape == (24, 6, 6)
    np.testing.assert_array_equal(s.W, s.B)
    DtD = np.einsum("isa,isb->iab", s.D, s.D)
    np.testing.assert_array_equal(DtD, np.tile(np.eye(3), (24, 1, 1)))
    # C'D = -K': the cross term the paper assumes away
    np.testing.assert_allclose(np.einsum("isn,isa->ina", s.C, s.D), -arm.K.transpose(0, 2, 1))
    for i in range(24):
        part = PHASES[mk.PHASE_ORDER[arm.phase_index[i]]]
        out = [j for j in range(3) if j not in part.controlled]
        passive = [j for j in range(3) if j not in part.active]
        rows = out + [3 + j for j in out]
        np.testing.assert_array_equal(s.B[i][rows], 0.0)
        np.testing.assert_array_equal(s.B[i][:, passive], 0.0)
        np.testing.assert_array_equal(s.C[i][out], 0.0)  # e of joints outside q_c
        off = s.A[i][np.ix_(rows, rows)] - np.eye(len(rows))  # hold padding
        np.testing.assert_array_equal(off, 0.0)
        others = [k for k in range(6) if k not in rows]
        np.testing.assert_array_equal(s.A[i][np.ix_(rows, others)], 0.0)
        np.testing.assert_array_equal(s.A[i][np.ix_(others, rows)], 0.0)
    assert arm.phase_index.tolist() == [0] * 8 + [1] * 8 + [2] * 8
    np.testing.assert_allclose(arm.q_lin[9], np.radians([15.0, 5.0, 5.0]))


def test_discretization_is_zoh_of_the_linearization(arm):
    """Mode 12 = APA_u at point 4: A_d = expm(A Ts) - B_d K, B_d = int expm(A s) ds B."""
    from scipy.linalg import expm

    Ts = CFG["Ts"]
    part = PHASES["APA_u"]
    lin = linearize(part, np.radians([15.0, 15.0, 5.0]))
    n, m = lin.B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = lin.A, lin.B
    E = expm(M * Ts)
    Ad, Bd = E[:n, :n], E[:n, n:]
    K = np.hstack((CFG["pd_gains"]["APA_u"]["KP"], CFG["pd_gains"]["APA_u"]["KD"]))
    idx = [1, 2, 4, 5]
    np.testing.assert_allclose(arm.system.A[11][np.ix_(idx, idx)], Ad - Bd @ K, atol=1e-12)
    np.testing.assert_allclose(arm.system.B[11][np.ix_(idx, [0, 2])], Bd, atol=1e-12)


def test_pd_sign_convention_is_the_stabilizing_one():
    """tau = u - K_P e - K_D de with e = q - q^d stabilizes every phase; the printed sign not."""
    for ph, part in PHASES.items():
        K = np.hstack((CFG["pd_gains"][ph]["KP"], CFG["pd_gains"][ph]["KD"]))
        for q in mk.linearization_points():
            lin = linearize(part, q)
            ours = np.linalg.eigvals(lin.A - lin.B @ K).real.max()
            printed = np.linalg.eigvals(lin.A + lin.B @ K).real.max()
            assert ours < 0 < printed, (ph, np.degrees(q))


def test_pd_gains_cancel_with_torque_output(transition):
    """With z = [e; tau] and the sampled PD, gamma and tau = (F - K) x do not depend on K."""
    zero = copy.deepcopy(CFG)
    for ph in zero["pd_gains"]:
        for k in ("KP", "KD"):
            zero["pd_gains"][ph][k] = np.zeros_like(zero["pd_gains"][ph][k]).tolist()
    with_pd = mk.build_markov_model(CFG, transition)
    without = mk.build_markov_model(zero, transition)
    g = 1.3
    a = mk.coupled_riccati(with_pd.system, g)
    b = mk.coupled_riccati(without.system, g)
    assert a.feasible and b.feasible
    np.testing.assert_allclose(a.F - with_pd.K, b.F - without.K, atol=1e-8)
    np.testing.assert_allclose(a.X, b.X, rtol=1e-8, atol=1e-8)


# --- coupled Riccati vs independent checks ----------------------------------------
def test_single_mode_large_gamma_is_the_lq_dare():
    s = random_mjls(seed=5, N=1)
    out = mk.coupled_riccati(s, 1e7, tol=1e-13)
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
    res = mk.synthesize(s, gamma_max=1e3)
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


@pytest.mark.parametrize(("seed", "cross"), [(3, True), (5, True), (6, True), (1, False)])
def test_riccati_gamma_agrees_with_lmi_on_random_mjls(seed, cross):
    s = random_mjls(seed=seed, cross=cross)
    tol = 0.005
    res = mk.synthesize(s, gamma_tol=tol, gamma_max=1e3)
    lmi = mk.lmi_synthesis(s)
    assert lmi["feasible"], lmi["status"]
    g_lmi = lmi["gamma"]
    # the bisection brackets the true optimum: lo infeasible, hi feasible
    assert res.info.extra["gamma_lower"] <= g_lmi * (1 + 1e-4)
    assert g_lmi <= res.gamma * (1 + 1e-4)
    assert res.gamma <= g_lmi * (1 + tol) * (1 + 1e-4)
    # the Riccati gain achieves gamma (bounded-real lemma on the closed loop) ...
    cl = mk.lmi_closed_loop_norm(s, res.F)
    assert cl["gamma"] is not None, cl["status"]
    assert g_lmi * (1 - 1e-3) <= cl["gamma"] <= res.gamma * (1 + 1e-5)
    # ... and slightly below the LMI optimum the Riccati conditions fail
    below = mk.coupled_riccati(s, g_lmi * (1 - 0.003))
    assert not below.feasible
    assert below.status in ("condition_i", "max_iter", "not_stabilizing", "diverged")


def test_operator_L_representations_agree():
    s = random_mjls(seed=7)
    out = mk.coupled_riccati(s, 50.0)
    Acl = out.Acl
    M = mk.operator_L_matrix(Acl, s.P)
    assert M.shape == (s.N * s.n**2,) * 2
    rng = np.random.default_rng(0)
    V = rng.normal(size=(s.N, s.n, s.n))
    LV = np.array([Acl[i].T @ sum(s.P[i, j] * V[j] for j in range(s.N)) @ Acl[i]
                   for i in range(s.N)])
    np.testing.assert_allclose(M @ V.ravel(), LV.ravel(), rtol=1e-12, atol=1e-12)
    rho_k = mk.spectral_radius_L(Acl, s.P, method="kronecker")
    assert mk.spectral_radius_L(Acl, s.P) == pytest.approx(rho_k, rel=1e-8)
    assert mk.spectral_radius_L(Acl, s.P, method="dense") == pytest.approx(rho_k, rel=1e-8)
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
    assert rho_k < 1 and mk._mean_square_stable(Acl, s.P)
    scale = 1.02 / math.sqrt(rho_k)  # r_sigma(L) of the scaled loop is 1.02^2 > 1
    assert not mk._mean_square_stable(scale * Acl, s.P)


# --- the arm design ---------------------------------------------------------------
def test_arm_synthesis(arm, arm_result):
    res = arm_result
    assert res.info.status == "optimal"
    # gamma >= 1: tau is in z and w enters where tau does, so at DC |tau| = |w|
    assert 1.0 < res.gamma < 1.2
    lo = res.info.extra["gamma_lower"]
    assert res.gamma - lo <= CFG["gamma_bisection_tol"] * res.gamma
    assert not mk.coupled_riccati(arm.system, lo).feasible
    assert res.rho_L < 1 and res.cond_i_margin > 0
    assert min(np.linalg.eigvalsh(res.X).min(axis=1)) > -1e-9
    # the passive joint gets no torque in the APA modes (zero input column)
    np.testing.assert_allclose(res.F[8:, 1, :], 0.0, atol=1e-12)
    # points differing only in q1 have identical models, and P treats them alike
    np.testing.assert_allclose(res.F[0], res.F[1], atol=1e-9)
    np.testing.assert_allclose(res.F[16 + 6], res.F[16 + 7], atol=1e-9)
    assert res.info.solve_time_s < 30


def test_arm_closed_loop_norm_by_lmi(arm, arm_result):
    cl = mk.lmi_closed_loop_norm(arm.system, arm_result.F)
    assert cl["gamma"] is not None, cl["status"]
    assert arm_result.info.extra["gamma_lower"] < cl["gamma"] <= arm_result.gamma * (1 + 1e-5)


@pytest.mark.slow
def test_arm_gamma_agrees_with_lmi_synthesis(arm, arm_result):
    lmi = mk.lmi_synthesis(arm.system)
    assert lmi["feasible"], lmi["status"]
    lo, hi = arm_result.info.extra["gamma_lower"], arm_result.gamma
    assert lo <= lmi["gamma"] * (1 + 1e-4) and lmi["gamma"] <= hi * (1 + 1e-4)


def test_singular_DtD_dead_input(arm, arm_result):
    """Zeroing the passive input's D column (D'D singular) gives the same design."""
    s = arm.system
    D = s.D.copy()
    D[8:, 4, 1] = 0.0  # passive joint 2 in APA_u / APA_l: no weight on its input
    sing = mk.MJLS(A=s.A, B=s.B, W=s.W, C=s.C, D=D, P=s.P)
    res = mk.synthesize(sing, gamma_tol=CFG["gamma_bisection_tol"], gamma_max=CFG["gamma_max"])
    assert res.info.extra["dead_inputs_per_mode"] == [0] * 8 + [1] * 16
    assert res.gamma == pytest.approx(arm_result.gamma, rel=1e-12)
    np.testing.assert_allclose(res.F, arm_result.F, atol=1e-7)
    np.testing.assert_array_equal(res.F[8:, 1, :], 0.0)
    # an input with no weight that does move the state is rejected, naming the mode
    D2 = s.D.copy()
    D2[2, 3, 0] = 0.0
    bad = mk.MJLS(A=s.A, B=s.B, W=s.W, C=s.C, D=D2, P=s.P)
    with pytest.raises(ValueError, match="mode 3: D_i'D_i is singular"):
        mk.coupled_riccati(bad, 2.0)


def test_synthesis_errors_carry_status_gamma_settings(arm):
    with pytest.raises(SynthesisError, match=r"'condition_i'.*gamma = gamma_max = 0\.5.*settings"):
        mk.synthesize(arm.system, gamma_max=0.5)
    with pytest.raises(SynthesisError, match=r"'max_iter' after 3 iterations"):
        mk.synthesize(arm.system, max_iter=3)


def test_check_params_names_the_key():
    mk.check_params(CFG)
    with pytest.raises(ValueError, match=r"markov\.Ts = -0\.02"):
        mk.check_params({**CFG, "Ts": -0.02})
    with pytest.raises(ValueError, match=r"markov\.gamma_bisection_tol = 1\.5"):
        mk.check_params({**CFG, "gamma_bisection_tol": 1.5})
    with pytest.raises(ValueError, match=r"markov\.padding = 'ones'"):
        mk.check_params({**CFG, "padding": "ones"})
    bad = copy.deepcopy(CFG)
    bad["pd_gains"]["APA_u"]["KP"] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    with pytest.raises(ValueError, match=r"markov\.pd_gains\.APA_u\.KP = .*2x2"):
        mk.check_params(bad)
    with pytest.raises(ValueError, match=r"markov\.area_boundary_deg = 20"):
        mk.check_params({**CFG, "area_boundary_deg": 20.0})


# --- stored gains, controller, CLI ------------------------------------------------
def test_cli_writes_tidy_gains(gains_file, arm_result):
    mats, meta = read_gains(gains_file)
    for name, shape in {
        "A": (24, 6, 6), "B": (24, 6, 3), "W": (24, 6, 3), "C": (24, 6, 6), "D": (24, 6, 3),
        "F": (24, 3, 6), "X": (24, 6, 6), "K": (24, 3, 6), "P": (24, 24),
        "gamma": (1, 1), "q_lin": (24, 1, 3), "configuration": (24, 1, 1),
    }.items():
        assert mats[name].shape == shape, name
    assert mats["gamma"][0, 0] == pytest.approx(arm_result.gamma)
    np.testing.assert_allclose(mats["F"], arm_result.F, atol=1e-10)
    np.testing.assert_allclose(np.degrees(mats["q_lin"][0, 0]), [5, 5, 5])
    np.testing.assert_allclose(np.degrees(mats["q_lin"][10, 0]), [5, 15, 5])  # mode 11
    assert mats["configuration"][:, 0, 0].tolist() == [0] * 8 + [1] * 8 + [2] * 8
    assert meta["Ts"] == CFG["Ts"] and meta["gamma_paper"] == 10.0
    assert meta["solver"]["status"] == "optimal" and meta["rho_L"] < 1
    assert "tau = u - K x" in meta["conventions"]


def test_cli_rejects_bad_inputs_and_writes_nothing(tmp_path):
    out = tmp_path / "g.parquet"
    with pytest.raises(ValueError, match=r"markov\.Ts"):
        mk.cli(["--params", json.dumps({**CFG, "Ts": 0}), "--transition", str(DATA),
                "--out", str(out)])
    bad = mk.transition_from_blocks()
    bad[20, 20] = 0.5
    path = tmp_path / "bad.csv"
    header = "from_mode," + ",".join(str(j) for j in range(1, 25))
    lines = [f"{i + 1}," + ",".join(repr(float(v)) for v in bad[i]) for i in range(24)]
    path.write_text("\n".join([header, *lines]) + "\n")
    with pytest.raises(ValueError, match="row 21 sums to"):
        mk.cli(["--params", json.dumps(CFG), "--transition", str(path), "--out", str(out)])
    with pytest.raises(ValueError, match="--params"):
        mk.cli(["--params", "{not json", "--transition", str(DATA), "--out", str(out)])
    assert not out.exists()


def test_controller_picks_mode_from_actual_positions(gains_file):
    mats, _ = read_gains(gains_file)
    total = mats["F"] - mats["K"]
    q = np.radians([12.0, 3.0, 18.0])  # point 6
    dq = np.array([0.1, -0.2, 0.05])
    ref = ReferenceSample(qd=np.radians([20.0, 20.0, 20.0]), dqd=np.zeros(3), ddqd=np.zeros(3))
    x = np.concatenate((q - ref.qd, dq - ref.dqd))
    for phase, mode in (("AAA", 6), ("APA_u", 14), ("APA_l", 22)):
        ctrl = mk.controller_from_gains(gains_file, phase)
        assert math.isnan(ctrl.info()["mode"])
        tau = ctrl(0.0, q, dq, ref)
        assert tau.shape == (3,)
        assert ctrl.info() == {"mode": float(mode)}
        np.testing.assert_allclose(tau, total[mode - 1] @ x, rtol=1e-12)
        if phase != "AAA":
            assert tau[1] == 0.0  # passive joint 2
    ctrl = mk.controller_from_gains(gains_file, "AAA")
    ctrl(0.0, np.radians([-3.0, 25.0, 10.0]), dq, ref)
    assert ctrl.info()["mode"] == 7.0  # q1 < 0: area 1; q2 > 20: area 2; q3 = 10: area 2
    with pytest.raises(ValueError, match="phase"):
        mk.controller_from_gains(gains_file, "brake")


def test_controller_tracks_in_aaa(gains_file):
    """Nonlinear arm, Ts = 0.02 s, quintic 0 -> 20 deg in 4 s: the loop is stable and tracks."""
    ref = Quintic(np.zeros(3), np.radians([20.0, 20.0, 20.0]), [4.0, 4.0, 4.0])
    ctrl = mk.controller_from_gains(gains_file, "AAA")
    sim = Simulation(phases=[Phase("AAA", ctrl, reference=FixedReference(ref))],
                     t_end=8.0, Ts=CFG["Ts"], substeps=5)
    f = sim.run().frame
    err = np.degrees(np.abs(f[["q1", "q2", "q3"]].to_numpy() - f[["qd1", "qd2", "qd3"]].to_numpy()))
    assert err.max() < 5.0
    assert err[-1].max() < 0.5
    assert set(f["mode"].unique()) <= set(range(1, 9))
    assert f["mode"].iloc[0] == 1.0 and f["mode"].iloc[-1] == 8.0
