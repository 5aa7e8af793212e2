"""Tests of the named readings of the Markov design (A-MJ-12):
replicate.studies.markov_readings.readings, the readings' design models
(replicate.controllers.markov), the account of gamma = 10
(replicate.studies.markov_readings.account, replicate.studies.markov_readings.report) and the
readings' workflow outputs.
"""

from __future__ import annotations

import copy
import json

import numpy as np
import pandas as pd
import pytest

from replicate.arm.model import load_parameters
from replicate.config import ConfigError, check_config, load_config
from replicate.controllers import markov as mk
from replicate.core import vocabulary as V
from replicate.studies.markov_readings import readings as MR
from replicate.studies.markov_readings.account import nearest_constant, setup_constants
from replicate.theory import mjls
from replicate.theory.mjls_lmi import lmi_synthesis
from replicate.theory.transition import read_transition
from tests.designs import cached_call

TOOLBOX = "toolbox"


@pytest.fixture(scope="module")
def markov(root):
    return load_config(root)["markov"]


@pytest.fixture(scope="module")
def transition(root, markov):
    return read_transition(root / markov["transition"], mk.N_MODES)


def _model(root, markov, transition, name):
    cfg = MR.resolve(markov, name)
    return mk.build_markov_model(cfg, transition,
                                 load_parameters(root / cfg["design_parameters"]))


@pytest.fixture(scope="module")
def toolbox_model(root, markov, transition):
    return _model(root, markov, transition, TOOLBOX)


# --- the readings in config ---------------------------------------------------------------
def test_the_default_reading_is_the_base_settings(markov):
    """The paper reading overrides nothing: its gains are today's design, unchanged."""
    assert MR.default_reading(markov) == "paper"
    assert set(markov["readings"]["paper"]) == {"description"}
    paper = MR.resolve(markov, "paper")
    base = {k: v for k, v in markov.items() if k not in MR.NOT_SETTINGS}
    assert {k: v for k, v in paper.items() if k != "description"} == base
    assert (paper["sign"], paper["pd_discretization"], paper["performance_output"],
            paper["padding"], paper["disturbance_scale"]) == (
        "consistent", "sampled", "torque", "hold", 1.0)
    assert MR.gains_file(markov, "paper") == V.gains_path("markovian")
    assert MR.gains_file(markov, TOOLBOX) == "results/gains/markov/uarm2_toolbox.parquet"
    assert MR.trajectory_file(markov, TOOLBOX) == (
        "results/markov_readings/toolbox/markov_fault.parquet")
    assert TOOLBOX in MR.other_readings(markov) and "paper" not in MR.other_readings(markov)


def test_toolbox_reading_holds_the_facts_of_the_toolbox_data(root, markov):
    tb = MR.resolve(markov, TOOLBOX)
    assert (tb["sign"], tb["pd_discretization"], tb["performance_output"], tb["padding"],
            tb["disturbance_scale"], tb["Ts"]) == ("printed", "continuous", "input", "hold",
                                                    1.0, 0.02)
    arm, table1 = load_parameters(root / tb["design_parameters"]), load_parameters(
        root / markov["design_parameters"])
    assert arm.I == (0.0075, 0.0075, 0.006) and arm.F == (0.0, 0.0, 0.0)
    assert (arm.m, arm.L, arm.lc) == (table1.m, table1.L, table1.lc)
    pd = tb["pd_gains"]
    np.testing.assert_array_equal(pd["AAA"]["KP"], 0.5 * np.eye(3))
    np.testing.assert_array_equal(pd["AAA"]["KD"], 0.02 * np.eye(3))
    np.testing.assert_array_equal(pd["APA_u"]["KP"], np.diag([-1.0, 0.7]))
    np.testing.assert_array_equal(pd["APA_u"]["KD"], np.diag([-0.05, 0.05]))
    np.testing.assert_array_equal(pd["APA_l"]["KP"], np.diag([1.2, 0.3]))


