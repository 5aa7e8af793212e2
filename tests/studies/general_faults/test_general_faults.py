"""The general-fault study (issue 15): the 56-mode Markov model, its transition matrix,
the q_c choice of the new phases and the 56-mode design."""

from __future__ import annotations

import numpy as np
import pytest

from replicate.arm import faults as F
from replicate.arm import model
from replicate.arm.fault_transition import fault_blocks, general_transition
from replicate.arm.partition import GENERAL_PARTITIONS
from replicate.config import default_markov_settings, load_config
from replicate.controllers import markov
from replicate.core.io import Gains
from replicate.studies.general_faults import design as GD
from replicate.studies.general_faults import names as GF
from replicate.theory.transition import read_transition
from tests.designs import quasi_lpv_design

N = F.GENERAL_N_MODES
AAA = slice(0, 8)


@pytest.fixture(scope="module")
def general():
    cfg = GD.general_params(default_markov_settings(load_config()),
                            load_config()["general_faults"]["markov"])
    arm = model.load_parameters()
    return cfg, markov.build_markov_model(cfg, general_transition(), arm, F.FAULT_JOINTS), arm


def test_transition_is_stochastic_with_each_fault_block_structure(root):
    P = general_transition()
    assert P.shape == (N, N) and np.all(P >= 0)
    np.testing.assert_allclose(P.sum(axis=1), 1.0, atol=1e-12)
    eye, full = np.eye(8), np.ones((8, 8))
    np.testing.assert_allclose(P[AAA, AAA], 0.09 * (full - eye) + 0.27 * eye)
    for j in F.FAULT_JOINTS:
        u, lk = fault_blocks(j)
        np.testing.assert_allclose(P[AAA, u], (0.1 / 3) * eye)  # P_f,j keeps the point
        assert not P[AAA, lk].any()  # P_0: no AAA -> locked jump
        np.testing.assert_allclose(P[u, u], 0.08 * (full - eye) + 0.24 * eye)
        np.testing.assert_allclose(P[u, lk], 0.2 * eye)
        np.testing.assert_allclose(P[lk, u], 0.2 * eye)
        own = np.zeros(N, dtype=bool)
        own[u], own[lk] = True, True
        # after a fault of joint j the chain stays in joint j's two sets
        assert not P[own][:, ~own].any()
    stored = read_transition(root / "data" / "markov_transition_general.csv", N)
    np.testing.assert_allclose(stored, P, atol=1e-10)


def test_the_24_mode_model_is_a_sub_model(general):
    """AAA and the joint-2 sets of the 56-mode model are the paper's 24 modes, matrix for
    matrix (same linearization, PD, embedding)."""
    cfg, mm, arm = general
    paper = markov.build_markov_model(markov.check_params(cfg), read_transition(
        "data/markov_transition.csv", markov.N_MODES), arm)
    u, lk = fault_blocks(2)
    sub = np.r_[np.arange(8), np.arange(u.start, u.stop), np.arange(lk.start, lk.stop)]
    for key in "ABWCD":
        np.testing.assert_array_equal(getattr(mm.system, key)[sub],
                                      getattr(paper.system, key), err_msg=key)
    np.testing.assert_array_equal(mm.K[sub], paper.K)
    np.testing.assert_array_equal(mm.q_lin[sub], paper.q_lin)
    # the other joints' sets differ (they are not copies of joint 2's)
    u1, _ = fault_blocks(1)
    assert not np.allclose(mm.system.B[u1], mm.system.B[u])


def test_unlocked_phase_q_c_follows_the_coupling_rule(general):
    """A-GF-1: the active joint r outside q_c maximizes the smallest |M_{j r}| over the
    Table III points; this gives the paper's choice for joint 2 (r = 1)."""
    _, mm, arm = general
    Ms = np.array([model.inertia(q, arm) for q in mm.q_lin[:8]])
    for j in F.FAULT_JOINTS:
        part = GENERAL_PARTITIONS[F.FAULT_PHASES[j][0]]
        cands = [i for i in range(3) if i != j - 1]
        best = max(cands, key=lambda r: np.abs(Ms[:, j - 1, r]).min())
        assert part.remaining == (best,) and part.unlocked_passive == (j - 1,)
        assert part.possibility == 2
        locked = GENERAL_PARTITIONS[F.FAULT_PHASES[j][1]]
        assert locked.locked == (j - 1,) and locked.possibility == 3


