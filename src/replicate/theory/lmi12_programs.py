"""LMI (12) of Theorem IV.1 as congruence LMI programs: the three solves of the X-N iteration.

LMI (12) ``[[F11, [B1; 0]], [[B1; 0]', -gamma^2 I]] < 0`` with
``F11 = [[E, X C1'], [C1 X, -I]]`` holds, since ``-gamma^2 I < 0``, exactly when its Schur
complement does:

    F'(X, mu) = F11 + mu [B1; 0] [B1; 0]' < 0,     mu = gamma^-2,

which is affine in ``(X, mu)`` and ``n + q`` instead of ``n + q + p`` rows (AAA: 12 instead
of 15; the interior-point work per block scales with the cube). The programs below impose
``F' <= -margin I`` at every point, A-vertex and rate vertex, ``mu >= 0``, and *maximise*
``mu``: the same optimum ``gamma = mu^-1/2`` as minimising ``gamma^2`` in (12) (``mu = 0``
would mean no finite gamma). Each builder also gives (12) as printed (``form="literal"``:
``gamma^2`` minimised, ``-gamma^2 E3 E3'`` with ``E3 = [0; 0; I]``), which Clarabel and SCS
solve more reliably (on the reduced AAA problem Clarabel stops "AlmostSolved").
With ``E1 = [I; 0]``,

    F' = C_kvr + P X E1' + E1 X P' - E1 (sum_d nu_d dX/drho_d) E1' + mu [B1; 0] [B1; 0]',
    P = [Ahat + N; C1],   C_kvr = [[-B2 B2', 0], [0, -I]],

so with ``X(rho) = sum_i f_i(rho) X_i`` every ``X_i`` enters as ``L_i X_i E1' + E1 X_i L_i'``
with ``L_i = f_i P - (1/2) (sum_d nu_d df_i/drho_d) E1``, and (N-step) every ``N_i`` as
``g_i E1 X r' N_i E1' + (transpose)`` (``N(rho) = sum_i g_i N_i' r(rho)``, ``N_i`` of shape
(P, n) as stored in ``Nc``). :func:`x_program`, :func:`centre_program` and
:func:`n_program` build these :class:`~replicate.theory.congruence_lmi.
CongruenceProgram` s; their blocks are ordered (point, A-vertex, rate vertex) as in
:func:`replicate.theory.lmi.lmi12`, which builds the constant term; ``theta`` lists the
``X_i`` upper triangles (or the ``N_i`` row-major), then ``mu`` (or ``t``). Every route of
:class:`~replicate.theory.lmi_program.ProgramSolver` solves these same programs; the
certificate (:func:`replicate.theory.lmi.certificate`) checks (12) itself.
Robot-agnostic.

Examples
--------
>>> import numpy as np
>>> from replicate.theory.lmi import Basis, LPVModel, grid_points
>>> m = LPVModel(A_of=lambda r: -np.eye(1), B1=[[1.0]], B2=[[1.0]], C1=[[1.0]], C2=[[0.0]],
...              box=[[-1.0, 1.0]], rate_lower=[-1.0], rate_upper=[1.0],
...              fbasis=Basis(("one",), 1), gbasis=Basis(("one",), 1))
>>> prog = x_program(m, m.at(grid_points(m.box, 2)), np.zeros((1, 0, 1)), 0.1, 0.0)
>>> prog.nvar, [(g.count, g.size) for g in prog.groups]
(2, [(4, 2), (2, 1), (1, 1)])
"""

from __future__ import annotations

import numpy as np

from replicate.theory.congruence_lmi import CongruenceProgram, Group, MatrixVariable, Term
from replicate.theory.lmi import LPVModel, PointData, lmi12, x_of

__all__ = ["FORMS", "x_program", "centre_program", "n_program", "x_set_program",
           "n_set_program", "n_lmis", "reduced_lmi12", "gamma_of"]

FORMS = ("reduced", "literal")
"""``reduced``: ``F'`` in ``mu = gamma^-2`` (maximised); ``literal``: LMI (12) as printed in
``gamma^2`` (minimised). The same optimum; the reduced blocks are ``p`` rows smaller."""


def _sizes(model: LPVModel, form: str) -> tuple[int, int, int]:
    if form not in FORMS:
        raise ValueError(f"form = {form!r}: expected one of {', '.join(FORMS)}")
    n, q, p = model.n, model.C1.shape[0], model.B1.shape[1]
    return n, q, n + q + (p if form == "literal" else 0)


def gamma_of(value: float, form: str = FORMS[0]) -> float:
    """gamma from the last variable: ``mu^-1/2`` (reduced; inf for ``mu <= 0``) or
    ``sqrt(gamma^2)`` (literal)."""
    if form == "literal":
        return float(np.sqrt(max(value, 0.0)))
    return float(1.0 / np.sqrt(value)) if value > 0 else float("inf")


