"""Tests of the arm's Markov-jump H-infinity design (Section VII), replicate.controllers.markov.

The arm side only: the 24-mode model, the controller, the stored gains and the
``synth-markov`` command. The general MJLS solver is tested in tests/theory/test_mjls.py, the
LMI oracle in tests/theory/test_mjls_lmi.py and the transition matrix in
tests/theory/test_transition.py.
"""

from __future__ import annotations

import copy
import json
import math
import re

import numpy as np
import pytest
from scipy.linalg import expm

from replicate import cli
from replicate.arm.fault_transition import transition_from_blocks
from replicate.arm.linearize import linearize
from replicate.arm.model import perturbed_parameters
from replicate.arm.partition import PARTITIONS
from replicate.arm.trajectory import Quintic
from replicate.config import load_config
from replicate.controllers import markov as mk
from replicate.core.errors import SynthesisError
from replicate.core.io import load_gains, read_gains, write_gains
from replicate.core.vocabulary import PHASES
from replicate.simulation.simulate import FixedReference, Phase, ReferenceSample, Simulation
from replicate.theory import mjls
from replicate.theory.mjls_lmi import lmi_closed_loop_norm, lmi_synthesis
from replicate.theory.result import SynthesisResult
from replicate.theory.transition import read_transition
from tests.designs import cached_call

ARM_FILE = "data/uarm2_parameters.csv"
TRANSITION_FILE = "data/markov_transition.csv"


# --- fixtures -----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def markov_cfg(root):
    """The validated ``markov`` slice of config/config.yaml (as the ``config`` fixture)."""
    return load_config(root)["markov"]


@pytest.fixture(scope="module")
def transition(root):
    return read_transition(root / TRANSITION_FILE, mk.N_MODES)


@pytest.fixture(scope="module")
def markov_model(markov_cfg, transition, arm):
    """The 24-mode model of Section VII-A (``arm`` is Table I, from conftest)."""
    return mk.build_markov_model(markov_cfg, transition, arm)


@pytest.fixture(scope="module")
def synthesis(markov_cfg, transition, arm):
    """``markov.synthesize``: the SynthesisResult of the arm's design."""
    return mk.synthesize(markov_cfg, transition, arm, transition_source=TRANSITION_FILE)


@pytest.fixture(scope="module")
def arm_result(synthesis):
    """The MJLS H-infinity result (gains, X, gamma bracket) inside the synthesis."""
    return synthesis.design[1]


@pytest.fixture(scope="module")
def arm_lmi(markov_model):
    """The LMI optimum of the arm's design (independent oracle; the mode symmetry halves
    it, about 3 s)."""
    return cached_call(lmi_synthesis, markov_model.system, symmetries=[mk.mode_symmetry()],
                       modules=(lmi_synthesis.__module__,))


