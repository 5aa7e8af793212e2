"""The slow closed-loop pole of the quasi-LPV designs at rest (issue 23, part 4).

Derivation (the closed form the tests check)
--------------------------------------------
At rest (``dq = 0``, so ``C(q, 0) = 0``) the model (11) of every phase is, joint by joint, a
double integrator in the paper's velocity-first error state ``x = [de; e]`` (eq. (3)/(6)):
the computed-torque laws (4)/(8) cancel ``M`` and ``u`` is the error acceleration, so

    A = [[0, 0], [1, 0]],   B1 = B2 = b = [1; 0],   z = [v de; w e; u]   (C1 = diag(v, w)),

whatever ``q`` (``test_the_design_model_at_rest_is_three_double_integrators``). The stored
designs have ``v = w = 1`` (errors in rad); other readings of the weights change ``v, w``.

*The LMI at a fixed gamma.* With ``N = 0`` and ``dX = 0``, the Schur complement of LMI (12)
is ``AX + XA' - B2B2' + XC1'C1X + gamma^-2 B1B1' < 0``. With ``B1 = B2 = b`` the two ``bb'``
terms merge: ``AX + XA' - eps bb' + XC1'C1X < 0`` with ``eps = 1 - gamma^-2``. Multiplied on
both sides by ``P = X^-1``:

    A'P + PA - eps P bb' P + C1'C1 < 0,

the Riccati inequality of an LQR problem with ``Q = C1'C1`` and ``R = 1/eps``. Let ``P_eps``
be the stabilising solution of the equality and ``X_eps = P_eps^-1``. Every solution ``X`` of
the inequality has ``X < X_eps``: subtracting it from the equality, both in the X form, gives
with ``D = X_eps - X`` and ``At = A + X_eps C1'C1``: ``At D + D At' > D C1'C1 D >= 0``;
``At' = -P_eps (A - eps bb' P_eps) X_eps`` is similar to ``-(A - eps bb' P_eps)``, which is
anti-stable because ``P_eps`` is the stabilising solution; so ``At`` is anti-stable and
``D = int_0^inf e^{-At t} (At D + D At') e^{-At' t} dt > 0``. So the *central* controller
``K = b'P_eps`` (eq. (13), ``K = B2'X^-1``) is the LMI solution with the largest ``X`` (at
the boundary), i.e. the smallest gain that achieves ``gamma``.

*Solving the equality* with ``P = [[p1, p2], [p2, p3]]``: entry (2,2) gives
``w^2 - eps p2^2 = 0``, entry (1,1) ``2 p2 + v^2 - eps p1^2 = 0`` and entry (1,2)
``p3 = eps p1 p2`` (``P > 0``: ``det P = p2 (v^2 + p2) > 0``). The gain ``K = [p1, p2]`` is

    k_p = p2 = w / sqrt(eps),      k_v = p1 = sqrt((v^2 + 2 w / sqrt(eps)) / eps),

and the loop ``de' = -k_v de - k_p e`` has the poles of ``s^2 + k_v s + k_p``; the slow one is

    lambda_slow = (k_v - sqrt(k_v^2 - 4 k_p)) / 2
                = (k_p / k_v) * 2 / (1 + sqrt(1 - 4 k_p / k_v^2)),
    k_p / k_v   = w / sqrt(v^2 + 2 w / sqrt(eps)).

``k_p / k_v`` is the "about" of the issue: its leading term for ``4 k_p / k_v^2 << 1``
(``4 k_p / k_v^2 -> 2 eps`` as ``eps -> 0``, so it is ``eps / 2`` relatively low; at
``gamma = 1.25``, ``eps = 0.36``, it is 17 % low). The tests use the exact root. As
``gamma -> 1``: ``lambda_slow ~ sqrt(w / 2) eps^(1/4) -> 0`` while ``k_v ~ sqrt(2 w)
eps^(-3/4)`` grows. With three joints ``A = [[0, 0], [I, 0]]``, ``B = [I; 0]`` and
``C1 = diag(v I, w I)`` decouple into three copies: ``P_eps = [[p1 I, p2 I], [p2 I, p3 I]]``
and ``lambda_slow`` is a triple pole.

*Under the gain bound* ``X >= I / k_max`` (A-QLPV-6): every solution has ``X < X_eps``, and
``X_eps`` itself lies on the boundary of the LMI set, so the bound can be met at ``gamma``
iff ``lambda_min(X_eps) >= 1 / k_max``, i.e. ``lambda_max(P_eps) <= k_max``. The least
``gamma`` is ``gamma*`` with ``lambda_max(P_eps(gamma*)) = k_max``, and the optimum there is
``X_eps(gamma*)`` itself: the gamma-minimising design at rest *is* the central controller at
``gamma*``. (Why only ``X_eps``: a feasible ``X`` needs ``I / k_max <= X <= X_eps``, where
``X_eps - I / k_max`` has rank one at ``gamma*``; moving from ``X_eps`` along that direction
``d d'`` changes the Riccati expression to first order by ``-(At d d' + d d' At')``,
which is indefinite unless ``d`` is an eigenvector of ``At`` -- an argument, checked
numerically by the X-N test below.) The workflow's designs then back
``gamma`` off by 1 % and centre ``X`` (A-QLPV-9), which moves the slow pole away from the
closed form (zero-velocity AAA: 0.315 rad/s, central controller 0.297 at ``gamma*`` and 0.331
at ``1.01 gamma*``).

Which LMI machinery is checked
------------------------------
* the central controller: a plain cvxpy/Clarabel program "maximise trace X subject to LMI
  (12) at a fixed gamma" (the LMI at rest written out), whose ``X`` is then checked with the
  project's :func:`replicate.theory.lmi.certificate`; its slow pole matches the closed form
  within 2 % (SISO and three joints, several gamma and weights);
* the project's X-N iteration (:func:`replicate.theory.xn_iteration.xn_synthesis`, solver
  SCHUR_IPM as configured) on the at-rest model under ``X >= I / k_max``, without back-off
  and centring: its optimum is the closed-form ``gamma*`` and its slow pole the closed-form
  ``lambda_slow(gamma*)`` within 2 % (SISO and three joints);
* the stored designs ``results/gains/quasi_lpv/{AAA,APA_u,APA_l}.parquet`` (the certified
  designs, over the velocity box, built by the workflow): their slowest pole at rest is
  pinned (:data:`STORED_SLOWEST`), see :func:`test_stored_designs_slowest_pole_at_rest`.
"""

