"""The X-N iteration of Section IV: LMI (12) on a grid, alternating X and N.

Steps 1-3 of Section IV (:func:`xn_synthesis`) on the gridded LMIs of
:mod:`replicate.theory.lmi`, each step a congruence LMI program of
:mod:`replicate.theory.lmi12_programs` solved by one route of
:class:`~replicate.theory.lmi_program.ProgramSolver` (default ``SCHUR_IPM``), plus a
back-off/centring solve that keeps the certified X in the interior, and analytic-centre
selections (:mod:`replicate.theory.analytic_centre`) that make the returned X and N unique
(the same on every machine, A-QLPV-19). Robot-agnostic.

Examples
--------
>>> import numpy as np
>>> from replicate.theory.lmi import Basis, LPVModel, grid_points
>>> m = LPVModel(A_of=lambda r: -np.eye(1), B1=[[1.0]], B2=[[1.0]], C1=[[1.0]], C2=[[0.0]],
...              box=[[-1.0, 1.0]], rate_lower=[-1.0], rate_upper=[1.0],
...              fbasis=Basis(("one",), 1), gbasis=Basis(("one",), 1))
>>> res = xn_synthesis(m, grid_points(m.box, 2), x_min=1e-3, xn_iterations=0)
>>> bool(res.gamma > 0 and res.margin > 0)
True
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from replicate.core.errors import SynthesisError
from replicate.theory import lmi12_programs as programs
from replicate.theory.analytic_centre import analytic_centre, interior, margin_program
from replicate.theory.lmi import LPVModel, lmi12, n_of, x_of
from replicate.theory.lmi_program import ProgramSolver
from replicate.theory.result import SolverInfo

__all__ = ["XNResult", "xn_synthesis", "form_for", "SELECT_FRACTION", "N_REG"]

SELECT_FRACTION = 0.5
"""The selection step (1c) centres X in the set where LMI (12) holds with the margin
``SELECT_FRACTION * t*`` (``t*`` the largest margin of step 1b): most of the largest
margin is kept, and the set has room for a well-conditioned centre (A-QLPV-19)."""
WARM_MAX_ITER = 200
"""Newton steps allowed in a selection: from the margin program's point the centre takes
10-30; from a warm start near a face of a thin set up to about 50 (A-QLPV-20)."""
N_REG = 1e-9
"""The N selection (2b) minimises the barrier plus ``N_REG ||N||^2 / 2``: N enters LMI (12)
through ``N(rho) X`` only, and on a coarse grid some direction of the ``N_i`` may change no
block; the term makes the selection unique there too (smallest N in such a direction) and is
negligible elsewhere (A-QLPV-19)."""


@dataclass
class XNResult:
    """Outcome of :func:`xn_synthesis` (SI units).

    ``Xc`` (M, n, n) and ``Nc`` (Q, P, n) are the coefficient matrices; ``gamma`` is the
    level certified on the grid for them (after back-off), ``gamma_opt`` the best level of
    the X-N iteration, ``margin`` = -(largest eigenvalue of (12)) over the design grid at
    ``gamma``; ``history`` lists every solve.
    """

    Xc: np.ndarray
    Nc: np.ndarray
    gamma: float
    gamma_opt: float
    margin: float
    history: list = field(default_factory=list)
    solver_infos: list = field(default_factory=list)
    n_lmis: int = 0


def form_for(solver: str) -> str:
    """The program form a route solves: the Schur complement ``F'`` for ``SCHUR_IPM`` and
    ``CVXOPT`` (the same method; its blocks are smaller), LMI (12) as printed for Clarabel and
    SCS (on the reduced AAA X-step Clarabel stops "AlmostSolved"); both have the same optimum
    (:mod:`replicate.theory.lmi12_programs`)."""
    return "reduced" if solver in ("SCHUR_IPM", "CVXOPT", "CVXOPT_DENSE") else "literal"


class _Iteration:
    """The state shared by the solves of one X-N iteration: grid data, solver, records."""

    def __init__(self, model: LPVModel, rho_grid, *, x_min, solver, options, margin, seed,
                 label) -> None:
        self.model, self.pts = model, model.at(rho_grid)
        self.x_min, self.margin, self.label = x_min, margin, label
        self.solver = ProgramSolver(solver, options)
        self.form = form_for(solver)
        self.rng = np.random.default_rng(seed)
        self.history: list[dict] = []
        self.infos: list[SolverInfo] = []
        self.n_warm: np.ndarray | None = None
        m = model
        self.shape_N = (len(m.gbasis), m.n_pairs, m.n)

    def _run(self, kind, build, generic, it, **extra):
        tb = time.perf_counter()
        prog = build()
        assembly = time.perf_counter() - tb
        theta, info = self.solver.solve(kind, prog, generic,
                                        label=f"{self.label} {kind}-step (pass {it})")
        info.extra["assembly_s"] = assembly
        self.infos.append(info)
        return theta, info, prog

    def record(self, it, step, value, info, **extra) -> None:
        self.history.append({"iteration": it, "step": step, "gamma": float(value),
                             "status": info.status, "solver_iterations": info.iterations,
                             "solve_time_s": info.solve_time_s,
                             "build_time_s": info.extra["build_time_s"]
                             + info.extra["assembly_s"], **extra})

    def x_step(self, Nc, it):
        """Step 1: min gamma (max mu = gamma^-2) over X with N fixed; returns (Xc, gamma)."""
        m, pts = self.model, self.pts
        theta, info, prog = self._run(
            "X", lambda: programs.x_program(m, pts, Nc, self.x_min, self.margin, self.form),
            lambda: programs.x_program(m, pts, self.rng.standard_normal(self.shape_N),
                                       self.x_min, self.margin, self.form), it)
        gamma = programs.gamma_of(theta[-1], self.form)
        self.record(it, "X", gamma, info)
        self._finite(gamma, "X", it)
        return np.stack(prog.matrices(theta)), gamma

    def _finite(self, gamma, kind, it) -> None:
        if not np.isfinite(gamma):
            raise SynthesisError(f"{self.label} {kind}-step (pass {it}): status "
                                 "'infeasible': no finite gamma (mu = gamma^-2 = 0)")

    def centre_step(self, Nc, gamma_c, it):
        """Step 1b: max t in LMI(12) + t I <= 0 at gamma_c; returns (theta, t)."""
        m, pts = self.model, self.pts
        theta, info, prog = self._run(
            "centre", lambda: programs.centre_program(m, pts, Nc, self.x_min, gamma_c**2,
                                                      self.form),
            lambda: programs.centre_program(m, pts, self.rng.standard_normal(self.shape_N),
                                            self.x_min, gamma_c**2, self.form), it)
        self.record(it, "centre", gamma_c, info, margin=float(theta[-1]))
        return theta, float(theta[-1])

    def _select(self, kind, build, generic, value, it, reg=0.0, warm=None, **extra):
        """The analytic centre of the set ``build()``, from the deepest point of the set
        (:func:`~replicate.theory.analytic_centre.margin_program`, solved by the route).

        In a set thinner than the route's feasibility tolerance (about 1e-7) the deepest
        point is not resolved: the margin program then ends "optimal" with a margin of the
        order of -1e-8. The previous step's point ``warm`` lies strictly inside the set by
        construction (the centring optimum keeps ``(1 - SELECT_FRACTION) t*`` of LMI margin);
        when its slacks factor (exact Cholesky, not a solver tolerance), Newton's method
        starts there instead (``start`` in the record: ``margin`` or ``warm``). The centre
        is the same from any interior start; only the number of Newton steps differs
        (A-QLPV-20)."""
        prog = build()
        start, sinfo, _ = self._run(f"{kind}-start", lambda: margin_program(prog),
                                    lambda: margin_program(generic()), it)
        self.record(it, f"{kind}-start", value, sinfo, margin=float(start[-1]))
        origin, theta0 = "margin", start[:-1]
        if not start[-1] > 0:
            if warm is None or not interior(prog, warm):
                raise SynthesisError(
                    f"{self.label} {kind}-step (pass {it}): status 'infeasible': the set has "
                    f"no interior point (margin {start[-1]:.3g}; the previous step's point "
                    f"{'is not strictly inside' if warm is not None else 'is not given'})")
            origin, theta0 = "warm", np.asarray(warm, dtype=float)
        tb = time.perf_counter()
        theta, info = analytic_centre(prog, theta0, reg=reg, max_iter=WARM_MAX_ITER,
                                      label=f"{self.label} {kind}-step (pass {it})")
        extra["start"] = origin
        info.extra["assembly_s"] = 0.0
        info.extra["build_time_s"] = time.perf_counter() - tb - info.solve_time_s
        self.infos.append(info)
        self.record(it, kind, value, info, decrement=info.extra["decrement"], **extra)
        return np.stack(prog.matrices(theta))

    def x_select(self, Nc, gamma_c, t_star, it, warm=None):
        """Step 1c: the analytic centre of ``{X : LMI(12) + t_s I <= 0 at gamma_c,
        X >= x_min I}``, ``t_s = SELECT_FRACTION t*`` (unique,
        :mod:`~replicate.theory.analytic_centre`); returns Xc."""
        m, pts, t_s = self.model, self.pts, SELECT_FRACTION * t_star
        return self._select(
            "select-X",
            lambda: programs.x_set_program(m, pts, Nc, self.x_min, gamma_c**2, t_s, self.form),
            lambda: programs.x_set_program(m, pts, self.rng.standard_normal(self.shape_N),
                                           self.x_min, gamma_c**2, t_s, self.form),
            gamma_c, it, warm=warm, margin=t_s)

    def n_select(self, Xc, gamma, it):
        """Step 2b: the analytic centre of ``{N : LMI(12) <= -margin I at gamma}`` with X
        fixed; returns Nc."""
        m, pts = self.model, self.pts
        return self._select(
            "select-N",
            lambda: programs.n_set_program(m, pts, Xc, gamma**2, self.margin, self.form),
            lambda: programs.n_set_program(m, pts, _sym(self.rng.standard_normal(Xc.shape)),
                                           gamma**2, self.margin, self.form), gamma, it,
            reg=N_REG, warm=self.n_warm)

    def n_step(self, Xc, it):
        """Step 2: min gamma (max mu) over N with X fixed; returns (Nc, gamma)."""
        m, pts = self.model, self.pts
        theta, info, prog = self._run(
            "N", lambda: programs.n_program(m, pts, Xc, self.margin, self.form),
            lambda: programs.n_program(m, pts, _sym(self.rng.standard_normal(Xc.shape)),
                                       self.margin, self.form), it)
        gamma = programs.gamma_of(theta[-1], self.form)
        self.n_warm = theta[:-1]  # inside the N selection's set at gamma (1 + backoff)
        self.record(it, "N", gamma, info)
        self._finite(gamma, "N", it)
        return np.stack(prog.matrices(theta)), gamma

    def grid_margin(self, Xc, Nc, gamma) -> float:
        """-(largest eigenvalue of (12)) over the design grid for the pair (X, N)."""
        X, dX = x_of(self.pts, Xc)
        N = n_of(self.pts, Nc) if self.model.n_pairs else np.zeros_like(X)
        F = lmi12(self.model, self.pts, X, dX, N, gamma**2)
        return float(-np.linalg.eigvalsh(F)[..., -1].max())


def _check_args(x_min, xn_iterations, centre, backoff) -> None:
    if not (np.isfinite(x_min) and x_min > 0):
        raise ValueError(f"x_min = {x_min!r}: X(rho) >= x_min I needs x_min > 0")
    if not centre and int(xn_iterations) != 0:
        raise ValueError("centre=False is only meaningful with xn_iterations = 0")
    if centre and not backoff > 0:
        raise ValueError(f"backoff = {backoff!r}: must be > 0 (the centring step needs room)")


# long: the three steps of a pass (X, centring, N) share the pass state (N carried,
# the claim so far); the docstring lists them in order
def xn_synthesis(
    model: LPVModel,
    rho_grid: np.ndarray,
    *,
    x_min: float,
    xn_iterations: int = 2,
    solver: str = "SCHUR_IPM",
    options: dict | None = None,
    margin: float = 0.0,
    backoff: float = 0.01,
    xn_rtol: float = 1e-4,
    seed: int = 0,
    label: str = "quasi-LPV",
    centre: bool = True,
) -> XNResult:
    """Theorem IV.1 on a grid with the X-N iteration of Section IV.

    Each pass runs

    1. **X-step**: minimise gamma over ``X_i`` with ``N`` fixed (``N = 0`` in pass 1):
       LMI (12) at every grid point, rate vertex and A-vertex, and ``X(rho_k) >= x_min I``
       (solved as its Schur complement ``F'`` in ``mu = gamma^-2``,
       :mod:`~replicate.theory.lmi12_programs`).
    1b. **centring**: fix ``gamma_c = gamma_X (1 + backoff)`` and maximise ``t`` in
       ``F' + t I <= 0`` over ``X_i`` (same constraints). The X-step optimum sits on
       the boundary in directions gamma cannot relieve; without this the N-step below has
       no interior point and the solver ends "inaccurate".
    1c. **selection**: the analytic centre of ``{X_i : F' + t_s I <= 0 at gamma_c,
       X(rho_k) >= x_min I}`` with ``t_s = SELECT_FRACTION t*`` (``t*`` the margin of
       1b), found by Newton's method from the 1b point. The optima of 1 and 1b are unique
       values but not unique points (X moves in a flat optimal face, following the
       rounding of the solver); the barrier is strictly convex, so this X is unique and
       fixed to rounding errors (A-QLPV-19). This X is the one kept.
    2. **N-step**: minimise gamma over the coefficients ``N_i`` with X fixed.
    2b. **N selection**: the analytic centre of the ``N_i`` with ``F' <= -margin I`` at
       ``gamma_N (1 + backoff)`` (X fixed), likewise; the ``N`` kept.
    3. Replace ``A`` by ``A + N`` (the total ``N`` is carried) and go to 1.

    The iteration stops ("unchanged", step 2 of Section IV) when the N-step does not lower
    gamma below the centred level, or when an X-step does not improve on the previous pass
    (both relative to ``xn_rtol``; the previous pass is then kept), or after
    ``xn_iterations`` passes.

    ``xn_iterations`` counts passes (0: steps 1-1b only, ``N = 0``). The returned pair
    ``(X, N)`` is the selected X of the last pass with either the ``N`` it was centred for
    (certified level ``gamma_c``) or the last selected ``N`` at ``gamma_N (1 + backoff)``,
    whichever level is lower. Strict inequalities are imposed as ``<= -margin I`` and
    ``X >= x_min I``. ``backoff`` must be > 0. ``centre=False`` (only with
    ``xn_iterations = 0``) returns the bare X-step optimum (used for the infimum of gamma).
    ``solver`` is a route of :class:`~replicate.theory.lmi_program.ProgramSolver`
    with its ``options``.

    Raises
    ------
    SynthesisError
        When a solve is not optimal (status, gamma and settings in the message).
    """
    _check_args(x_min, xn_iterations, centre, backoff)
    xn_iterations = int(xn_iterations)
    run = _Iteration(model, rho_grid, x_min=x_min, solver=solver, options=options,
                     margin=margin, seed=seed, label=label)
    settings = f"solver={solver}, options={options}, x_min={x_min:.6g}, margin={margin}, " \
               f"backoff={backoff}"
    Nc = np.zeros(run.shape_N)
    claim: tuple | None = None  # (X coefficients, N coefficients, certified gamma)
    best_gamma, prev_gamma_x = np.inf, np.inf
    for it in range(1, max(xn_iterations, 1) + 1):
        Xc, gamma_x = run.x_step(Nc, it)  # step 1 (A <- A + N of the previous pass, step 3)
        best_gamma = min(best_gamma, gamma_x)
        if not centre:
            claim = (Xc, Nc, gamma_x)
            break
        if it > 1 and gamma_x >= prev_gamma_x * (1.0 - xn_rtol):
            run.history[-1]["stop"] = "unchanged"  # no progress: keep the previous pass
            break
        prev_gamma_x = gamma_x
        gamma_c = gamma_x * (1.0 + backoff)  # step 1b: centring
        theta_c, t = run.centre_step(Nc, gamma_c, it)
        if not t > 0:
            raise SynthesisError(
                f"{label}: the centring solve found no interior point (margin "
                f"{t:.3g}) at gamma = {gamma_c:.6g}; settings {settings}")
        Xc = run.x_select(Nc, gamma_c, t, it, warm=theta_c[:-1])  # step 1c: the selection
        claim = (Xc, Nc, gamma_c)
        if xn_iterations == 0 or model.n_pairs == 0:
            break  # N(rho) needs two scheduled states; with 0 passes N = 0
        N_new, gamma_n = run.n_step(Xc, it)  # step 2
        best_gamma = min(best_gamma, gamma_n)
        N_new = run.n_select(Xc, gamma_n * (1.0 + backoff), it)  # step 2b
        if gamma_n * (1.0 + backoff) < claim[2] and \
                run.grid_margin(Xc, N_new, gamma_n * (1.0 + backoff)) > 0:
            claim = (Xc, N_new, gamma_n * (1.0 + backoff))
        if gamma_n >= gamma_c * (1.0 - xn_rtol):
            run.history[-1]["stop"] = "unchanged"
            break
        Nc = N_new  # step 3
    Xc, Nc, gamma = claim
    return XNResult(Xc=Xc, Nc=Nc, gamma=float(gamma), gamma_opt=float(best_gamma),
                    margin=run.grid_margin(Xc, Nc, gamma), history=run.history,
                    solver_infos=run.infos, n_lmis=programs.n_lmis(model, run.pts))


def _sym(a: np.ndarray) -> np.ndarray:
    return a + np.swapaxes(a, -1, -2)