def test_mode_symmetry_is_exact_for_56_modes(general):
    from replicate.theory.mjls_lmi import check_symmetry

    _, mm, _ = general
    check_symmetry(mm.system, markov.mode_symmetry(len(F.GENERAL_PHASES)))  # raises if not


def test_56_mode_synthesis_stabilizes_every_fault(general):
    """gamma_min of the 56-mode design, mean-square stability of its closed loop, and the
    modes of each fault's sets using their own joints only (zero input on the passive)."""
    cfg, mm, arm = general
    res = markov.synthesize(cfg, mm.system.P, arm, faulty_joints=F.FAULT_JOINTS)
    assert res.gains["F"].shape == (N, 3, 6) and res.phase == "general"
    assert res.metadata["n_modes"] == N and res.metadata["phase_order"] == list(F.GENERAL_PHASES)
    assert res.metadata["rho_closed_loop"] < 1 and res.metadata["rho_L"] < 1
    assert res.metadata["gamma_lower"] < res.gamma < cfg["gamma_max"]
    for j in F.FAULT_JOINTS:
        u, _ = fault_blocks(j)
        assert not mm.system.B[u][:, :, j - 1].any()  # the faulty joint applies no torque
    # the controller takes the design's phases from the stored metadata
    ctrl = markov.controller_from_gains(Gains(res.gains, res.file_metadata()), "AAP_l")
    assert ctrl.offset == 48 and ctrl.phases == F.GENERAL_PHASES
    with pytest.raises(ValueError, match="phase = 'AAP_l'"):
        markov.MarkovController(res.gains["F"], res.gains["K"], "AAP_l", 10.0)


def test_general_vocabulary_names():
    assert F.GENERAL_PHASES[0] == "AAA" and len(F.GENERAL_PHASES) == 7
    assert F.general_mode(F.APA_U, 1) == 25
    assert set(F.NEW_FAULT_PHASES) == {"PAA_u", "PAA_l", "AAP_u", "AAP_l"}
    with pytest.raises(ValueError, match="fault joint = 4"):
        F.fault_configuration(4)
    with pytest.raises(ValueError, match="not a run"):
        GF.general_trajectory_path(2, "markov", "game_theory")


def test_joint_2_submodel_is_the_paper_model(general):
    """joint_submodel(.., 2) of the 56-mode model is the 24-mode model, transition included."""
    cfg, mm, arm = general
    paper = markov.build_markov_model(markov.check_params(cfg), read_transition(
        "data/markov_transition.csv", markov.N_MODES), arm)
    sub = GD.joint_submodel(mm.system, 2)
    for key in "ABWCDP":
        np.testing.assert_array_equal(getattr(sub, key), getattr(paper.system, key))


# --------------------------------------------------------------------------- experiments
def _frames_equal(a, b):
    import pandas as pd

    pd.testing.assert_frame_equal(a.reset_index(drop=True), b.reset_index(drop=True),
                                  check_exact=True)


@pytest.mark.parametrize("scenario", ["no_brakes", "brakes"])
def test_joint_2_through_the_general_path_is_the_paper_run_game_theory(scenario, tmp_path,
                                                                         arm):
    """A fault of joint 2 run by replicate.studies.general_faults.experiments is the paper's VI-C
    run by replicate.paper.experiments, sample for sample (game theory, both scenarios)."""
    from replicate.commands.synthesis import synth_game_theory
    from replicate.paper.experiments import run_experiment
    from replicate.studies.general_faults.experiments import run_fault

    cfg = load_config()
    gains = {}
    for ph in (F.GENERAL_PHASES[0], *F.FAULT_PHASES[2]):
        gains[ph] = str(tmp_path / f"{ph}.parquet")
        import json

        synth_game_theory(["--phase", ph, "--params", json.dumps(cfg["game_theory"][ph]),
                           "--out", gains[ph]])
    paper, pmeta = run_experiment(GF.SCENARIO_BASE[scenario], "game_theory", cfg, gains, arm)
    general, meta = run_fault(2, scenario, "game_theory", cfg, gains, arm,
                              cfg["general_faults"]["divergence"])
    _frames_equal(general, paper)
    assert meta["diverged_at_s"] is None
    # the same lock and task outcome (A-LOCK-5) through both paths
    assert (meta["outcome"], meta["lock_time_s"]) == (pmeta["outcome"], pmeta["lock_time_s"])


