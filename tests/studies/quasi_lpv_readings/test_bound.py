"""The at-rest closed form of the weighted design problem and the bound rule (A-QLPV-17)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from replicate.config import load_config
from replicate.controllers.quasi_lpv_params import z_weights
from replicate.studies.quasi_lpv_readings import bound
from replicate.theory import lmi, xn_iteration
from tests.conftest import ROOT

CONFIG = load_config(ROOT)
DEG = 180.0 / math.pi
SCHUR = CONFIG["quasi_lpv"]["AAA"]["solver_options"]["SCHUR_IPM"]


@pytest.mark.parametrize(("v", "w"), [(1.0, 1.0), (1.0, DEG), (DEG, DEG)])
@pytest.mark.parametrize("gamma", [1.1, 1.5, math.inf])
def test_riccati_solution_has_the_closed_form_of_issue_23(v, w, gamma):
    """k_p = w / sqrt(eps), k_v = sqrt((v^2 + 2 k_p) / eps), P_pp = eps k_v k_p (the ARE's
    three scalar equations), to rounding."""
    eps = 1.0 if math.isinf(gamma) else 1 - gamma**-2
    d = bound.at_rest(v, w, gamma)
    kp = w / math.sqrt(eps)
    kv = math.sqrt((v * v + 2 * kp) / eps)
    assert d["K"] == pytest.approx([kv, kp], rel=1e-9)
    assert d["P"][1, 1] == pytest.approx(eps * kv * kp, rel=1e-9)
    assert np.all(d["poles"].real < 0)


@pytest.mark.parametrize(("v", "w", "k_max"), [(1.0, 1.0, 20.0), (1.0, DEG, 828.1)])
def test_gamma_at_bound_is_the_lmi_optimum_at_rest(v, w, k_max):
    """LMI (12) on one joint at rest with X >= I / k_max reaches the closed form's gamma
    (relative 1e-3: the solver's tolerances are 1e-6 on the gap)."""
    A = np.array([[0.0, 0.0], [1.0, 0.0]])
    B = np.array([[1.0], [0.0]])
    m = lmi.LPVModel(A_of=lambda r: A[None], B1=B, B2=B, C1=np.diag([v, w]),
                     C2=np.zeros((1, 2)), box=[[-1.0, 1.0]], rate_lower=[0.0],
                     rate_upper=[0.0], fbasis=lmi.Basis(("one",), 1),
                     gbasis=lmi.Basis(("one",), 1))
    res = xn_iteration.xn_synthesis(m, lmi.grid_points(m.box, 2), x_min=1.0 / k_max,
                                    xn_iterations=0, centre=False, options=SCHUR)
    assert res.gamma_opt == pytest.approx(bound.gamma_at_bound(v, w, k_max), rel=1e-3)


def test_degrees_gamma_is_extremely_sensitive_to_the_bound():
    """Issue 23's single-joint numbers for the degrees reading (3345 -> 2.72, 3360 -> 1.51,
    3400 -> 1.15) follow from the closed form within 2 %; below the LQR limit
    lambda_max(P(oo)) = 3340.6 no gamma is finite."""
    got = [bound.gamma_at_bound(DEG, DEG, k) for k in (3345.0, 3360.0, 3400.0)]
    assert got == pytest.approx([2.72, 1.51, 1.15], rel=0.02)
    assert math.isinf(bound.gamma_at_bound(DEG, DEG, 3340.0))


@pytest.mark.parametrize(("reading", "r"), [("position_degrees", 0.1), ("degrees", 0.5)])
def test_configured_bounds_follow_the_rule(reading, r):
    """Each weighted reading's k_max is the rule's bound at its r (A-QLPV-17): r = 0.1 for
    position_degrees; for degrees no bound meets r = 0.1 or 0.2 at rest, and r = 0.3, 0.4 gave
    infeasible certified designs (evidence in the register), so r = 0.5."""
    over = CONFIG["quasi_lpv"]["readings"][reading]
    v, w = z_weights("AAA", over["performance"])
    Ts = CONFIG["quasi_lpv"]["AAA"]["Ts_s"]
    assert over["k_max"] == bound.bound_at(v, w, Ts, r)
    assert bound.bound_rule(v, w, Ts)[2] == (0.1 if reading == "position_degrees" else 0.3)
    if reading == "degrees":
        assert math.isnan(bound.bound_at(v, w, Ts, 0.2))
    d = bound.at_rest(v, w, bound.gamma_at_bound(v, w, over["k_max"]))
    assert d["fastest"] * Ts <= r + 1e-9


def test_literal_bound_is_the_a_qlpv_6_rule_not_the_at_rest_one():
    """The literal reading keeps k_max = 0.1 / Ts = 20 (A-QLPV-6); the at-rest rule would give
    22.06 -- reported in the table, not applied."""
    Ts = CONFIG["quasi_lpv"]["AAA"]["Ts_s"]
    assert CONFIG["quasi_lpv"]["AAA"]["k_max"] == pytest.approx(0.1 / Ts)
    assert bound.bound_rule(1.0, 1.0, Ts)[0] == 22.06
