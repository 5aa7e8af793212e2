"""The UArm II model against a symbolic Lagrangian derivation (sympy) and its properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from replicate.arm import model
from tests.conftest import ROOT

P = model.nominal_parameters()
angles = st.floats(-np.pi, np.pi, allow_nan=False)
rates = st.floats(-5.0, 5.0, allow_nan=False)
state = st.tuples(*[angles] * 3, *[rates] * 3)


def _lagrangian_matrices():
    """M and C (Christoffel) of the planar 3-link arm, derived from the kinetic energy."""
    import sympy as sp  # here, not at collection: 0.8 s on each test worker

    q = sp.symbols("q1:4")
    dq = sp.symbols("dq1:4")
    m, inertia, L, lc = P.m, P.I, P.L, P.lc
    th = [q[0], q[0] + q[1], q[0] + q[1] + q[2]]
    T = 0
    for k in range(3):
        x = sum(L[i] * sp.cos(th[i]) for i in range(k)) + lc[k] * sp.cos(th[k])
        y = sum(L[i] * sp.sin(th[i]) for i in range(k)) + lc[k] * sp.sin(th[k])
        J = sp.Matrix([x, y]).jacobian(q)
        v = J * sp.Matrix(dq)
        T += sp.Rational(1, 2) * m[k] * (v.T * v)[0] + sp.Rational(1, 2) * inertia[k] * sum(
            dq[: k + 1]
        ) ** 2
    M = sp.hessian(T, dq)
    C = sp.zeros(3, 3)
    for k in range(3):
        for j in range(3):
            C[k, j] = sum(
                sp.Rational(1, 2)
                * (sp.diff(M[k, j], q[i]) + sp.diff(M[k, i], q[j]) - sp.diff(M[i, j], q[k]))
                * dq[i]
                for i in range(3)
            )
    return sp.lambdify([q, dq], M, "numpy"), sp.lambdify([q, dq], C, "numpy")


@pytest.fixture(scope="module")
def lagrange():
    return _lagrangian_matrices()


def test_table1_loaded_from_data():
    assert P.m == (0.850, 0.850, 0.625)
    assert P.I == (0.0153, 0.0100, 0.0100)
    assert P.F == (0.28, 0.18, 0.10)


def test_inertia_and_coriolis_equal_lagrangian_derivation(lagrange):
    M_sym, C_sym = lagrange
    rng = np.random.default_rng(1)
    for _ in range(50):
        q, dq = rng.uniform(-np.pi, np.pi, 3), rng.uniform(-3, 3, 3)
        np.testing.assert_allclose(model.inertia(q), np.array(M_sym(q, dq), float), atol=1e-14)
        np.testing.assert_allclose(
            model.coriolis(q, dq), np.array(C_sym(q, dq), float), atol=1e-14
        )


def test_printed_m12_differs_from_derivation(lagrange):
    """The erratum of data/errata.csv: the printed factor 2 in M12 is wrong."""
    M_sym, _ = lagrange
    q = np.array([0.0, 0.4, 0.2])
    printed = model.printed_inertia(q)
    derived = np.array(M_sym(q, np.zeros(3)), float)
    assert abs(printed[0, 1] - derived[0, 1]) == pytest.approx(
        P.m[1] * P.L[0] * P.lc[1] * np.cos(0.4), rel=1e-12
    )


def test_public_functions_use_nominal_parameters_by_default():
    q, dq = np.array([0.1, 0.2, 0.3]), np.array([0.3, -0.2, 0.1])
    assert model.inertia(q).shape == (3, 3)
    assert model.coriolis(q, dq).shape == (3, 3)
    np.testing.assert_array_equal(model.inertia(q), model.inertia(q, P))


@settings(max_examples=200, deadline=None)
@given(state)
def test_inertia_symmetric_positive_definite(x):
    M = model.inertia(np.array(x[:3]))
    np.testing.assert_allclose(M, M.T, atol=0)
    assert np.linalg.eigvalsh(M).min() > 1e-4


@settings(max_examples=200, deadline=None)
@given(state)
def test_mdot_minus_2c_is_skew_symmetric(x):
    q, dq = np.array(x[:3]), np.array(x[3:])
    Mdot = np.tensordot(dq, model.inertia_derivative(q), axes=1)
    S = Mdot - 2 * model.coriolis(q, dq)
    np.testing.assert_allclose(S, -S.T, atol=1e-12)


def test_printed_inertia_breaks_skew_symmetry():
    q, dq = np.array([0.1, 0.7, -0.3]), np.array([0.5, 1.0, -0.8])
    h = 1e-6
    Mdot = (model.printed_inertia(q + h * dq) - model.printed_inertia(q - h * dq)) / (2 * h)
    S = Mdot - 2 * model.coriolis(q, dq)
    assert np.abs(S + S.T).max() > 1e-3


def test_inertia_derivative_matches_finite_differences():
    q = np.array([0.3, -0.9, 1.2])
    h = 1e-6
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        fd = (model.inertia(q + e) - model.inertia(q - e)) / (2 * h)
        np.testing.assert_allclose(model.inertia_derivative(q)[k], fd, atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(state, st.tuples(*[st.floats(-2, 2)] * 3))
def test_forward_dynamics_inverts_inverse_dynamics(x, tau):
    q, dq = np.array(x[:3]), np.array(x[3:])
    ddq = model.forward_dynamics(q, dq, np.array(tau))
    np.testing.assert_allclose(model.inverse_dynamics(q, dq, ddq), tau, atol=1e-10)


def test_gravity_is_zero_horizontal_arm():
    assert not np.any(model.gravity(np.array([0.3, 1.0, -2.0])))


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [("m", (-0.85, 0.85, 0.625), "m\\[1\\] = -0.85: must be > 0"),
     ("I", (0.0153, 0.0, 0.01), "I\\[2\\] = 0.0: must be > 0"),
     ("F", (0.28, 0.18, -0.1), "F\\[3\\] = -0.1: must be >= 0")],
)
def test_illegal_parameters_are_named(field, value, match):
    kwargs = {k: getattr(P, k) for k in ("m", "I", "L", "lc", "F")}
    kwargs[field] = value
    with pytest.raises(ValueError, match=match):
        model.ArmParameters(**kwargs)


def test_parameter_file_with_negative_mass(tmp_path):
    bad = tmp_path / "p.csv"
    text = (model.data_dir() / "uarm2_parameters.csv").read_text().replace("0.850", "-0.850", 1)
    bad.write_text(text)
    with pytest.raises(ValueError, match="must be > 0"):
        model.load_parameters(bad)


def test_missing_parameter_file_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"absent\.csv: Table I parameter file not found"):
        model.load_parameters(tmp_path / "absent.csv")


def test_nominal_parameters_ignore_the_environment(tmp_path, monkeypatch):
    """Table I comes from the package's data/uarm2_parameters.csv; the removed
    REPLICATE_PARAMETERS / REPLICATE_DATA variables have no effect."""
    monkeypatch.setenv("REPLICATE_PARAMETERS", str(tmp_path / "absent.csv"))
    monkeypatch.setenv("REPLICATE_DATA", str(tmp_path))
    model.nominal_parameters.cache_clear()
    try:
        shipped = model.load_parameters(ROOT / "data" / "uarm2_parameters.csv")
        assert model.nominal_parameters() == shipped == P
        assert model.data_dir() == ROOT / "data"
    finally:
        model.nominal_parameters.cache_clear()


def test_payload_moves_centre_of_mass_outwards():
    heavy = model.perturbed_parameters(P, payload_kg=0.2)
    assert heavy.m[2] == pytest.approx(P.m[2] + 0.2)
    assert P.lc[2] < heavy.lc[2] < P.L[2]
    assert model.inertia(np.zeros(3), heavy)[2, 2] > model.inertia(np.zeros(3))[2, 2]
    with pytest.raises(ValueError, match="plant.mass_scale"):
        model.perturbed_parameters(P, mass_scale=-1)