@pytest.mark.parametrize("scenario", ["no_brakes", "brakes"])
def test_joint_2_through_the_general_path_is_the_paper_run_quasi_lpv(scenario, tmp_path,
                                                                      arm):
    """The same for quasi-LPV: with the general phase lookup (A-GF-8), a fault of joint 2
    run by replicate.studies.general_faults.experiments is the paper's VI-C run sample for sample.
    Coarse designs (L = 3, no X-N pass) keep it fast: the code path, not the gains, is tested."""
    from replicate.controllers import quasi_lpv
    from replicate.core.io import write_gains
    from replicate.paper.experiments import run_experiment
    from replicate.studies.general_faults.experiments import run_fault

    cfg = load_config()
    gains = {}
    for ph in (F.GENERAL_PHASES[0], *F.FAULT_PHASES[2]):
        p = {**cfg["quasi_lpv"][ph], "L": 3, "xn_iterations": 0,
             "solver": cfg["quasi_lpv"]["solver"], "seed": cfg["seed"]}
        d = quasi_lpv_design(ph, p, arm)  # both scenarios' runs use the same designs
        gains[ph] = str(tmp_path / f"{ph}.parquet")
        write_gains(gains[ph], quasi_lpv.gains_entries(d), metadata=d.metadata)
    paper, _ = run_experiment(GF.SCENARIO_BASE[scenario], "quasi_lpv", cfg, gains, arm)
    general, meta = run_fault(2, scenario, "quasi_lpv", cfg, gains, arm,
                              cfg["general_faults"]["divergence"])
    _frames_equal(general, paper)
    assert meta["diverged_at_s"] is None and "lpv_outside_envelope" in general


def _frozen_loop_hinf_below(d, part, arm, rho, dq_free, gamma) -> bool:
    """Independent of lmi.certificate: the frozen loop at (rho, dq) of a design, A from
    partition.reduced_dynamics (eq. (7)), u = -K(rho) x (eq. (13)); True when it is Hurwitz
    and the Hamiltonian of ||[C1; -K] (sI - Acl)^-1 B1||_inf < gamma has no imaginary
    eigenvalue."""
    from replicate.arm.partition import reduced_dynamics
    from replicate.theory import lmi

    spec, model, res = d.spec, d.model, d.result
    q, dq = spec.design_q.copy(), np.zeros(3)
    for (kind, j), r in zip(spec.sched, rho, strict=True):
        (q if kind == "q" else dq)[j] += r
    free = [j for j in range(3) if j not in part.locked
            and ("dq", j) not in spec.sched]
    dq[free] = dq_free
    rd = reduced_dynamics(part, q, dq, arm)
    na = part.n_controlled
    A = np.zeros((2 * na, 2 * na))
    A[:na, :na] = -np.linalg.solve(rd.Mbar, rd.Cbar)
    A[na:, :na] = np.eye(na)
    pts = model.at(rho[None])
    X, _ = lmi.x_of(pts, res.Xc)
    K = model.gain(X)[0]
    Acl = A + lmi.n_of(pts, res.Nc)[0] - model.B2 @ K
    C = np.vstack([model.C1, -K])
    H = np.block([[Acl, model.B1 @ model.B1.T / gamma**2], [-C.T @ C, -Acl.T]])
    ev = np.linalg.eigvals(H)
    return bool(np.linalg.eigvals(Acl).real.max() < 0 and np.abs(ev.real).min() > 1e-9)