from __future__ import annotations

import math

import cvxpy as cp
import numpy as np
import pytest

from replicate.arm.model import nominal_parameters
from replicate.config import load_config
from replicate.controllers import quasi_lpv as qlpv
from replicate.core.io import load_gains
from replicate.theory import lmi, xn_iteration
from tests.conftest import ROOT
from tests.designs import quasi_lpv_design

CONFIG = load_config(ROOT)
DEG = 180.0 / math.pi


# ------------------------------------------------------------------ the closed form
def central_gains(gamma: float, v: float = 1.0, w: float = 1.0) -> tuple[float, float]:
    """``(k_v, k_p)`` of the central controller at ``gamma`` (module docstring).

    >>> kv, kp = central_gains(1.25)
    >>> round(kp, 4), round(kv, 4)            # eps = 0.36: k_p = 1 / 0.6
    (1.6667, 3.4694)
    """
    eps = 1.0 - gamma**-2
    return math.sqrt((v**2 + 2.0 * w / math.sqrt(eps)) / eps), w / math.sqrt(eps)


def slow_pole(gamma: float, v: float = 1.0, w: float = 1.0) -> float:
    """Decay rate of the slowest mode of the central controller: the small root of
    ``s^2 + k_v s + k_p``, or the real part ``k_v / 2`` when the roots are complex
    (``k_v^2 < 4 k_p``, e.g. gamma = 1.9 with unit weights).

    >>> round(slow_pole(1.25), 4), round(1 / math.sqrt(1 + 2 / 0.6), 4)  # exact, leading
    (0.576, 0.4804)
    >>> kv, kp = central_gains(1.9)
    >>> kv**2 < 4 * kp, round(slow_pole(1.9), 4) == round(kv / 2, 4)
    (True, True)
    """
    kv, kp = central_gains(gamma, v, w)
    disc = kv**2 - 4.0 * kp
    if disc < 0:
        return kv / 2.0
    return 2.0 * kp / (kv + math.sqrt(disc))  # = (kv - sqrt(kv^2 - 4 kp)) / 2, no cancellation


def central_P(gamma: float, v: float = 1.0, w: float = 1.0) -> np.ndarray:
    """``P_eps`` of one joint, ``[[p1, p2], [p2, eps p1 p2]]``."""
    eps = 1.0 - gamma**-2
    p1, p2 = central_gains(gamma, v, w)
    return np.array([[p1, p2], [p2, eps * p1 * p2]])


