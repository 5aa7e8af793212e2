"""Outside-envelope accounting of quasi-LPV runs (A-QLPV-14): a run pushed out of the design
box and beyond the velocity bound is counted sample by sample, the controller's own flags
agree with the a posteriori check, and LMI (12) at the arm's state agrees with the design's
certificate where the two coincide."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from replicate.arm import model as arm
from replicate.arm.trajectory import Quintic
from replicate.config import load_config
from replicate.controllers import quasi_lpv as qlpv
from replicate.controllers import quasi_lpv_envelope as env
from replicate.core.io import load_gains, read_gains, write_gains
from replicate.simulation.simulate import FixedReference, Phase, Simulation
from replicate.theory import lmi
from tests.conftest import ROOT
from tests.designs import quasi_lpv_synthesis

CONFIG = load_config(ROOT)
ARM = arm.nominal_parameters()
DEG = np.pi / 180.0


@pytest.fixture(scope="module")
def design_file(tmp_path_factory):
    """A coarse certified AAA design (L = 3, one X-N pass) written as the workflow does."""
    p = copy.deepcopy({**CONFIG["quasi_lpv"]["AAA"], "solver": CONFIG["quasi_lpv"]["solver"],
                       "seed": CONFIG["seed"], "L": 3, "xn_iterations": 1})
    res = quasi_lpv_synthesis("AAA", p, ARM)  # designed once per inputs (tests/designs.py)
    path = tmp_path_factory.mktemp("envelope") / "AAA.parquet"
    write_gains(path, res.gains, metadata=res.file_metadata())
    return path


def run(design_file, q0_deg, dq0_deg_s, t_end=1.0):
    ctrl = qlpv.controller_from_gains(load_gains(design_file), "AAA", ARM)
    ref = Quintic(np.zeros(3), np.radians([10.0, 10.0, 10.0]), [0.8, 0.8, 0.8])
    sim = Simulation(phases=[Phase("AAA", ctrl, reference=FixedReference(ref))], t_end=t_end,
                     Ts=0.005, q0=np.radians(q0_deg), dq0=np.radians(dq0_deg_s), substeps=5)
    return sim.run().frame


def test_a_run_pushed_out_of_the_box_is_counted(design_file):
    """Start 36 deg off on joint 2 (rho box +-30 deg) and at 90 deg/s on joint 1 (bound 60):
    the first samples are outside, the run comes back; both the controller's columns and
    the a posteriori check count the same samples."""
    frame = run(design_file, [0.0, 36.0, 0.0], [90.0, 0.0, 0.0])
    designs = {"AAA": read_gains(design_file)}
    checks = env.sample_checks(frame, designs, ARM)
    assert len(checks) == len(frame)
    # the controller's per-sample flags are the a posteriori ones
    np.testing.assert_array_equal(checks["outside_box"], frame["lpv_clipped"])
    np.testing.assert_array_equal(checks["outside_velocity"], frame["lpv_outside_velocity"])
    np.testing.assert_array_equal(checks["outside_envelope"], frame["lpv_outside_envelope"])
    # independent oracle of the flags from the raw columns
    err2 = np.abs(np.degrees(frame["q2"] - frame["qd2"]))
    err3 = np.abs(np.degrees(frame["q3"] - frame["qd3"]))
    box = (err2 > 30.0) | (err3 > 30.0)
    vel = (np.abs(np.degrees(frame[["dq1", "dq2", "dq3"]].to_numpy())) > 60.0).any(axis=1)
    np.testing.assert_array_equal(checks["outside_box"].to_numpy() == 1.0, box)
    np.testing.assert_array_equal(checks["outside_velocity"].to_numpy() == 1.0, vel)
    assert checks["outside_envelope"].iloc[0] == 1.0 and checks["outside_envelope"].iloc[-1] == 0
    rows = env.run_rows(checks, "pushed", "quasi_lpv", "certified")
    whole = rows[-1]
    assert whole["phase"] == "all" and whole["samples"] == len(frame)
    frac = whole["fraction_outside_envelope"]
    assert 0.0 < frac < 1.0 and frac == pytest.approx(float((box | vel).mean()))
    assert whole["fraction_outside_box"] >= whole["fraction_outside_velocity"] > 0.0


def test_a_run_inside_the_envelope_counts_nothing(design_file):
    frame = run(design_file, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], t_end=0.5)
    checks = env.sample_checks(frame, {"AAA": read_gains(design_file)}, ARM)
    whole = env.run_rows(checks, "inside", "quasi_lpv", "certified")[-1]
    for flag in env.FLAGS:
        assert whole[f"fraction_{flag}"] == 0.0, flag
    assert whole["max_lmi_eig"] < 0
    assert frame["lpv_outside_envelope"].max() == 0.0


def test_lmi_at_the_arm_state_equals_the_certificate_where_they_coincide(design_file):
    """With the reference at 0, q = rho (design_q = 0) and dq at a velocity vertex, and
    d rho/dt at a rate vertex, LMI (12) at the arm's state is the certificate's LMI at that
    point and vertices (evaluated by a different path: reduced_dynamics at the measured q
    versus build_model)."""
    gains, meta = read_gains(design_file)
    p = meta["params"]
    spec = qlpv.parse_params("AAA", p)
    model, _ = qlpv.build_model(spec, ARM)
    d = env._Design(gains, meta, ARM)
    rng = np.random.default_rng(7)
    rho = spec.box[:, 0] + (spec.box[:, 1] - spec.box[:, 0]) * rng.random((5, 2))
    pts = model.at(rho)
    X, dX = lmi.x_of(pts, np.asarray(gains["X_i"]))
    F = lmi.lmi12(model, pts, X, dX, np.zeros_like(X), float(gains["gamma"][0, 0]) ** 2)
    want = np.linalg.eigvalsh(F)[..., -1]  # (K, V, R)
    verts = np.array(qlpv.build_model(spec, ARM)[1]["velocity_vertices_rad_s"])
    for k in range(len(rho)):
        for v in (0, len(verts) - 1):
            for r in (0, 3):
                q = np.array([0.0, rho[k, 0], rho[k, 1]])
                nu = model.rates[r]
                got = d.lmi_max_eig(rho[k:k + 1], d.frozen_A(q[None], verts[v][None]),
                                    nu[None])
                assert got[0] == pytest.approx(want[k, v, r], abs=1e-10)


def test_velocity_ranges_from_the_metadata():
    meta = {"certified_envelope": {"velocity_range_rad_s": [[-1.0, 1.0], None, [-2.0, 2.0]]}}
    r = env.velocity_ranges(meta)
    assert np.isnan(r[1]).all() and r[2].tolist() == [-2.0, 2.0]
    assert env.outside_velocity([0.0, 50.0, -1.9], r) == 0.0  # the locked joint is not in A
    assert env.outside_velocity([1.1, 0.0, 0.0], r) == 1.0
    assert np.isnan(env.outside_velocity([0.0, 0.0, 0.0], env.velocity_ranges({})))
