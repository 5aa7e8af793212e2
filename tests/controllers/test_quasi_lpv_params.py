"""The weights of the performance output of a quasi-LPV reading (A-QLPV-17): parsed, placed
in C1, designed and certified (coarse grid, L = 3, to keep the file fast)."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from replicate.arm import model as arm
from replicate.config import load_config
from replicate.controllers import quasi_lpv as qlpv
from replicate.controllers.quasi_lpv_params import parse_params, z_weights
from replicate.studies.quasi_lpv_readings import readings as qr
from replicate.theory import lmi
from tests.conftest import ROOT

CONFIG = load_config(ROOT)
ARM = arm.nominal_parameters()
DEG = 180.0 / math.pi


def reading_params(reading: str, phase: str, **over) -> dict:
    q = CONFIG["quasi_lpv"]
    p = copy.deepcopy({**qr.phase_settings(q, reading, phase), "solver": q["solver"],
                       "seed": CONFIG["seed"]})
    p.update(over)
    return p


COARSE = {"L": 3, "xn_iterations": 0, "certificate": {"refine": 2, "random_points": 20}}


def test_z_weights_units_and_weights():
    assert z_weights("AAA", {}) == (1.0, 1.0)
    assert z_weights("AAA", {"velocity_unit": "deg", "position_weight": 2.0}) == \
        pytest.approx((DEG, 2.0))
    with pytest.raises(ValueError, match="position_unit"):
        z_weights("AAA", {"position_unit": "grad"})
    with pytest.raises(ValueError, match="keys"):
        z_weights("AAA", {"unit": "deg"})


@pytest.mark.parametrize("reading", ["literal", "degrees", "position_degrees"])
def test_readings_weight_c1_of_the_model(reading):
    spec = parse_params("APA_l", reading_params(reading, "APA_l"))
    model, _ = qlpv.build_model(spec, ARM)
    v, w = {"literal": (1, 1), "degrees": (DEG, DEG), "position_degrees": (1, DEG)}[reading]
    np.testing.assert_allclose(model.C1, np.diag([v, v, w, w]))


@pytest.mark.slow
@pytest.mark.parametrize("reading", ["position_degrees", "degrees"])
def test_weighted_design_is_certified_and_its_gamma_is_tight(reading):
    """The design passes its certificate at its gamma over the velocity box; with the same X
    the LMI fails below the X-step optimum (gamma / (1 + backoff)), so the stored gamma is the
    design's, not a loose bound; the gain bound holds; the metadata records the weights."""
    d = qlpv.design("AAA", reading_params(reading, "AAA", **COARSE), ARM, with_infimum=False)
    assert d.certificate.passed and d.spec.velocity_mode == "vertices"
    low = lmi.certificate(d.model, qlpv.check_points(d.spec), d.result.Xc, d.result.Nc,
                          d.result.gamma_opt * 0.99)
    assert not low.passed
    k_max = CONFIG["quasi_lpv"]["readings"][reading]["k_max"]
    assert d.metadata["k_max"] == k_max
    assert np.linalg.eigvalsh(d.result.Xc[0] + d.result.Xc[1:].sum(0)).min() >= 1 / k_max - 1e-9
    assert d.metadata["z_weights"]["position"] == pytest.approx(DEG)
    # the weights raise the position gain: k_p >= w at rest (the LQR limit, issue 23)
    k0 = d.K_grid[np.argmin(np.abs(d.rho_grid).sum(1))]
    assert np.all(np.diag(k0[:, k0.shape[0]:]) >= DEG * (1 - 1e-3))
    # A-QLPV-20: the degrees reading's set of certificates at the backed-off level is
    # thinner than the solver's tolerance (its deepest point is not resolved), so its
    # selection starts from the centring optimum; position_degrees' from the margin program
    starts = [h["start"] for h in d.result.history if h["step"] == "select-X"]
    assert starts == (["warm"] if reading == "degrees" else ["margin"])
    assert d.result.margin > 0 and (d.result.margin < 1e-6) == (reading == "degrees")