def _scalar_value(gamma2: float, form: str) -> float:
    """The last variable at ``gamma^2``: ``mu = 1 / gamma^2`` or ``gamma^2``."""
    return 1.0 / gamma2 if form == "reduced" else gamma2


def _scalar_coefficient(model: LPVModel, form: str) -> np.ndarray:
    """Coefficient of the last variable: ``[B1; 0][B1; 0]'`` (mu, reduced) or
    ``-E3 E3'`` (gamma^2, literal)."""
    n, q, s = _sizes(model, form)
    out = np.zeros((s, s))
    if form == "reduced":
        out[:n, :n] = model.B1 @ model.B1.T
    else:
        out[n + q:, n + q:] = -np.eye(s - n - q)
    return out


def reduced_lmi12(model: LPVModel, pts: PointData, X, dX, N, mu) -> np.ndarray:
    """``F'`` of the module docstring from LMI (12): its leading ``n + q`` block plus
    ``mu [B1; 0][B1; 0]'``, batched as :func:`replicate.theory.lmi.lmi12`."""
    n, _, s = _sizes(model, "reduced")
    F = lmi12(model, pts, X, dX, N, 1.0)[..., :s, :s]
    mu = np.asarray(mu, dtype=float).reshape(*np.shape(mu), *([1] * (F.ndim - np.ndim(mu))))
    return F + mu * _scalar_coefficient(model, "reduced")


def _blocks(a: np.ndarray, V: int, R: int) -> np.ndarray:
    """Per-point array (K, ...) repeated over A-vertices and rate vertices: (K V R, ...)."""
    out = np.broadcast_to(a[:, None, None], (a.shape[0], V, R, *a.shape[1:]))
    return out.reshape(-1, *a.shape[1:])


def _e(s: int, rows: slice, n: int) -> np.ndarray:
    E = np.zeros((s, n))
    E[rows] = np.eye(n)
    return E


def _constant(model: LPVModel, pts: PointData, X, dX, margin: float, form: str) -> np.ndarray:
    """``C_kvr`` (plus ``margin I`` for the strict LMI): the LMI at N = 0 and the last
    variable 0."""
    if form == "reduced":
        F = reduced_lmi12(model, pts, X, dX, np.zeros_like(X), 0.0)
    else:
        F = lmi12(model, pts, X, dX, np.zeros_like(X), 0.0)
    s = F.shape[-1]
    return F.reshape(-1, s, s) + margin * np.eye(s)


def _lmi12_group(model: LPVModel, pts: PointData, N: np.ndarray, margin: float,
                 form: str) -> Group:
    """The X-step group: the terms of every ``X_i`` and the last variable's coefficient."""
    n, q, s = _sizes(model, form)
    K, V = pts.Ahat.shape[:2]
    P = np.zeros((K, V, s, n))
    P[..., :n, :] = pts.Ahat + N[:, None]
    P[..., n : n + q, :] = model.C1
    E1 = _e(s, slice(0, n), n)
    g = np.einsum("rd,kid->kri", model.rates, pts.df)  # sum_d nu_d df_i/drho_d (K, R, M)
    zero = np.zeros((K, n, n))
    C = _constant(model, pts, zero, np.zeros((K, model.m, n, n)), margin, form)
    terms = []
    for i in range(len(model.fbasis)):
        L = (pts.f[:, i, None, None, None, None] * P[:, :, None]
             - 0.5 * g[:, None, :, i, None, None] * E1)  # (K, V, R, s, n)
        terms.append(Term(i, L.reshape(-1, s, n), E1))
    S = np.broadcast_to(_scalar_coefficient(model, form), C.shape).copy()
    return Group(C=C, terms=terms, scalars={0: S})


def _x_positive_group(model: LPVModel, pts: PointData, x_min: float) -> Group:
    """``-X(rho_k) + x_min I <= 0`` at every point."""
    n, K = model.n, pts.f.shape[0]
    eye = np.broadcast_to(np.eye(n), (K, n, n))
    terms = [Term(i, -0.5 * pts.f[:, i, None, None] * eye, np.eye(n))
             for i in range(len(model.fbasis))]
    return Group(C=x_min * eye.copy(), terms=terms)


def _mu_positive_group() -> Group:
    """``-mu <= 0``: the Schur complement is equivalent to (12) only for ``gamma^2 > 0``."""
    return Group(C=np.zeros((1, 1, 1)), scalars={0: -np.ones((1, 1, 1))})


def _objective(nvar: int, form: str) -> np.ndarray:
    c = np.zeros(nvar)
    c[-1] = -1.0 if form == "reduced" else 1.0  # max mu / min gamma^2
    return c


