"""The readings table: the slowest pole at rest, the rule of A-QLPV-16, and the slowest pole
of every reading's design pinned (A-QLPV-18)."""

from __future__ import annotations

import numpy as np
import pytest

from replicate.arm import model as arm
from replicate.config import load_config
from replicate.controllers import quasi_lpv as qlpv
from replicate.studies.quasi_lpv_readings import readings as qr
from replicate.studies.quasi_lpv_readings.table import TIE_ORDER, score_rule, slowest_pole
from tests.conftest import ROOT
from tests.designs import quasi_lpv_design

CONFIG = load_config(ROOT)


def test_slowest_pole_is_the_decay_rate_at_rho_zero():
    A = np.zeros((2, 2, 2))
    A[:, 1, 0] = 1.0
    K = np.array([[[3.0, 2.0]], [[100.0, 1.0]]])  # s^2 + 3 s + 2 = (s + 1)(s + 2) at rho = 0
    B2 = np.array([[1.0], [0.0]])
    rho = np.array([[[0.0]], [[0.5]]])
    assert slowest_pole(A, K, B2, rho) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="rho = 0"):
        slowest_pole(A, K, B2, rho + 0.1)


def test_rule_takes_the_highest_eligible_score_then_the_literal_text():
    rows = [{"reading": "degrees", "eligible": True, "score": 6},
            {"reading": "position_degrees", "eligible": True, "score": 6},
            {"reading": "literal", "eligible": True, "score": 5}]
    assert score_rule(rows) == "position_degrees"  # tie: one departure before two
    rows[1]["eligible"] = False  # a design that fails its certificate is out
    assert score_rule(rows) == "degrees"
    rows[0]["score"] = 4
    assert score_rule(rows) == "literal"
    assert score_rule([{**r, "eligible": False} for r in rows]) is None
    assert set(TIE_ORDER) == set(qr.reading_names(CONFIG["quasi_lpv"]))


SLOWEST_POLE_1_S = {  # the stored designs after the analytic-centre selection (A-QLPV-19)
    ("literal", "AAA"): 0.1276, ("literal", "APA_u"): 0.1981, ("literal", "APA_l"): 0.2525,
    ("degrees", "AAA"): 0.9756, ("degrees", "APA_u"): 0.9769, ("degrees", "APA_l"): 0.9796,
    ("position_degrees", "AAA"): 5.145, ("position_degrees", "APA_u"): 5.355,
    ("position_degrees", "APA_l"): 5.168,
}

GAMMA = {  # the same designs: gamma (unchanged by the selection step, A-QLPV-19)
    ("degrees", "AAA"): 3.05192, ("degrees", "APA_u"): 1.8894, ("degrees", "APA_l"): 1.3308,
    ("literal", "AAA"): 1.25089, ("literal", "APA_u"): 1.1809, ("literal", "APA_l"): 1.05785,
    ("position_degrees", "AAA"): 2.51825, ("position_degrees", "APA_u"): 1.75911,
    ("position_degrees", "APA_l"): 1.29889,
}


@pytest.mark.slow
@pytest.mark.parametrize(("reading", "phase"), list(SLOWEST_POLE_1_S))
def test_slowest_pole_of_each_reading_is_pinned(reading, phase):
    """The design of ``phase`` in ``reading`` (full grid, as the workflow makes it) passes its
    certificate, reproduces its gamma (relative 1e-3: the X-N loop stops when gamma changes by
    less than xn_rtol = 1e-4, the solver's gap tolerance is 1e-6) and has the slowest
    closed-loop pole at rest of the table.

    Tolerance 2 %: the design is deterministic, but what a rerun on another machine may
    change is the centred X, which lies anywhere in the set of certificates at the backed-off
    level gamma = (1 + backoff) gamma_opt (A-QLPV-9); that set's relative width is of the order
    of the back-off, 1 %, and the slowest pole, ~ k_p / k_v at rest (issue 23), is a ratio of
    two gains each moved by at most that: 2 %."""
    q = CONFIG["quasi_lpv"]
    params = {**qr.phase_settings(q, reading, phase), "solver": q["solver"],
              "seed": CONFIG["seed"]}
    # made once for every test that checks it (tests/designs.py): the default reading's are
    # those of tests/controllers/test_quasi_lpv_pinned.py, the literal reading's those of
    # tests/controllers/test_quasi_lpv_poles.py
    d = quasi_lpv_design(phase, params, arm.nominal_parameters())
    gains = qlpv.gains_entries(d)
    got = slowest_pole(gains["A"], gains["K"], gains["B2"], gains["rho"])
    assert d.certificate.passed
    assert d.result.gamma == pytest.approx(GAMMA[(reading, phase)], rel=1e-3)
    assert got == pytest.approx(SLOWEST_POLE_1_S[(reading, phase)], rel=0.02)


def test_section_names_the_rules_choice_and_flags_a_default_that_does_not_follow_it():
    from replicate.studies.quasi_lpv_readings.table import markdown, section

    rows = [{"reading": "literal", "description": "d1", "default": True, "score": 6,
             "gamma_AAA": 1.25, "rule_choice": False},
            {"reading": "position_degrees", "description": "d2", "default": False,
             "score": 8, "gamma_AAA": float("inf"), "rule_choice": True}]
    text = section(rows)
    assert text.startswith("## ") and "chooses **position_degrees**" in text
    assert "does not follow the rule" in text
    assert "| gamma_AAA | 1.25 | ∞ |" in markdown(rows)
    rows[0]["default"], rows[1]["default"] = False, True
    assert "does not follow" not in section(rows)