def test_faulty_joints_argument_joint_2_is_the_paper_model(markov_cfg, transition, arm,
                                                           markov_model):
    """One code path: the model of a fault of joint 2 alone is the paper's 24 modes; a model
    with other faulty joints needs the PD gains of their phases (named in the error)."""
    from replicate.arm.fault_transition import fault_transition

    mm = mk.build_markov_model(markov_cfg, transition, arm, faulty_joints=(2,))
    assert mm.phases == PHASES and markov_model.phases == PHASES
    for key in "ABWCDP":
        np.testing.assert_array_equal(getattr(mm.system, key), getattr(markov_model.system, key))
    np.testing.assert_array_equal(mm.K, markov_model.K)
    with pytest.raises(ValueError, match=r"markov.pd_gains.PAA_u = None: needs KP and KD"):
        mk.build_markov_model(markov_cfg, fault_transition((1, 2)), arm, faulty_joints=(1, 2))
    assert mk.mode_symmetry(5) == [8 * (k // 8) + ((k % 8) ^ 1) for k in range(40)]


def _synth_markov(root, out, params, transition=None, arm_file=None):
    return cli.main(["synth-markov", "--params", json.dumps(params),
                     "--transition", str(transition or root / TRANSITION_FILE),
                     "--arm", str(arm_file or root / ARM_FILE), "--out", str(out)])


@pytest.fixture(scope="module")
def gains_file(tmp_path_factory, root, markov_cfg):
    out = tmp_path_factory.mktemp("markov") / "uarm2.parquet"
    assert _synth_markov(root, out, markov_cfg) == 0
    return out


# --- operation points and modes -------------------------------------------------------------
def test_linearization_points_follow_table_iii(config):
    cfg = config["markov"]
    pts = np.degrees(mk.linearization_points(cfg["points_deg"]))
    table_iii = [
        [5, 5, 5], [15, 5, 5], [5, 15, 5], [15, 15, 5],
        [5, 5, 15], [15, 5, 15], [5, 15, 15], [15, 15, 15],
    ]
    np.testing.assert_allclose(pts, table_iii)
    for p, q in enumerate(table_iii, start=1):
        assert mk.operation_point(np.radians(q), cfg["area_boundary_deg"]) == p
    np.testing.assert_allclose(np.degrees(mk.linearization_points([0.0, 20.0]))[5], [20, 0, 20])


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
def test_operation_point_rule(config, q_deg, point):
    boundary = config["markov"]["area_boundary_deg"]
    assert boundary == 10.0
    assert mk.operation_point(np.radians(q_deg), boundary) == point


def test_operation_point_uses_the_given_boundary():
    q = np.radians([10.0, 12.5, 13.0])
    assert mk.operation_point(q, 10.0) == 8
    assert mk.operation_point(q, 12.5) == 1 + 2 + 4
    assert mk.operation_point(q, 13.0) == 1 + 4
    assert mk.operation_point(q, 14.0) == 1


def test_mode_numbering():
    assert PHASES == ("AAA", "APA_u", "APA_l")
    assert [mk.mode_of(ph, 1) for ph in PHASES] == [1, 9, 17]
    assert mk.mode_of("APA_l", 8) == 24 and mk.mode_of("APA_u", 6) == 14
    assert (mk.N_POINTS, mk.N_MODES) == (8, 24)
    with pytest.raises(ValueError, match="phase"):
        mk.mode_of("PAA", 1)
    with pytest.raises(ValueError, match="point"):
        mk.mode_of("AAA", 9)
    with pytest.raises(ValueError, match="point"):
        mk.mode_of("AAA", 0)


# --- the Markov model -----------------------------------------------------------------------
def test_model_structure_and_embedding(markov_model, transition):
    mm = markov_model
    s = mm.system
    assert s.A.shape == (24, 6, 6) and s.B.shape == (24, 6, 3) and s.C.shape == (24, 6, 6)
    np.testing.assert_array_equal(s.P, transition)
    np.testing.assert_array_equal(s.W, s.B)
    DtD = np.einsum("isa,isb->iab", s.D, s.D)
    np.testing.assert_array_equal(DtD, np.tile(np.eye(3), (24, 1, 1)))
    # C'D = -K': the cross term the paper assumes away
    np.testing.assert_allclose(np.einsum("isn,isa->ina", s.C, s.D), -mm.K.transpose(0, 2, 1))
    for i in range(24):
        part = PARTITIONS[PHASES[mm.phase_index[i]]]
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
    assert mm.phase_index.tolist() == [0] * 8 + [1] * 8 + [2] * 8
    assert mm.point.tolist() == list(range(1, 9)) * 3
    np.testing.assert_allclose(mm.q_lin[9], np.radians([15.0, 5.0, 5.0]))
    assert mm.Ts == 0.02 and mm.settings["padding"] == "hold"


def test_zero_padding_erases_the_joints_outside_qc(markov_cfg, transition, arm, markov_model):
    zero = mk.build_markov_model({**markov_cfg, "padding": "zero"}, transition, arm)
    hold = markov_model.system
    for i in range(8, 24):  # APA modes: one joint outside q_c
        part = PARTITIONS[PHASES[markov_model.phase_index[i]]]
        out = [j for j in range(3) if j not in part.controlled]
        rows = out + [3 + j for j in out]
        np.testing.assert_array_equal(zero.system.A[i][rows], 0.0)
        np.testing.assert_array_equal(zero.system.A[i][:, rows], 0.0)
        keep = [k for k in range(6) if k not in rows]
        np.testing.assert_array_equal(zero.system.A[i][np.ix_(keep, keep)],
                                      hold.A[i][np.ix_(keep, keep)])
    np.testing.assert_array_equal(zero.system.A[:8], hold.A[:8])  # AAA: nothing to pad


def test_discretization_is_zoh_of_the_linearization(markov_model, markov_cfg, arm):
    """Mode 12 = APA_u at point 4: A_d = expm(A Ts) - B_d K, B_d = int expm(A s) ds B."""
    Ts = markov_cfg["Ts"]
    part = PARTITIONS["APA_u"]
    lin = linearize(part, np.radians([15.0, 15.0, 5.0]), arm)
    n, m = lin.B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = lin.A, lin.B
    E = expm(M * Ts)
    Ad, Bd = E[:n, :n], E[:n, n:]
    K = np.hstack((markov_cfg["pd_gains"]["APA_u"]["KP"], markov_cfg["pd_gains"]["APA_u"]["KD"]))
    idx = [1, 2, 4, 5]
    np.testing.assert_allclose(markov_model.system.A[11][np.ix_(idx, idx)], Ad - Bd @ K,
                               atol=1e-12)
    np.testing.assert_allclose(markov_model.system.B[11][np.ix_(idx, [0, 2])], Bd, atol=1e-12)


def test_continuous_pd_discretization_follows_the_printed_order(markov_cfg, transition, arm):
    """``pd_discretization = continuous``: ZOH of ``A - B K``, not ``A_d - B_d K``."""
    cont = mk.build_markov_model({**markov_cfg, "pd_discretization": "continuous"},
                                 transition, arm)
    part = PARTITIONS["AAA"]
    lin = linearize(part, np.radians([5.0, 15.0, 5.0]), arm)  # point 3 = mode 3
    K = np.hstack((markov_cfg["pd_gains"]["AAA"]["KP"], markov_cfg["pd_gains"]["AAA"]["KD"]))
    np.testing.assert_allclose(cont.system.A[2], expm((lin.A - lin.B @ K) * markov_cfg["Ts"]),
                               atol=1e-12)


def test_pd_sign_convention_is_the_stabilizing_one(markov_cfg, arm):
    """tau = u - K_P e - K_D de with e = q - q^d stabilizes every phase; the printed sign not."""
    for ph, part in PARTITIONS.items():
        K = np.hstack((markov_cfg["pd_gains"][ph]["KP"], markov_cfg["pd_gains"][ph]["KD"]))
        for q in mk.linearization_points(markov_cfg["points_deg"]):
            lin = linearize(part, q, arm)
            ours = np.linalg.eigvals(lin.A - lin.B @ K).real.max()
            printed = np.linalg.eigvals(lin.A + lin.B @ K).real.max()
            assert ours < 0 < printed, (ph, np.degrees(q))


def test_pd_gains_cancel_with_torque_output(markov_cfg, transition, arm, markov_model):
    """With z = [e; tau] and the sampled PD, gamma and tau = (F - K) x do not depend on K."""
    zero = copy.deepcopy(markov_cfg)
    for ph in zero["pd_gains"]:
        for k in ("KP", "KD"):
            zero["pd_gains"][ph][k] = np.zeros_like(zero["pd_gains"][ph][k]).tolist()
    with_pd = markov_model
    without = mk.build_markov_model(zero, transition, arm)
    np.testing.assert_array_equal(without.K, 0.0)
    g = 1.3
    a = mjls.coupled_riccati(with_pd.system, g)
    b = mjls.coupled_riccati(without.system, g)
    assert a.feasible and b.feasible
    np.testing.assert_allclose(a.F - with_pd.K, b.F - without.K, atol=1e-8)
    np.testing.assert_allclose(a.X, b.X, rtol=1e-8, atol=1e-8)


def test_parameters_enter_the_model(markov_cfg, transition, arm, markov_model):
    """The Table I passed in is the one linearized (no hidden default)."""
    heavy = mk.build_markov_model(markov_cfg, transition,
                                  perturbed_parameters(arm, mass_scale=1.5))
    assert not np.allclose(heavy.system.B, markov_model.system.B)
    same = mk.build_markov_model(markov_cfg, transition, arm)
    np.testing.assert_array_equal(same.system.B, markov_model.system.B)


# --- the arm design ---------------------------------------------------------------------------
def test_arm_synthesis(markov_model, synthesis, arm_result, markov_cfg, arm_lmi):
    assert isinstance(synthesis, SynthesisResult)
    assert (synthesis.controller, synthesis.phase) == ("markovian", "all")
    assert synthesis.gamma == arm_result.gamma == synthesis.gains["gamma"]
    res = arm_result
    assert res.info.status == "optimal" and synthesis.info is res.info
    # the bisection brackets the LMI optimum (the oracle), within the bisection tolerance
    lo = res.info.extra["gamma_lower"]
    assert arm_lmi["status"] == "optimal"
    assert lo <= arm_lmi["gamma"] * (1 + 1e-4) and arm_lmi["gamma"] <= res.gamma * (1 + 1e-4)
    # gamma >= 1: tau is in z and w enters where tau does, so at DC |tau| = |w|
    assert res.gamma > 1.0
    assert res.gamma - lo <= markov_cfg["gamma_bisection_tol"] * res.gamma
    assert not mjls.coupled_riccati(markov_model.system, lo).feasible
    assert res.rho_L < 1 and res.cond_i_margin > 0
    assert min(np.linalg.eigvalsh(res.X).min(axis=1)) > -1e-9
    # the settings of the config slice reach the solver
    extra = res.info.extra
    assert extra["gamma_max"] == markov_cfg["gamma_max"]
    assert extra["riccati_tol"] == markov_cfg["riccati_tol"]
    assert extra["max_iter"] == markov_cfg["riccati_max_iter"]
    # the passive joint gets no torque in the APA modes (zero input column)
    np.testing.assert_allclose(res.F[8:, 1, :], 0.0, atol=1e-12)
    # points differing only in q1 have identical models, and P treats them alike
    np.testing.assert_allclose(res.F[0], res.F[1], atol=1e-9)
    np.testing.assert_allclose(res.F[16 + 6], res.F[16 + 7], atol=1e-9)
    # the model inside the result is the one built from the same inputs
    np.testing.assert_array_equal(synthesis.design[0].system.A, markov_model.system.A)


def test_arm_closed_loop_norm_by_lmi(markov_model, arm_result):
    cl = lmi_closed_loop_norm(markov_model.system, arm_result.F)
    assert cl["gamma"] is not None, cl["status"]
    assert arm_result.info.extra["gamma_lower"] < cl["gamma"] <= arm_result.gamma * (1 + 1e-5)


def test_arm_radii(synthesis, arm_result, markov_model):
    """The stored radii: the actual closed loop A + B F, the PD alone and condition iii)'s
    operator (worst-case disturbance) are three different numbers."""
    s, meta = markov_model.system, synthesis.metadata
    assert meta["rho_closed_loop"] == pytest.approx(
        mjls.spectral_radius_L(s.A + s.B @ arm_result.F, s.P, method="dense"), rel=1e-6)
    assert meta["rho_L"] == pytest.approx(
        mjls.spectral_radius_L(s.A + s.B @ arm_result.F + s.W @ arm_result.G
                               / arm_result.gamma, s.P, method="dense"), rel=1e-6)
    assert meta["rho_pd_only"] == pytest.approx(
        mjls.spectral_radius_L(s.A, s.P, method="dense"), rel=1e-6)
    assert meta["rho_closed_loop"] < meta["rho_L"] < 1 and meta["rho_pd_only"] < 1
    assert "worst-case disturbance" in meta["rho_L_meaning"]


@pytest.mark.slow
def test_arm_lumped_lmi_agrees_with_the_full_lmi(markov_model, arm_lmi):
    """The full 24-mode LMI (about 20 s; Clarabel's clique merging off, with which it
    reaches 'optimal'): the symmetry reduction keeps the arm's optimum."""
    # kept between sessions until the LMI's code, the model or the libraries change
    full = cached_call(lmi_synthesis, markov_model.system, modules=(lmi_synthesis.__module__,),
                       solver_options={"chordal_decomposition_merge_method": "none"})
    assert full["status"] == "optimal"
    assert full["gamma"] == pytest.approx(arm_lmi["gamma"], rel=1e-4)


def test_singular_DtD_dead_input(markov_model, arm_result, markov_cfg):
    """Zeroing the passive input's D column (D'D singular) gives the same design."""
    s = markov_model.system
    D = s.D.copy()
    D[8:, 4, 1] = 0.0  # passive joint 2 in APA_u / APA_l: no weight on its input
    sing = mjls.MJLS(A=s.A, B=s.B, W=s.W, C=s.C, D=D, P=s.P)
    res = mjls.synthesize(sing, gamma_tol=markov_cfg["gamma_bisection_tol"],
                          gamma_max=markov_cfg["gamma_max"])
    assert res.info.extra["dead_inputs_per_mode"] == [0] * 8 + [1] * 16
    assert arm_result.info.extra["dead_inputs_per_mode"] == [0] * 24
    assert res.gamma == pytest.approx(arm_result.gamma, rel=1e-12)
    np.testing.assert_allclose(res.F, arm_result.F, atol=1e-7)
    np.testing.assert_array_equal(res.F[8:, 1, :], 0.0)
    # an input with no weight that does move the state is rejected, naming the mode
    D2 = s.D.copy()
    D2[2, 3, 0] = 0.0
    bad = mjls.MJLS(A=s.A, B=s.B, W=s.W, C=s.C, D=D2, P=s.P)
    with pytest.raises(ValueError, match="mode 3: D_i'D_i is singular"):
        mjls.coupled_riccati(bad, 2.0)


def test_synthesis_errors_carry_status_gamma_settings(markov_cfg, transition, arm):
    """markov.synthesize passes the config's gamma_max and riccati_max_iter to the solver."""
    with pytest.raises(SynthesisError, match=r"'condition_i'.*gamma = gamma_max = 0\.5.*settings"):
        mk.synthesize({**markov_cfg, "gamma_max": 0.5}, transition, arm)
    with pytest.raises(SynthesisError, match=r"'max_iter' after 3 iterations"):
        mk.synthesize({**markov_cfg, "riccati_max_iter": 3}, transition, arm)


def test_check_params_names_the_key(config):
    cfg = config["markov"]
    out = mk.check_params(cfg)
    assert out is not cfg and out == cfg
    assert mk.check_params({**cfg, "Ts": 1, "gamma_max": 100})["Ts"] == 1.0
    cases = [
        ({"Ts": -0.02}, r"markov\.Ts = -0\.02: must be a finite number > 0"),
        ({"Ts": True}, r"markov\.Ts = True"),
        ({"gamma_max": math.inf}, r"markov\.gamma_max = inf"),
        ({"gamma_bisection_tol": 1.5}, r"markov\.gamma_bisection_tol = 1\.5: must be < 1"),
        ({"riccati_max_iter": 0}, r"markov\.riccati_max_iter = 0: must be an integer >= 1"),
        ({"points_deg": [15.0, 5.0]}, r"markov\.points_deg = \[15\.0, 5\.0\]: must be two"),
        ({"area_boundary_deg": 20.0}, r"markov\.area_boundary_deg = 20\.0: must lie in"),
        ({"area_boundary_deg": 5.0}, r"markov\.area_boundary_deg = 5\.0"),
        ({"padding": "ones"}, r"markov\.padding = 'ones': must be one of \['hold', 'zero'\]"),
        ({"pd_discretization": "tustin"}, r"markov\.pd_discretization = 'tustin'"),
        ({"performance_output": "error"}, r"markov\.performance_output = 'error'"),
        ({"pd_gains": []}, r"markov\.pd_gains = \[\]: must map"),
    ]
    for change, match in cases:
        with pytest.raises(ValueError, match=match):
            mk.check_params({**cfg, **change})
    bad = copy.deepcopy(cfg)
    bad["pd_gains"]["APA_u"]["KP"] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    with pytest.raises(ValueError, match=r"markov\.pd_gains\.APA_u\.KP = .*2x2"):
        mk.check_params(bad)
    bad = copy.deepcopy(cfg)
    del bad["pd_gains"]["APA_l"]
    with pytest.raises(ValueError, match=r"markov\.pd_gains\.APA_l = None: needs KP and KD"):
        mk.check_params(bad)
    bad = copy.deepcopy(cfg)
    bad["pd_gains"]["AAA"]["KD"][0][0] = math.nan
    with pytest.raises(ValueError, match=r"markov\.pd_gains\.AAA\.KD = .*entries must be finite"):
        mk.check_params(bad)
    with pytest.raises(ValueError, match="markov = "):
        mk.check_params([cfg])


@pytest.mark.parametrize("key", mk.REQUIRED_KEYS)
def test_check_params_has_no_defaults(config, key):
    """A slice missing a key (no defaults filled any more) is rejected, naming the key."""
    cfg = dict(config["markov"])
    del cfg[key]
    with pytest.raises(ValueError, match=rf"markov: keys \['{key}'\] missing"):
        mk.check_params(cfg)


def test_required_keys_are_the_config_slice(config):
    assert set(mk.REQUIRED_KEYS) <= set(config["markov"])
    # read by the rules and replicate.studies.markov_readings.readings, not by the design
    assert set(config["markov"]) - set(mk.REQUIRED_KEYS) == {
        "transition", "design_parameters", "readings", "gamma_account"}


# --- stored gains, controller, command ------------------------------------------------------
def test_command_writes_tidy_gains(gains_file, arm_result, markov_cfg, capsys):
    mats, meta = read_gains(gains_file)
    for name, shape in {
        "A": (24, 6, 6), "B": (24, 6, 3), "W": (24, 6, 3), "C": (24, 6, 6), "D": (24, 6, 3),
        "F": (24, 3, 6), "X": (24, 6, 6), "K": (24, 3, 6), "P": (24, 24),
        "gamma": (1, 1), "q_lin": (24, 1, 3), "dq_lin": (24, 1, 3),
        "configuration": (24, 1, 1), "point": (24, 1, 1),
    }.items():
        assert mats[name].shape == shape, name
    assert mats["gamma"][0, 0] == pytest.approx(arm_result.gamma)
    np.testing.assert_allclose(mats["F"], arm_result.F, atol=1e-10)
    np.testing.assert_allclose(np.degrees(mats["q_lin"][0, 0]), [5, 5, 5])
    np.testing.assert_allclose(np.degrees(mats["q_lin"][10, 0]), [5, 15, 5])  # mode 11
    np.testing.assert_array_equal(mats["dq_lin"], 0.0)
    assert mats["configuration"][:, 0, 0].tolist() == [0] * 8 + [1] * 8 + [2] * 8
    assert mats["point"][:, 0, 0].tolist() == list(range(1, 9)) * 3
    # the common metadata of every gains file (no paper numbers: those live in data/reference)
    assert meta["controller"] == "markovian" and meta["phase"] == "all"
    assert meta["gamma"] == mats["gamma"][0, 0]
    assert meta["synthesis"]["status"] == "optimal"
    assert "gamma_paper" not in meta
    assert meta["Ts"] == markov_cfg["Ts"]
    assert meta["area_boundary_deg"] == markov_cfg["area_boundary_deg"]
    assert meta["solver"]["status"] == "optimal" and meta["rho_L"] < 1
    assert "tau = u - K x" in meta["conventions"]
    assert meta["transition_source"].endswith("markov_transition.csv")


def test_command_rejects_bad_inputs_and_writes_nothing(tmp_path, root, markov_cfg, capsys):
    out = tmp_path / "g.parquet"
    bad = transition_from_blocks()
    bad[20, 20] = 0.5
    bad_P = tmp_path / "bad.csv"
    header = "from_mode," + ",".join(str(j) for j in range(1, 25))
    lines = [f"{i + 1}," + ",".join(repr(float(v)) for v in bad[i]) for i in range(24)]
    bad_P.write_text("\n".join([header, *lines]) + "\n")
    small_P = tmp_path / "small.csv"
    small_P.write_text("0.5,0.5\n0.5,0.5\n")
    no_ts = {k: v for k, v in markov_cfg.items() if k != "Ts"}
    cases = [
        (["--params", json.dumps({**markov_cfg, "Ts": 0})], r"markov\.Ts = 0"),
        (["--params", json.dumps(no_ts)], r"markov: keys \['Ts'\] missing"),
        (["--transition", str(bad_P)], r"'markov\.transition' row 21 = .*each row sums to 1"),
        (["--transition", str(small_P)], r"= \[2, 2\]: rule 'a 24x24 matrix"),
        (["--transition", str(tmp_path / "none.csv")], "an existing CSV file"),
        (["--params", "{not json"], "--params: not valid JSON"),
        (["--arm", str(tmp_path / "none.csv")], r"arm parameter file \(--arm\)"),
    ]
    base = {"--params": json.dumps(markov_cfg), "--transition": str(root / TRANSITION_FILE),
            "--arm": str(root / ARM_FILE), "--out": str(out)}
    for change, match in cases:
        args = {**base, **dict(zip(change[::2], change[1::2], strict=True))}
        argv = ["synth-markov"] + [x for kv in args.items() for x in kv]
        assert cli.main(argv) == 1, change
        err = capsys.readouterr().err
        assert err.startswith("error: "), err
        assert re.search(match, err), (match, err)
    # solver trouble: a SynthesisError (a RuntimeError) names the status
    assert _synth_markov(root, out, {**markov_cfg, "gamma_max": 0.5}) == 1
    assert "error: Markov H-infinity synthesis: status 'condition_i'" in capsys.readouterr().err
    assert not out.exists()


def test_controller_picks_mode_from_actual_positions(gains_file):
    mats, _ = read_gains(gains_file)
    total = mats["F"] - mats["K"]
    q = np.radians([12.0, 3.0, 18.0])  # point 6
    dq = np.array([0.1, -0.2, 0.05])
    ref = ReferenceSample(qd=np.radians([20.0, 20.0, 20.0]), dqd=np.zeros(3), ddqd=np.zeros(3))
    x = np.concatenate((q - ref.qd, dq - ref.dqd))
    for phase, mode in (("AAA", 6), ("APA_u", 14), ("APA_l", 22)):
        ctrl = mk.controller_from_gains(load_gains(gains_file), phase)
        assert math.isnan(ctrl.info()["mode"])
        tau = ctrl(0.0, q, dq, ref)
        assert tau.shape == (3,)
        assert ctrl.info() == {"mode": float(mode)}
        np.testing.assert_allclose(tau, total[mode - 1] @ x, rtol=1e-12)
        if phase != "AAA":
            assert tau[1] == 0.0  # passive joint 2
    ctrl = mk.controller_from_gains(load_gains(gains_file), "AAA")
    ctrl(0.0, np.radians([-3.0, 25.0, 10.0]), dq, ref)
    assert ctrl.info()["mode"] == 7.0  # q1 < 0: area 1; q2 > 20: area 2; q3 = 10: area 2
    with pytest.raises(ValueError, match="phase"):
        mk.controller_from_gains(load_gains(gains_file), "brake")


def test_controller_mode_is_operation_point_rule(gains_file):
    """The controller's inline area test is the rule of operation_point, at any boundary."""
    mats, meta = read_gains(gains_file)
    rng = np.random.default_rng(1)
    ref = ReferenceSample(qd=np.zeros(3), dqd=np.zeros(3), ddqd=np.zeros(3))
    for boundary in (meta["area_boundary_deg"], 7.5):
        for phase in PHASES:
            ctrl = mk.MarkovController(mats["F"], mats["K"], phase, boundary_deg=boundary)
            for q in np.radians(rng.uniform(-5.0, 25.0, size=(20, 3))):
                ctrl(0.0, q, np.zeros(3), ref)
                expected = mk.mode_of(phase, mk.operation_point(q, boundary))
                assert ctrl.info()["mode"] == expected


def test_controller_rejects_bad_gains(gains_file, tmp_path):
    mats, meta = read_gains(gains_file)
    with pytest.raises(ValueError, match=r"must be \(24, 3, 6\)"):
        mk.MarkovController(mats["F"][:8], mats["K"][:8], "AAA", boundary_deg=10.0)
    with pytest.raises(ValueError, match="phase = 'APA'"):
        mk.MarkovController(mats["F"], mats["K"], "APA", boundary_deg=10.0)
    no_k = tmp_path / "no_k.parquet"
    write_gains(no_k, {"F": mats["F"]}, metadata=meta)
    with pytest.raises(ValueError, match="no 'K' entry"):
        mk.controller_from_gains(load_gains(no_k), "AAA")
    no_b = tmp_path / "no_b.parquet"
    write_gains(no_b, {"F": mats["F"], "K": mats["K"]},
                metadata={k: v for k, v in meta.items() if k != "area_boundary_deg"})
    with pytest.raises(ValueError, match="no 'area_boundary_deg'"):
        mk.controller_from_gains(load_gains(no_b), "AAA")
    with pytest.raises(FileNotFoundError):
        mk.controller_from_gains(load_gains(tmp_path / "missing.parquet"), "AAA")


def test_controller_tracks_in_aaa(gains_file, markov_cfg, arm):
    """Nonlinear arm, Ts = 0.02 s, quintic 0 -> 20 deg in 4 s: the loop is stable and tracks."""
    ref = Quintic(np.zeros(3), np.radians([20.0, 20.0, 20.0]), [4.0, 4.0, 4.0])
    ctrl = mk.controller_from_gains(load_gains(gains_file), "AAA", arm)
    sim = Simulation(phases=[Phase("AAA", ctrl, reference=FixedReference(ref))],
                     t_end=8.0, Ts=markov_cfg["Ts"], plant=arm, substeps=5)
    f = sim.run().frame
    err = np.degrees(np.abs(f[["q1", "q2", "q3"]].to_numpy() - f[["qd1", "qd2", "qd3"]].to_numpy()))
    assert err.max() < 5.0
    assert err[-1].max() < 0.5
    assert set(f["mode"].unique()) <= set(range(1, 9))
    assert f["mode"].iloc[0] == 1.0 and f["mode"].iloc[-1] == 8.0