def x_program(model: LPVModel, pts: PointData, Nc, x_min: float, margin: float,
              form: str = FORMS[0]) -> CongruenceProgram:
    """Step 1 of Section IV: min gamma over the ``X_i`` with ``N`` (coefficients ``Nc``)
    fixed, the LMI ``<= -margin I`` and ``X(rho_k) >= x_min I``."""
    from replicate.theory.lmi import n_of

    n = model.n
    N = n_of(pts, Nc) if model.n_pairs else np.zeros((pts.f.shape[0], n, n))
    variables = [MatrixVariable((n, n), symmetric=True)] * len(model.fbasis)
    groups = [_lmi12_group(model, pts, N, margin, form), _x_positive_group(model, pts, x_min)]
    if form == "reduced":
        groups.append(_mu_positive_group())
    nvar = len(variables) * variables[0].size + 1
    return CongruenceProgram(variables, 1, groups, _objective(nvar, form))


def centre_program(model: LPVModel, pts: PointData, Nc, x_min: float, gamma2: float,
                   form: str = FORMS[0]) -> CongruenceProgram:
    """Step 1b: ``max t`` over the ``X_i`` with ``LMI + t I <= 0`` at ``gamma^2`` fixed and
    ``X(rho_k) >= x_min I`` (the last variable is ``t``)."""
    prog = x_program(model, pts, Nc, x_min, 0.0, form)
    g = prog.groups[0]
    g.C = g.C + _scalar_value(gamma2, form) * g.scalars[0]
    g.scalars = {0: np.broadcast_to(np.eye(g.size), g.C.shape).copy()}
    c = np.zeros(prog.nvar)
    c[-1] = -1.0
    return CongruenceProgram(prog.variables, 1, prog.groups[:2], c)  # t may be negative


def n_program(model: LPVModel, pts: PointData, Xc, margin: float,
              form: str = FORMS[0]) -> CongruenceProgram:
    """Step 2: min gamma over the ``N_i`` with ``X`` (coefficients ``Xc``) fixed."""
    n, q, s = _sizes(model, form)
    K, V = pts.Ahat.shape[:2]
    R = model.rates.shape[0]
    P = pts.r.shape[1]
    X, dX = x_of(pts, Xc)
    C = _constant(model, pts, X, dX, margin, form)
    E1 = _e(s, slice(0, n), n)
    XrT = np.zeros((K, s, P))
    XrT[:, :n] = X @ np.swapaxes(pts.r, 1, 2)  # E1 X r' (K, s, P)
    terms = [Term(i, _blocks(pts.g[:, i, None, None] * XrT, V, R), E1)
             for i in range(len(model.gbasis))]
    S = np.broadcast_to(_scalar_coefficient(model, form), C.shape).copy()
    groups = [Group(C=C, terms=terms, scalars={0: S})]
    if form == "reduced":
        groups.append(_mu_positive_group())
    variables = [MatrixVariable((P, n))] * len(model.gbasis)
    return CongruenceProgram(variables, 1, groups,
                             _objective(len(variables) * P * n + 1, form))


def x_set_program(model: LPVModel, pts: PointData, Nc, x_min: float, gamma2: float,
                  t: float, form: str = FORMS[0]) -> CongruenceProgram:
    """The set of the selection step (A-QLPV-19): ``LMI + t I <= 0`` at ``gamma^2`` and
    ``X(rho_k) >= x_min I``, over the ``X_i`` only (``theta`` = :func:`centre_program`'s
    without ``t``; no objective)."""
    prog = centre_program(model, pts, Nc, x_min, gamma2, form)
    g = prog.groups[0]
    lmi_set = Group(C=g.C + t * g.scalars[0], terms=g.terms)
    return CongruenceProgram(prog.variables, 0, [lmi_set, prog.groups[1]],
                             np.zeros(prog.nvar - 1))


def n_set_program(model: LPVModel, pts: PointData, Xc, gamma2: float, margin: float,
                  form: str = FORMS[0]) -> CongruenceProgram:
    """The set of the N selection step (A-QLPV-19): ``LMI <= -margin I`` at ``gamma^2``
    over the ``N_i`` with ``X`` fixed (``theta`` = :func:`n_program`'s without ``mu``)."""
    prog = n_program(model, pts, Xc, margin, form)
    g = prog.groups[0]
    lmi_set = Group(C=g.C + _scalar_value(gamma2, form) * g.scalars[0], terms=g.terms)
    return CongruenceProgram(prog.variables, 0, [lmi_set], np.zeros(prog.nvar - 1))


def n_lmis(model: LPVModel, pts: PointData) -> int:
    """LMI (12) per point, A-vertex and rate vertex, plus ``X(rho_k) > 0`` per point."""
    K, V = pts.Ahat.shape[:2]
    return K * V * model.rates.shape[0] + K