def test_readings_are_checked_naming_the_key(root):
    cfg = load_config(root)
    bad = copy.deepcopy(cfg)
    bad["markov"]["reading"] = "nope"
    with pytest.raises(ConfigError, match=r"markov\.reading = 'nope': must be one of"):
        check_config(bad, root)
    bad = copy.deepcopy(cfg)
    bad["markov"]["readings"][TOOLBOX]["design_parameters"] = "data/missing.csv"
    with pytest.raises(ConfigError, match=r"markov\.readings\.toolbox.*not found"):
        check_config(bad, root)
    bad = copy.deepcopy(cfg)
    bad["markov"]["readings"][TOOLBOX]["pd_gains"]["APA_l"]["KD"] = [[1.0, 0.0]]
    with pytest.raises(ConfigError, match=r"markov\.readings\.toolbox.*APA_l\.KD"):
        check_config(bad, root)
    with pytest.raises(ValueError, match=r"markov.readings.* only"):
        MR.resolve({**cfg["markov"], "readings": {"x": {"description": "d", "Ts": 0.01}}}, "x")


# --- the design models of the readings ----------------------------------------------------
def test_toolbox_aaa_modes_have_the_printed_sign_so_the_open_loop_is_unstable(
        toolbox_model, root, markov, transition):
    """Printed +M^-1 K_P: the PD's position feedback enters A with the sign of B (for the
    PD closed before the ZOH, A_d[dq, q] = B_d[dq] K_P exactly), so K_P > 0 destabilizes;
    the paper reading has the opposite sign and a stable PD-only loop."""
    s = toolbox_model.system
    KP = np.asarray(MR.resolve(markov, TOOLBOX)["pd_gains"]["AAA"]["KP"])
    for i in range(8):
        np.testing.assert_allclose(s.A[i, 3:, :3], s.B[i, 3:] @ KP, atol=1e-12)
        assert np.abs(np.linalg.eigvals(s.A[i])).max() > 1.1  # each AAA mode unstable
    assert mjls.spectral_radius_L(s.A, s.P) > 2.0  # mean-square unstable (about 2.1)
    paper = _model(root, markov, transition, "paper").system
    KPp = np.asarray(markov["pd_gains"]["AAA"]["KP"])
    np.testing.assert_allclose(paper.A[0, 3:, :3], -paper.B[0, 3:] @ KPp, atol=1e-12)
    assert mjls.spectral_radius_L(paper.A, paper.P) < 1.0


@pytest.mark.parametrize("name", [TOOLBOX, "paper_input", "paper"])
def test_performance_output_cross_term(root, markov, transition, name):
    """z = [e; u] (C = [I 0; 0 0], D = [0; I]) has C'D = 0 in every mode, the VII-B
    normalisation; the paper reading's z = [e; tau] has C'D = -K' != 0 (A-MJ-8)."""
    s = _model(root, markov, transition, name).system
    CtD = np.einsum("isa,isb->iab", s.C, s.D)
    np.testing.assert_array_equal(np.einsum("isa,isb->iab", s.D, s.D),
                                  np.tile(np.eye(3), (24, 1, 1)))
    if MR.resolve(markov, name)["performance_output"] == "input":
        assert np.abs(CtD).max() == 0.0
        np.testing.assert_array_equal(s.C[:, 3:, :], 0.0)
    else:
        assert np.abs(CtD).max() > 0.1


def test_mode_symmetry_is_a_symmetry_of_every_reading(root, markov, transition):
    from replicate.theory.mjls_lmi import check_symmetry

    for name in MR.reading_names(markov):
        check_symmetry(_model(root, markov, transition, name).system, mk.mode_symmetry())


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper", TOOLBOX, "toolbox_table1", "paper_input",
                                  "zero_padding"])
def test_each_readings_riccati_gamma_agrees_with_its_lmi_gamma(root, markov, transition, name):
    """The coupled-Riccati bisection against the LMI oracle, within 0.5 %, per reading
    (both kept between sessions until their code, the model or the libraries change:
    tests.designs.cached_call; 3-5 s a reading)."""
    cfg = MR.resolve(markov, name)
    s = _model(root, markov, transition, name).system
    res = cached_call(mjls.synthesize, s, gamma_tol=cfg["gamma_bisection_tol"],
                      gamma_max=cfg["gamma_max"], modules=(mjls.synthesize.__module__,))
    lmi = cached_call(lmi_synthesis, s, symmetries=[mk.mode_symmetry()],
                      modules=(lmi_synthesis.__module__,))
    assert lmi["status"] == "optimal"
    assert abs(res.gamma / lmi["gamma"] - 1) < 0.005
    assert res.info.extra["gamma_lower"] <= lmi["gamma"] * (1 + 1e-4) <= res.gamma * (1 + 2e-4)