def gamma_star(k_max: float, v: float = 1.0, w: float = 1.0) -> float:
    """Least gamma with ``lambda_max(P_eps) <= k_max`` (bisection; lambda_max falls as gamma
    grows)."""
    lo, hi = 1.0 + 1e-12, 1e3
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if np.linalg.eigvalsh(central_P(mid, v, w))[-1] > k_max else (lo, mid)
    return hi


def at_rest(n_joints: int, v: float = 1.0, w: float = 1.0):
    """``A, B, C1`` of ``n_joints`` double integrators, state ``[de; e]`` (velocity first)."""
    na = n_joints
    A = np.zeros((2 * na, 2 * na))
    A[na:, :na] = np.eye(na)
    B = np.vstack([np.eye(na), np.zeros((na, na))])
    C1 = np.diag([v] * na + [w] * na)
    return A, B, C1


def lti_model(A, B, C1) -> lmi.LPVModel:
    n = A.shape[0]
    return lmi.LPVModel(A_of=lambda r: A[None], B1=B, B2=B, C1=C1,
                        C2=np.zeros((B.shape[1], n)), box=[[-1.0, 1.0]], rate_lower=[0.0],
                        rate_upper=[0.0], fbasis=lmi.Basis(("one",), 1),
                        gbasis=lmi.Basis(("one",), 1))


def slowest(A, B, K) -> float:
    ev = np.linalg.eigvals(A - B @ K)
    assert ev.real.max() < 0
    return float(-ev.real.max())


def central_lmi_X(A, B, C1, gamma: float, margin: float = 1e-6) -> np.ndarray:
    """maximise trace X subject to LMI (12) at rest (N = 0, dX = 0) at level ``gamma``."""
    n, q, p = A.shape[0], C1.shape[0], B.shape[1]
    X = cp.Variable((n, n), symmetric=True)
    E = A @ X + X @ A.T - B @ B.T
    F = cp.bmat([[E, X @ C1.T, B], [C1 @ X, -np.eye(q), np.zeros((q, p))],
                 [B.T, np.zeros((p, q)), -gamma**2 * np.eye(p)]])
    size = n + q + p
    prob = cp.Problem(cp.Maximize(cp.trace(X)),
                      [0.5 * (F + F.T) << -margin * np.eye(size), X >> margin * np.eye(n)])
    prob.solve(solver=cp.CLARABEL)
    assert prob.status == cp.OPTIMAL, prob.status
    return np.asarray(X.value)


# ------------------------------------------------------------------ tests
def test_the_design_model_at_rest_is_three_double_integrators():
    """The AAA model (11) of the design (velocity mode zero) at rest, anywhere in the box:
    A = [[0, 0], [I, 0]], B1 = B2 = [I; 0], C1 = I (v = w = 1)."""
    p = {**CONFIG["quasi_lpv"]["AAA"], "solver": CONFIG["quasi_lpv"]["solver"],
         "seed": CONFIG["seed"]}
    model, _ = qlpv.build_model(qlpv.parse_params("AAA", p), nominal_parameters(), "zero")
    A, B, C1 = at_rest(3)
    for rho in ([0.0, 0.0], [0.5, -0.4]):
        np.testing.assert_allclose(model.frozen_A(np.array([rho]))[0, 0], A, atol=1e-12)
    np.testing.assert_array_equal(model.B1, B)
    np.testing.assert_array_equal(model.B2, B)
    np.testing.assert_array_equal(model.C1, C1)


@pytest.mark.parametrize("n_joints", [1, 3])
@pytest.mark.parametrize("gamma, v, w", [(1.05, 1.0, 1.0), (1.25, 1.0, 1.0), (1.9, 1.0, 1.0),
                                         (1.25, DEG, DEG), (1.25, 1.0, DEG)])