@pytest.mark.parametrize("phase", ["PAA_u", "PAA_l", "AAP_u", "AAP_l"])
def test_new_phase_quasi_lpv_designs_are_certified(phase, arm):
    """A-GF-7: the configured quasi-LPV design of each new phase (L = 5, velocity vertices)
    is feasible, its gamma passes the project's certificate (LMI (12) on a 4x finer grid
    plus random points, lmi.certificate), and, as an independent check, the frozen loops at
    random points of the envelope have an H-infinity norm below that gamma."""

    cfg = load_config()
    p = {**cfg["general_faults"]["quasi_lpv"][phase], "solver": cfg["quasi_lpv"]["solver"],
         "seed": cfg["seed"]}
    d = quasi_lpv_design(phase, p, arm)
    part = GENERAL_PARTITIONS[phase]
    assert d.metadata["partition"] == part.label and d.spec.velocity_mode == "vertices"
    assert d.certificate.passed and d.certificate.max_eig < 0
    assert d.certificate.max_gain <= p["k_max"] * (1 + 1e-6)
    assert d.metadata["sampled_data"]["stable"]
    assert 1.0 < d.result.gamma_opt < d.result.gamma < 2.0
    rng = np.random.default_rng(cfg["seed"])
    vb = d.spec.velocity_bound
    for _ in range(8):
        rho = d.spec.box[:, 0] + (d.spec.box[:, 1] - d.spec.box[:, 0]) * rng.random(d.spec.m)
        dq_free = vb[0] * (2 * rng.random(3) - 1)
        n_free = len([j for j in range(3) if j not in part.locked
                      and ("dq", j) not in d.spec.sched])
        assert _frozen_loop_hinf_below(d, part, arm, rho, dq_free[:n_free], d.result.gamma)


def test_same_q_c_and_locks_give_the_same_quasi_lpv_model(arm):
    """AAP_u and APA_u both control [q2, q3] with joint 1 free and nothing locked: A(rho) =
    -Mbar^-1 Cbar is the unforced arm's acceleration of q_c, whichever free joint lacks a
    motor, so the two quasi-LPV models agree at every velocity vertex; PAA_l (joint 1
    locked) differs."""
    from replicate.controllers import quasi_lpv

    cfg = load_config()

    def model_of(phase, params):
        spec = quasi_lpv.parse_params(phase, {**params, "solver": "SCHUR_IPM", "seed": 1})
        return quasi_lpv.build_model(spec, arm)[0]

    rho = np.random.default_rng(0).uniform(-0.5, 0.5, (10, 2))
    apa = model_of("APA_u", cfg["quasi_lpv"]["APA_u"]).frozen_A(rho)
    gq = cfg["general_faults"]["quasi_lpv"]
    np.testing.assert_allclose(model_of("AAP_u", gq["AAP_u"]).frozen_A(rho), apa,
                               rtol=0, atol=1e-12)
    paa = model_of("PAA_l", gq["PAA_l"]).frozen_A(rho)
    assert paa.shape[1] == 4 and not np.allclose(paa, apa[:, :4])


def test_joint_2_markov_run_with_the_24_mode_gains_is_the_paper_run(tmp_path, arm):
    """VII-C through the general path with the paper's 24-mode gains is the paper's run."""
    from replicate.core.io import write_gains
    from replicate.paper.experiments import run_experiment
    from replicate.studies.general_faults.experiments import run_fault

    cfg = load_config()
    mk = markov.check_params(GD.general_params(default_markov_settings(cfg),
                                                 cfg["general_faults"]["markov"]))
    res = markov.synthesize(mk, read_transition("data/markov_transition.csv", 24), arm)
    path = str(tmp_path / "uarm2.parquet")
    write_gains(path, res.gains, metadata=res.file_metadata())
    paper, _ = run_experiment(GF.SCENARIO_BASE["markov"], "markovian", cfg, {"markov": path},
                              arm)
    general, _ = run_fault(2, "markov", "markovian", cfg, {"markov": path}, arm,
                           cfg["general_faults"]["divergence"])
    _frames_equal(general, paper)


def test_fault_simulation_of_joints_1_and_3_uses_their_phases(arm):
    from replicate.studies.general_faults.experiments import build_fault_simulation

    cfg = load_config()
    for j in (1, 3):
        sim = build_fault_simulation(j, "no_brakes", cfg, lambda ph: None, arm)
        unl, lck = F.FAULT_PHASES[j]
        assert [p.name for p in sim.phases] == ["AAA", unl, lck]
        assert sim.phases[1].until.joint == j - 1 and sim.phases[2].locked == (j - 1,)
        assert sim.faults[0].joint == j - 1
        # the locked phase's new reference holds the locked joint
        assert sim.phases[2].reference.hold == (j - 1,)