def test_readings_cover_the_configured_names(markov):
    """The slow agreement test runs every configured reading."""
    assert MR.reading_names(markov) == ["paper", TOOLBOX, "toolbox_table1", "paper_input",
                                        "zero_padding"]


# --- the account --------------------------------------------------------------------------
def test_nearest_constant_on_a_log_scale():
    c = setup_constants(0.02, 4.4)
    assert nearest_constant(50.0, c)[:2] == ("1/Ts", 50.0)
    assert nearest_constant(7.0, c)[0] == "1/sqrt(Ts)"
    name, value, rel = nearest_constant(9.0, c)
    assert name == "1/(alpha Ts)" and rel == pytest.approx(1 / (4.4 * 0.02) / 9 - 1, abs=1e-4)


def test_compared_runs_are_the_claims_inputs(root):
    runs = MR.compared_runs(root / "data/reference/claims.csv")
    assert f"{V.MARKOV_READINGS_EXPERIMENT}/markovian" not in runs
    assert runs and all(v == V.trajectory_path(*k.split("/")) for k, v in runs.items())


# --- the workflow outputs -----------------------------------------------------------------
@pytest.mark.slow
def test_workflow_writes_every_reading(clean_run):
    cfg = load_config(clean_run)["markov"]
    table = pd.read_csv(clean_run / V.MARKOV_READINGS_TABLE[0])
    assert table["reading"].tolist() == MR.reading_names(cfg)
    assert (table["lmi_rel_diff"].abs() < 0.005).all()
    for name in MR.reading_names(cfg):
        from replicate.core.io import read_gains

        mats, meta = read_gains(clean_run / MR.gains_file(cfg, name))
        assert meta["reading"] == name
        lmi = json.loads((clean_run / MR.lmi_file(name)).read_text())
        assert lmi["gamma_min"] == pytest.approx(float(mats["gamma"].ravel()[0]))
        assert meta["rho_closed_loop"] < 1 and meta["rho_L"] < 1
        assert meta["rho_closed_loop"] != meta["rho_L"]
        assert (clean_run / MR.trajectory_file(cfg, name)).is_file()
    report = (clean_run / V.COMPARISON).read_text()
    assert "the readings side by side and the paper's gamma = 10" in report


def test_disturbance_scale_scales_w_only(root, markov, transition):
    cfg = {**MR.resolve(markov, "paper"), "disturbance_scale": 3.0}
    arm = load_parameters(root / cfg["design_parameters"])
    base = _model(root, markov, transition, "paper").system
    s = mk.build_markov_model(cfg, transition, arm).system
    np.testing.assert_array_equal(s.W, 3.0 * base.B)
    np.testing.assert_array_equal(s.A, base.A)
    np.testing.assert_array_equal(s.C, base.C)


def _row(name, gamma, feasible, explains):
    scale = 10.0 / gamma
    return {"reading": name, "gamma_min": gamma, "lmi_rel_diff": 1e-3, "gamma_at_scaled_w": 10.0,
            "paper_gamma_feasible": feasible, "w_scale_for_paper_gamma": scale,
            "nearest_constant": "alpha", "nearest_constant_value": 4.4,
            "nearest_constant_rel_diff": 4.4 / scale - 1, "constant_explains": explains}


def test_account_states_what_the_rows_show():
    """The report's account follows the numbers: the hypothesis line appears only when 10
    is feasible everywhere and no constant explains a scale factor."""
    from replicate.studies.markov_readings.report import _account

    paper = {"gamma": 10.0}
    text = "\n".join(_account([_row("a", 1.08, True, False), _row("b", 1.93, True, False)],
                              paper, 0.05))
    assert "a 1.08; b 1.93" in text and "feasible in 2 of 2 readings" in text
    assert "*Hypothesis*" in text and "no reading's factor is explained" in text
    text = "\n".join(_account([_row("a", 1.08, True, False), _row("b", 2.27, False, True)],
                              paper, 0.05))
    assert "feasible in 1 of 2 readings" in text and "b (alpha)" in text
    assert "*Hypothesis*" not in text