def test_closed_form_slow_pole_matches_the_central_lmi_solution(n_joints, gamma, v, w):
    """The largest-X solution of LMI (12) at rest has the closed-form gains and slow pole
    (within 2 %, the issue's tolerance; the solver gets well within it)."""
    A, B, C1 = at_rest(n_joints, v, w)
    X = central_lmi_X(A, B, C1, gamma)
    cert = lmi.certificate(lti_model(A, B, C1), np.zeros((1, 1)), Xc=X[None], gamma=gamma)
    assert cert.passed  # the project's assembly of (12) agrees that X solves it
    K = B.T @ np.linalg.inv(X)  # eq. (13) with C2 = 0
    kv, kp = central_gains(gamma, v, w)
    I = np.eye(n_joints)
    np.testing.assert_allclose(K, np.hstack([kv * I, kp * I]), rtol=0.02, atol=0.02 * kp)
    lam = slowest(A, B, K)
    assert lam == pytest.approx(slow_pole(gamma, v, w), rel=0.02)
    # the slow pole is a triple pole with three joints (the joints decouple)
    ev = np.sort(-np.linalg.eigvals(A - B @ K).real)
    np.testing.assert_allclose(ev[:n_joints], lam, rtol=0.02)


def test_slow_pole_vanishes_like_eps_to_the_quarter_as_gamma_tends_to_one():
    """Both asymptotes of the module docstring, and the leading term k_p / k_v."""
    for gamma in (1.001, 1.0001):
        eps = 1 - gamma**-2
        kv, kp = central_gains(gamma)
        assert slow_pole(gamma) == pytest.approx(math.sqrt(0.5) * eps**0.25, rel=0.05)
        assert kv == pytest.approx(math.sqrt(2.0) * eps**-0.75, rel=0.05)
        assert kp / kv == pytest.approx(slow_pole(gamma), rel=eps)  # leading term: eps/2 off
    assert slow_pole(1.25) / (central_gains(1.25)[1] / central_gains(1.25)[0]) == \
        pytest.approx(1.199, abs=1e-3)  # 17 % above k_p / k_v at gamma = 1.25


@pytest.mark.parametrize("n_joints", [1, 3])
def test_xn_iteration_under_the_gain_bound_reaches_the_closed_form_gamma(n_joints):
    """The project's X-N iteration on the at-rest model with X >= I / k_max (k_max = 20, the
    stored designs' bound) stops at gamma* with lambda_max(P_eps(gamma*)) = k_max, with the
    central controller's gains and slow pole; the zero-velocity designs of
    docs/quasi_lpv_gamma.md (AAA, APA_u: X-N optimum 1.0180) are this problem."""
    k_max = CONFIG["quasi_lpv"]["AAA"]["k_max"]
    A, B, C1 = at_rest(n_joints)
    m = lti_model(A, B, C1)
    opts = CONFIG["quasi_lpv"]["AAA"]["solver_options"]["SCHUR_IPM"]
    res = xn_iteration.xn_synthesis(m, lmi.grid_points(m.box, 2), x_min=1.0 / k_max,
                                    xn_iterations=0, centre=False, options=opts)
    g = gamma_star(k_max)
    assert g == pytest.approx(1.0180, abs=5e-5)
    assert res.gamma_opt == pytest.approx(g, rel=2e-4)
    # the gamma-minimising design at rest is the central controller at gamma*
    K = m.gain(res.Xc[0])
    kv, kp = central_gains(g)
    I = np.eye(n_joints)
    np.testing.assert_allclose(K, np.hstack([kv * I, kp * I]), rtol=0.02, atol=0.02 * kp)
    assert slowest(A, B, K) == pytest.approx(slow_pole(g), rel=0.02)


# ------------------------------------------------------------------ the stored designs
GAINS = ROOT / "results" / "quasi_lpv_readings" / "literal" / "gains"
"""The literal reading's stored designs (``snakemake --cores 1 quasi_lpv_readings``; the
workflow's default reading is another, A-QLPV-18): the issue's measurements are of these."""

STORED_SLOWEST = {"AAA": 0.1259, "APA_u": 0.1902, "APA_l": 0.2524}
# re-pinned after the analytic-centre selection of A-QLPV-19 (before: 0.1133 / 0.1604 / 0.2279;
# a different, now unique, X inside the same feasible set: the design change the 3 % is for)
"""Slowest closed-loop pole (rad/s, decay rate) at rest of the stored certified designs
(``snakemake --cores 1 results/gains/quasi_lpv/<phase>.parquet``, SCHUR_IPM, config as
committed). The other slow poles, one per controlled joint, are not pinned: AAA 0.1599 /
0.3337, APA_u 0.3829, APA_l 0.3248 in the workflow's files, which Snakemake makes with one
BLAS thread (it sets ``OMP_NUM_THREADS`` etc. to the job's threads); the same command with
two BLAS threads gives AAA 0.1134 / 0.1675 / 0.3334 (the issue's -0.113, -0.168, -0.334)
with the same gamma to 1e-8. The second slow pole moves by 4.7 % with the floating-point
path of the solve, the slowest by 0.14 %. (With one thread the command reproduces the stored
file bit for bit.) The fast poles are 8.9-19 rad/s. Central controller at the same gamma
(closed form): 0.577 (AAA, gamma 1.251), 0.526 (APA_u, 1.181), 0.393 (APA_l, 1.058): the
stored loops are 1.7-5 times slower (issue 23)."""