def test_divergence_guard_switches_the_torque_off():
    from types import SimpleNamespace

    from replicate.studies.general_faults.experiments import DivergenceGuard

    guard = DivergenceGuard(max_error_deg=10.0, max_speed_deg_s=100.0)
    ctrl = guard.wrap(lambda t, q, dq, ref: np.ones(3))
    ref = SimpleNamespace(qd=np.zeros(3))
    assert ctrl(0.0, np.zeros(3), np.zeros(3), ref).tolist() == [1.0, 1.0, 1.0]
    assert ctrl(0.1, np.radians([0.0, 11.0, 0.0]), np.zeros(3), ref).tolist() == [0, 0, 0]
    assert guard.diverged_at == 0.1
    assert ctrl(0.2, np.zeros(3), np.zeros(3), ref).tolist() == [0, 0, 0]  # stays off


def _fake_run(final_error_deg: float, diverged: bool = False):
    """A 10 s run at 0.5 s samples: joint 1 off by 30 deg until 3 s, then by the given
    error, at rest; ``diverged`` marks it as switched off by the divergence guard."""
    import pandas as pd

    t = np.arange(0.0, 10.01, 0.5)
    e = np.full_like(t, np.radians(final_error_deg))
    e[t < 3.0] = np.radians(30.0)
    qd = np.radians(20.0)
    cols = {"t": t, "q1": qd + e, "q2": np.full_like(t, qd), "q3": np.full_like(t, qd),
            **{f"qd{j}": np.full_like(t, qd) for j in (1, 2, 3)},
            **{f"dq{j}": np.zeros_like(t) for j in (1, 2, 3)},
            **{f"tau{j}": np.full_like(t, 0.1) for j in (1, 2, 3)},
            "phase": ["AAA"] * len(t)}
    return pd.DataFrame(cols), {"diverged_at_s": 9.0 if diverged else None,
                                "events": [{"t": 0.0, "phase": "AAA"}],
                                "outcome": "diverged" if diverged else "never_locked",
                                "lock_time_s": float("nan")}


def test_matrix_flags_undesigned_cases_and_reads_each_run(monkeypatch):
    """Every case of GENERAL_CASES is a row; a case without a design has designed = False and
    its reason; a design flag (failed certificate) and the share of samples outside the
    certified envelope go into the note; stable / time to set point / energy follow the
    run."""
    from replicate.studies.general_faults.report import MATRIX_COLUMNS, design_flags, result_matrix

    cfg = load_config()
    assert not GF.NOT_DESIGNED  # every phase has both phase-wise designs (A-GF-7)
    monkeypatch.setitem(GF.NOT_DESIGNED, ("quasi_lpv", "PAA_l"), "not designed: reason X")
    runs = {r: _fake_run(0.0) for r in GF.GENERAL_CASES}
    runs[(1, "markov", "markovian")] = _fake_run(5.0, diverged=True)
    runs[(3, "markov", "markovian")] = _fake_run(5.0)
    env = runs[(2, "brakes", "quasi_lpv")][0]
    env["lpv_outside_envelope"] = (env["t"] >= 7.5).astype(float)  # 6 of 21 samples
    meta = {"certificate_passed": False, "certificate_max_eig": 0.25}
    flags = design_flags({"AAP_u": meta, "AAP_l": {**meta, "certificate_passed": True}})
    assert flags == {("quasi_lpv", 3): "AAP_u not certified (max eig 0.25)"}
    m = result_matrix(runs, cfg, flags)
    assert list(m.columns) == list(MATRIX_COLUMNS) and len(m) == len(GF.GENERAL_CASES)
    flagged = m[~m["designed"]]
    assert sorted(flagged["fault_joint"]) == [1, 1] and set(flagged["controller"]) == {
        "quasi_lpv"}
    assert (flagged["note"] == "not designed: reason X").all()
    assert flagged["stable"].isna().all()
    assert (flagged["outcome"] == "").all() and flagged["lock_time_s"].isna().all()
    assert set(m.loc[m["designed"], "outcome"]) == {"diverged", "never_locked"}  # A-LOCK-5
    q3 = m[(m.fault_joint == 3) & (m.controller == "quasi_lpv")]
    assert q3["note"].str.endswith("; AAP_u not certified (max eig 0.25)").all()
    e = m[(m.fault_joint == 2) & (m.scenario == "brakes") & (m.controller == "quasi_lpv")]
    assert e.iloc[0]["note"].endswith("; outside the certified envelope in 28.6% of the samples")
    row = m[(m.fault_joint == 1) & (m.scenario == "markov")].iloc[0]
    assert not row["stable"] and row["time_to_set_point_s"] == np.inf
    assert row["final_error_deg"] == pytest.approx(5.0) and "diverged at 9.00" in row["note"]
    off = m[(m.fault_joint == 3) & (m.scenario == "markov")].iloc[0]  # at rest, offset
    assert off["stable"] and off["time_to_set_point_s"] == np.inf
    assert "never left AAP_u" in off["note"]
    ok = m[(m.fault_joint == 2) & (m.scenario == "markov")].iloc[0]
    assert ok["stable"] and ok["time_to_set_point_s"] == pytest.approx(3.0 - 4.0 + 1.0)
    assert ok["energy_Nms"] == pytest.approx(3 * 0.1 * 10.0)