STORED_RTOL = 0.03
"""Tolerance of the pin, derived from what moves the slow pole. It is not fixed by gamma: the
centring step (A-QLPV-9) picks one ``X`` inside the feasible set at the backed-off level,
and which one moves the slow pole while gamma stays put. Measured in issue 23 (``design``
from the committed config with one setting changed; slowest pole, APA_l / APA_u, stored
0.22789 / 0.16043, reproduced to five digits by the unchanged config):

* numerical settings of the same design -- ``xn_rtol`` 1e-3 instead of 1e-4, ``lmi_margin``
  1e-6 instead of 1e-7: 0.22789 / 0.16044, at most 1e-4 relative; two BLAS threads instead
  of one (AAA, :data:`STORED_SLOWEST`): 0.14 %;
* changes of the design -- solver CLARABEL instead of SCHUR_IPM (same gamma): 0.2101 /
  0.1550 (-7.8 % / -3.4 %); back-off 0.005 instead of 0.01: 0.2032 / 0.1436 (-11 %);
  back-off 0.02: 0.2826 / 0.1882 (+24 % / +17 %).

3 % lies between the two groups: 20 times the largest numerical spread, below the smallest
design change measured (3.4 %). A rebuild of the same design passes; a different design
fails and is re-pinned deliberately (AAA was not varied: its design takes minutes per
run)."""


def _K_at_rest(ctrl) -> np.ndarray:
    """The gain of eq. (13) that the controller applies at rho = 0, column by column."""
    n = 2 * len(ctrl.c)
    return np.column_stack([-ctrl.feedback(e)[0] for e in np.eye(n)])


def _check_pinned(ctrl, phase: str) -> None:
    na = len(ctrl.c)
    A, B, _ = at_rest(na)
    ev = np.linalg.eigvals(A - B @ _K_at_rest(ctrl))
    assert np.all(ev.real < 0) and np.abs(ev.imag).max() < 1e-9
    decay = np.sort(-ev.real)
    assert decay[0] == pytest.approx(STORED_SLOWEST[phase], rel=STORED_RTOL)
    assert decay[na:].min() > 8.0  # the fast poles, near ||K|| <= k_max = 20
    # slower than the central controller at the design's own gamma (closed form)
    assert decay[0] < slow_pole(ctrl.gamma)


@pytest.mark.parametrize("phase", list(STORED_SLOWEST))
def test_stored_designs_slowest_pole_at_rest(phase):
    """The loop A(0) - B K(0) of the stored design at rest (dq = 0, rho = 0): all poles real
    and stable, the slowest the pinned one (the issue measured -0.113 for AAA)."""
    path = GAINS / f"{phase}.parquet"
    if not path.exists():
        pytest.skip(f"{path.relative_to(ROOT)} not built (snakemake --cores 1 "
                    f"{path.relative_to(ROOT)})")
    _check_pinned(qlpv.controller_from_gains(load_gains(path), phase, nominal_parameters()),
                  phase)


@pytest.mark.slow
@pytest.mark.parametrize("phase", list(STORED_SLOWEST))
def test_the_configured_design_has_the_pinned_slow_poles(phase, tmp_path):
    """The same pin on a design made here from config/config.yaml as the workflow makes it
    (no stored file needed; 0.5-3 min per phase)."""
    from replicate.core.io import write_gains

    p = {**CONFIG["quasi_lpv"][phase], "solver": CONFIG["quasi_lpv"]["solver"],
         "seed": CONFIG["seed"]}  # the literal reading: the base settings, no overrides
    # made once for every test that checks it (tests/designs.py; the readings table test
    # checks the same design). Without the infimum solve: a separate solve that gives only
    # the stored gamma_infimum, not X(rho), so not the gains checked here.
    d = quasi_lpv_design(phase, p, nominal_parameters())
    path = tmp_path / f"{phase}.parquet"
    write_gains(path, qlpv.gains_entries(d), metadata=d.metadata)
    _check_pinned(qlpv.controller_from_gains(load_gains(path), phase, nominal_parameters()),
                  phase)