def test_held_equilibrium_predicts_the_offset_of_a_stuck_run(general):
    """The fixed point of the unlocked mode given the held joint's state is where a run that
    never leaves that mode comes to rest: on the closed loop of the design itself."""
    import pandas as pd

    from replicate.studies.general_faults.report import held_equilibrium

    cfg, mm, arm = general
    res = markov.synthesize(cfg, mm.system.P, arm, faulty_joints=F.FAULT_JOINTS)
    Fg = res.gains["F"]
    mats = {"A": mm.system.A, "B": mm.system.B, "F": Fg}
    # iterate the mode's closed loop from a state with joint 2 (held in PAA_u) off by 3 deg
    q = np.radians([15.0, 15.0, 5.0])  # Table III point 4 (q1, q2 >= 10 deg)
    k = F.general_mode("PAA_u", 4) - 1
    x = np.radians([1.0, 3.0, -1.0, 0.0, 0.0, 0.0])
    Acl = mm.system.A[k] + mm.system.B[k] @ Fg[k]
    for _ in range(3000):
        x = Acl @ x
    row = {"t": 0.0, "phase": "PAA_u", **{f"q{j + 1}": q[j] + x[j] for j in range(3)},
           **{f"qd{j + 1}": q[j] for j in range(3)},
           **{f"dq{j + 1}": x[3 + j] for j in range(3)}}
    eq = held_equilibrium(mats, pd.DataFrame([row]), 1, cfg["area_boundary_deg"])
    assert eq["mode"] == k + 1 and eq["held_error_deg"][0] == pytest.approx(3.0)
    np.testing.assert_allclose(eq["model_equilibrium_deg"], eq["run_error_deg"], atol=1e-6)
    assert abs(eq["run_error_deg"][0]) > 1e-3  # a real offset, not zero


def test_gamma_does_not_depend_on_the_new_phases_pd_gains(general):
    """A-GF-3: with z = [e; tau] the preliminary PD is a change of input variable: the
    joint-1 model with zero PD and with APA's gains copied has the same gamma_min."""
    from replicate.theory.mjls import synthesize

    cfg, mm, arm = general
    other = {**cfg, "pd_gains": {**cfg["pd_gains"], "PAA_u": cfg["pd_gains"]["APA_u"],
                                 "PAA_l": cfg["pd_gains"]["APA_l"]}}
    mm2 = markov.build_markov_model(other, mm.system.P, arm, F.FAULT_JOINTS)
    u, _ = fault_blocks(1)
    assert not np.allclose(mm2.system.A[u], mm.system.A[u])  # the models do differ
    g = [synthesize(GD.joint_submodel(m.system, 1), gamma_tol=1e-3).gamma for m in (mm, mm2)]
    assert g[0] == pytest.approx(g[1], rel=1e-6)
