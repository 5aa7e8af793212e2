"""Solving an LMI program by one of four routes, with one failure contract.

``min c' theta`` subject to groups of LMIs ``F0 + sum_v theta_v F_v <= 0``, given as a
:class:`~replicate.theory.congruence_lmi.CongruenceProgram`. :class:`ProgramSolver`
solves it with

* ``SCHUR_IPM`` -- :mod:`replicate.theory.hsd_ipm` on the structured Schur complement
  (no dense coefficients are formed);
* ``CLARABEL`` or ``SCS`` through cvxpy -- :class:`AffineLMIProgram`: each group is one
  batched PSD constraint whose dense coefficients enter as a *sparse*
  :class:`cvxpy.Parameter` (pattern fixed at construction), so a new solve re-uses the
  compiled problem (DPP) instead of re-canonicalising;
* ``CLARABEL_DIRECT`` -- the same conic problem assembled for Clarabel with
  :mod:`scipy.sparse`, without cvxpy (:func:`solve_clarabel_direct`);
* ``CVXOPT`` -- CVXOPT's ``conelp`` (the algorithm ``SCHUR_IPM`` implements: homogeneous
  self-dual embedding, Nesterov-Todd scaling) with a KKT solver on the same structured Schur
  complement, equilibrated (:func:`solve_cvxopt`), with the tolerances of ``SCHUR_IPM``;
  ``CVXOPT_DENSE`` -- ``conelp`` with its own KKT solver on the dense problem
  (:func:`solve_cvxopt_dense`).

Whatever the route, a status other than optimal raises
:class:`~replicate.core.errors.SynthesisError` naming the status and the settings.
Robot-agnostic; used by the X-N iteration (:mod:`replicate.theory.xn_iteration`).

Examples
--------
>>> import numpy as np
>>> F = np.zeros((1, 2, 1, 1)); F[0, 0] = [[1.0]]; F[0, 1] = [[-1.0]]  # 1 - theta <= 0
>>> prog = AffineLMIProgram([F[:, 1:] != 0], np.array([1.0]))
>>> theta, info = prog.solve([F], "CLARABEL")
>>> round(float(theta[0]), 5), info.status
(1.0, 'optimal')
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from replicate.core.errors import SynthesisError
from replicate.theory.congruence_lmi import CongruenceProgram, sym_units
from replicate.theory.result import SolverInfo

__all__ = ["AffineLMIProgram", "ProgramSolver", "solve_clarabel_direct", "solve_cvxopt",
           "solve_cvxopt_dense", "sym_units", "SOLVERS"]

SOLVERS = ("SCHUR_IPM", "CLARABEL", "CLARABEL_DIRECT", "SCS", "CVXOPT", "CVXOPT_DENSE")
"""The solver routes; ``CLARABEL_DIRECT`` takes the options of ``CLARABEL``, ``CVXOPT`` and
``CVXOPT_DENSE`` those of ``SCHUR_IPM`` (the same tolerances of the same method)."""


@dataclass
class _Group:
    size: int
    count: int
    rows: np.ndarray
    cols: np.ndarray
    G: object = None
    g: object = None


class AffineLMIProgram:
    """``min c' theta`` subject to groups of LMIs ``F0 + sum_v theta_v F_v <= 0``, in cvxpy.

    Each group holds ``J`` matrices of one size ``s`` and is given as an array
    ``F`` of shape (J, nvar + 1, s, s): index 0 is the constant term, index ``v + 1`` the
    coefficient of ``theta_v``. The coefficients enter the cvxpy problem as a *sparse*
    :class:`cvxpy.Parameter` (pattern fixed at construction) and each group is one batched
    PSD constraint, so :meth:`solve` with new coefficients re-uses the compiled problem
    (DPP) instead of rebuilding it.

    Parameters
    ----------
    patterns : list of ndarray
        Per group, a boolean (J, nvar, s, s) mask of entries that may be non-zero in any
        update (the union of every coefficient array that will be passed).
    c : ndarray (nvar,)
        Objective.
    """

    def __init__(self, patterns: Sequence[np.ndarray], c: np.ndarray) -> None:
        import cvxpy as cp

        t0 = time.perf_counter()
        self.nvar = int(np.asarray(c).size)
        self.theta = cp.Variable(self.nvar, name="theta")
        self.groups: list[_Group] = []
        cons = []
        for mask in patterns:
            J, nv, s, s2 = mask.shape
            if nv != self.nvar or s != s2:
                raise ValueError(f"LMI group pattern of shape {mask.shape} for nvar = {self.nvar}")
            flat = mask.transpose(0, 2, 3, 1).reshape(J * s * s, nv)
            rows, cols = np.nonzero(flat)
            grp = _Group(size=s, count=J, rows=rows, cols=cols)
            grp.G = cp.Parameter((J * s * s, nv), sparsity=(rows, cols))
            grp.g = cp.Parameter(J * s * s)
            expr = cp.reshape(grp.G @ self.theta + grp.g, (J, s, s), order="C")
            cons.append(expr << 0)
            self.groups.append(grp)
        self.problem = cp.Problem(cp.Minimize(np.asarray(c, dtype=float) @ self.theta), cons)
        self.build_time_s = time.perf_counter() - t0

    def solve(self, coefficients: Sequence[np.ndarray], solver: str, options: dict | None = None,
              *, label: str = "") -> tuple[np.ndarray, SolverInfo]:
        """Solve with coefficient arrays (J, nvar + 1, s, s) per group.

        Raises
        ------
        SynthesisError
            If the status is not ``optimal`` (infeasible, unbounded, inaccurate, error).
        """
        import cvxpy as cp
        import scipy.sparse as sp

        t0 = time.perf_counter()
        for grp, F in zip(self.groups, coefficients, strict=True):
            J, nv1, s, _ = F.shape
            if (J, s) != (grp.count, grp.size) or nv1 != self.nvar + 1:
                raise ValueError(f"LMI group of shape {F.shape}: expected "
                                 f"({grp.count}, {self.nvar + 1}, {grp.size}, {grp.size})")
            flat = F[:, 1:].transpose(0, 2, 3, 1).reshape(J * s * s, self.nvar)
            outside = flat.copy()
            outside[grp.rows, grp.cols] = 0.0
            if np.any(outside != 0.0):
                raise ValueError("LMI coefficients outside the pattern fixed at construction")
            grp.G.value_sparse = sp.coo_array(
                (flat[grp.rows, grp.cols], (grp.rows, grp.cols)), shape=flat.shape
            )
            grp.g.value = F[:, 0].reshape(-1)
        opts = dict(options or {})
        t1 = time.perf_counter()
        try:
            with warnings.catch_warnings():
                # cvxpy reads the sparse parameters densely once per solve and warns about
                # inaccurate solutions; the status is checked (and raised) below
                warnings.simplefilter("ignore", RuntimeWarning)
                warnings.simplefilter("ignore", UserWarning)
                self.problem.solve(solver=solver, **opts)
        except cp.error.SolverError as exc:
            raise SynthesisError(
                f"{label}: solver {solver} failed ({exc}); settings {opts}"
            ) from exc
        t2 = time.perf_counter()
        stats = self.problem.solver_stats
        solve_time = float(stats.solve_time) if stats.solve_time is not None else t2 - t1
        info = SolverInfo(
            solver=solver,
            status=str(self.problem.status),
            iterations=int(stats.num_iters or 0),
            solve_time_s=solve_time,
            setup_time_s=float(stats.setup_time or 0.0),
            extra={"wall_time_s": t2 - t0, "build_time_s": (t1 - t0) + max(t2 - t1 - solve_time,
                                                                             0.0)},
        )
        if self.problem.status != cp.OPTIMAL or self.theta.value is None:
            raise SynthesisError(
                f"{label}: solver {solver} returned status {self.problem.status!r} "
                f"(objective {self.problem.value}); settings {opts}"
            )
        return np.array(self.theta.value, dtype=float), info


def _svec_index(s: int):
    """Clarabel's PSD-triangle order (upper triangle by columns) and its sqrt(2) weights."""
    rows, cols = [], []
    for j in range(s):
        for i in range(j + 1):
            rows.append(i)
            cols.append(j)
    r, c = np.array(rows), np.array(cols)
    return r, c, np.where(r == c, 1.0, np.sqrt(2.0))


_CLARABEL_STATUS = {"Solved": "optimal", "PrimalInfeasible": "infeasible",
                    "DualInfeasible": "unbounded", "AlmostSolved": "optimal_inaccurate",
                    "AlmostPrimalInfeasible": "infeasible_inaccurate",
                    "AlmostDualInfeasible": "unbounded_inaccurate",
                    "MaxIterations": "max_iterations", "MaxTime": "max_time",
                    "NumericalError": "numerical_error", "InsufficientProgress":
                    "insufficient_progress"}


def solve_clarabel_direct(arrays, c, options: dict | None = None, *, label: str = ""):
    """``min c' theta`` s.t. ``F0 + sum theta_v F_v <= 0`` (arrays (J, nvar+1, s, s) per
    group) assembled for Clarabel with scipy.sparse: ``A theta + s = b``, ``s`` in PSD
    triangle cones with ``A = svec(F_v)``, ``b = -svec(F0)``.

    Returns ``(theta, SolverInfo)``; raises :class:`SynthesisError` unless solved.
    """
    import clarabel
    import scipy.sparse as sp

    t0 = time.perf_counter()
    c = np.asarray(c, dtype=float)
    blocks, rhs, cones = [], [], []
    for F in arrays:
        J, nv1, s, _ = F.shape
        r, col, w = _svec_index(s)
        V = F[:, :, r, col] * w  # (J, nvar + 1, s(s+1)/2)
        blocks.append(sp.csc_array(V[:, 1:].transpose(0, 2, 1).reshape(-1, nv1 - 1)))
        rhs.append(-V[:, 0].reshape(-1))
        cones += [clarabel.PSDTriangleConeT(s)] * J
    A = sp.vstack(blocks, format="csc")
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    for key, value in (options or {}).items():
        setattr(settings, key, value)
    t1 = time.perf_counter()
    sol = clarabel.DefaultSolver(sp.csc_array((c.size, c.size)), c, A, np.concatenate(rhs),
                                 cones, settings).solve()
    t2 = time.perf_counter()
    status = _CLARABEL_STATUS.get(str(sol.status).split(".")[-1], str(sol.status))
    info = SolverInfo(solver="CLARABEL_DIRECT", status=status, iterations=int(sol.iterations),
                      solve_time_s=float(sol.solve_time), setup_time_s=t1 - t0,
                      extra={"wall_time_s": t2 - t0, "build_time_s": t1 - t0})
    if status != "optimal":
        raise SynthesisError(f"{label}: solver CLARABEL_DIRECT returned status {status!r} "
                             f"(objective {sol.obj_val}); settings {options}")
    return np.array(sol.x, dtype=float), info


_CVXOPT_OPTIONS = {"tol_gap_abs": "abstol", "tol_gap_rel": "reltol", "tol_feas": "feastol",
                   "max_iter": "maxiters"}


def _cvxopt_options(options) -> dict:
    opts = {"show_progress": False}
    opts.update({_CVXOPT_OPTIONS[k]: v for k, v in (options or {}).items()
                 if k in _CVXOPT_OPTIONS})
    return opts


def _cvxopt_result(sol, t0, t1, t2, options, label, route):
    status = {"optimal": "optimal", "primal infeasible": "infeasible",
              "dual infeasible": "unbounded", "unknown": "unknown"}[sol["status"]]
    info = SolverInfo(solver=route, status=status, iterations=int(sol["iterations"]),
                      solve_time_s=t2 - t1, setup_time_s=t1 - t0,
                      extra={"wall_time_s": t2 - t0, "build_time_s": t1 - t0,
                             "gap": sol["gap"], "pres": sol["primal infeasibility"],
                             "dres": sol["dual infeasibility"]})
    if status != "optimal":
        raise SynthesisError(f"{label}: solver {route} returned status {status!r} after "
                             f"{info.iterations} iterations; settings {options}")
    return info


class _CvxoptStructured:
    """``G``, ``G'`` and the KKT solver of ``conelp`` from a
    :class:`~replicate.theory.congruence_lmi.CongruenceProgram`: ``G~ = diag(w) G D`` (block
    weights ``w``, column scaling ``D``), the Newton system reduced to
    ``H~ = D schur(w^2 Winv) D`` with ``Winv = rti rti'`` per block (CVXOPT's ``W['rti']``)."""

    def __init__(self, program) -> None:
        self.P = program
        self.sizes = [(g.count, g.size) for g in program.groups]
        self.w = [1.0 / np.maximum(1.0, np.sqrt(np.einsum("jab,jab->j", g.C, g.C)))
                  for g in program.groups]
        ones = [np.broadcast_to(np.eye(s), (J, s, s)) for J, s in self.sizes]
        self.d = 1.0 / np.sqrt(np.clip(np.diag(program.schur(
            [o * w[:, None, None] for o, w in zip(ones, self.w, strict=True)])), 1e-300, None))

    def blocks(self, v):
        """A cvxopt 's' vector as symmetric blocks per group (the lower triangle read)."""
        v, out, k = np.asarray(v).ravel(), [], 0
        for J, s in self.sizes:
            B = v[k:k + J * s * s].reshape(J, s, s).transpose(0, 2, 1)  # column-major
            L = np.tril(B)
            out.append(L + np.swapaxes(np.tril(B, -1), 1, 2))
            k += J * s * s
        return out

    @staticmethod
    def vec(blocks) -> np.ndarray:
        return np.concatenate([b.transpose(0, 2, 1).reshape(-1) for b in blocks])

    def G(self, x, y, alpha=1.0, beta=0.0, trans="N"):
        import cvxopt

        if trans == "N":
            Gx = self.P.apply(self.d * np.asarray(x).ravel())
            out = self.vec([g * w[:, None, None] for g, w in zip(Gx, self.w, strict=True)])
        else:
            Z = [b * w[:, None, None] for b, w in zip(self.blocks(x), self.w, strict=True)]
            out = self.d * self.P.adjoint(Z)
        y[:] = cvxopt.matrix(alpha * out + beta * np.asarray(y).ravel())

    def kktsolver(self, W):
        import cvxopt

        k, Winv, rti = 0, [], []
        for (J, _), w in zip(self.sizes, self.w, strict=True):
            R = np.array([np.array(W["rti"][k + j]) for j in range(J)])
            rti.append(R)
            Winv.append((R @ np.swapaxes(R, 1, 2)) * w[:, None, None])
            k += J
        H = self.P.schur(Winv) * self.d[:, None] * self.d[None, :]
        try:
            cho = sla.cho_factor(H, lower=True)
        except (np.linalg.LinAlgError, ValueError) as exc:
            raise ArithmeticError("singular Schur complement") from exc

        def solve(x, y, z):
            bz = self.blocks(z)
            wbz = [(r @ np.swapaxes(r, 1, 2)) @ b @ (r @ np.swapaxes(r, 1, 2))
                   for r, b in zip(rti, bz, strict=True)]
            rhs = np.asarray(x).ravel() + self.d * self.P.adjoint(
                [b * w[:, None, None] for b, w in zip(wbz, self.w, strict=True)])
            ux = sla.cho_solve(cho, rhs)
            Gx = self.P.apply(self.d * ux)
            r2 = [g * w[:, None, None] - b
                  for g, w, b in zip(Gx, self.w, bz, strict=True)]
            x[:] = cvxopt.matrix(ux)
            z[:] = cvxopt.matrix(self.vec([np.swapaxes(r, 1, 2) @ u @ r
                                           for r, u in zip(rti, r2, strict=True)]))

        return solve


def solve_cvxopt(program, options: dict | None = None, *, label: str = ""):
    """``program`` (a :class:`~replicate.theory.congruence_lmi.CongruenceProgram`) by CVXOPT's
    ``conelp`` with a KKT solver on the structured Schur complement (:class:`_CvxoptStructured`,
    the reduction ``SCHUR_IPM`` uses), equilibrated: columns of ``G`` to unit norm in the
    Schur metric, blocks by ``1 / max(1, ||h_j||)``, ``c`` to unit norm. ``options`` are
    ``SCHUR_IPM``'s (tol_gap_abs, tol_gap_rel, tol_feas, max_iter; others ignored). Returns
    ``(theta, SolverInfo)``; raises :class:`SynthesisError` unless ``optimal``."""
    import cvxopt

    t0 = time.perf_counter()
    S = _CvxoptStructured(program)
    c = np.asarray(program.c, dtype=float) * S.d
    c = c / max(float(np.linalg.norm(c)), 1e-300)
    h = S.vec([-g.C * w[:, None, None] for g, w in zip(program.groups, S.w, strict=True)])
    dims = {"l": 0, "q": [], "s": [s for J, s in S.sizes for _ in range(J)]}
    t1 = time.perf_counter()
    sol = cvxopt.solvers.conelp(cvxopt.matrix(c), S.G, cvxopt.matrix(h), dims,
                                kktsolver=S.kktsolver, options=_cvxopt_options(options))
    t2 = time.perf_counter()
    info = _cvxopt_result(sol, t0, t1, t2, options, label, "CVXOPT")
    return np.array(sol["x"], dtype=float).ravel() * S.d, info


def solve_cvxopt_dense(arrays, c, options: dict | None = None, *, label: str = ""):
    """``min c' theta`` s.t. ``F0 + sum theta_v F_v <= 0`` (arrays (J, nvar+1, s, s) per
    group) by CVXOPT's ``conelp``: ``G theta + s = h`` with ``s`` in the PSD cones (full
    column-major blocks), ``G = vec(F_v)``, ``h = -vec(F0)``.

    The problem is equilibrated first, as CVXOPT needs (unscaled, it reports the AAA X-step
    infeasible): each column of ``G`` to unit norm (``theta = D theta~``), each block by
    ``1 / max(1, ||h_j||)`` (a positive multiple keeps the cone), ``c`` to unit norm.
    ``options`` are ``SCHUR_IPM``'s (tol_gap_abs, tol_gap_rel, tol_feas, max_iter; others are
    ignored). Returns ``(theta, SolverInfo)``; raises :class:`SynthesisError` unless CVXOPT
    reports ``optimal``.
    """
    import cvxopt

    t0 = time.perf_counter()
    c = np.asarray(c, dtype=float)
    cols, rhs, dims = [], [], []
    for F in arrays:
        J, nv1, s, _ = F.shape
        w = 1.0 / np.maximum(1.0, np.sqrt(np.einsum("jab,jab->j", F[:, 0], F[:, 0])))
        V = F.transpose(0, 3, 2, 1) * w[:, None, None, None]  # column-major vec per block
        cols.append(V[..., 1:].reshape(-1, nv1 - 1))
        rhs.append(-V[..., 0].reshape(-1))
        dims += [s] * J
    G = np.vstack(cols)
    d = 1.0 / np.maximum(np.linalg.norm(G, axis=0), 1e-300)
    cs = max(float(np.linalg.norm(c * d)), 1e-300)
    t1 = time.perf_counter()
    sol = cvxopt.solvers.conelp(cvxopt.matrix(c * d / cs), cvxopt.matrix(G * d),
                                cvxopt.matrix(np.concatenate(rhs)),
                                {"l": 0, "q": [], "s": dims}, options=_cvxopt_options(options))
    t2 = time.perf_counter()
    info = _cvxopt_result(sol, t0, t1, t2, options, label, "CVXOPT_DENSE")
    return np.array(sol["x"], dtype=float).ravel() * d, info


class ProgramSolver:
    """Solves the programs of an iteration by one route, compiling cvxpy programs once per
    kind (``X``, ``centre``, ``N``) and re-solving them with new coefficients.

    Parameters
    ----------
    solver : str
        One of :data:`SOLVERS`.
    options : dict
        The route's settings (``SCHUR_IPM`` and ``CVXOPT``: the keywords of
        :func:`replicate.theory.hsd_ipm.solve`; otherwise the solver's own options).
    """

    def __init__(self, solver: str, options: dict | None = None) -> None:
        if solver not in SOLVERS:
            raise ValueError(f"solver = {solver!r}: expected one of {', '.join(SOLVERS)}")
        self.solver, self.options = solver, dict(options or {})
        self.programs: dict[str, AffineLMIProgram] = {}

    def solve(self, kind: str, program: CongruenceProgram, generic=None, *,
              label: str = "") -> tuple[np.ndarray, SolverInfo]:
        """``(theta, info)`` of ``program``; ``generic()`` returns a program of the same
        kind with generic data (its sparsity pattern is compiled into the cvxpy route).

        Raises
        ------
        SynthesisError
            If the status is not optimal.
        """
        if self.solver == "SCHUR_IPM":
            return self._schur(program, label)
        if self.solver == "CVXOPT":
            return solve_cvxopt(program, self.options, label=label)
        t0 = time.perf_counter()
        arrays = program.dense()
        if self.solver == "CLARABEL_DIRECT":
            theta, info = solve_clarabel_direct(arrays, program.c, self.options, label=label)
        elif self.solver == "CVXOPT_DENSE":
            theta, info = solve_cvxopt_dense(arrays, program.c, self.options, label=label)
        else:
            if kind not in self.programs:
                other = (generic or (lambda: program))().dense()
                pattern = [(a[:, 1:] != 0.0) | (b[:, 1:] != 0.0)
                           for a, b in zip(arrays, other, strict=True)]
                self.programs[kind] = AffineLMIProgram(pattern, program.c)
            theta, info = self.programs[kind].solve(arrays, self.solver, self.options,
                                                    label=label)
        dense_s = time.perf_counter() - t0 - info.extra["wall_time_s"]
        info.extra["build_time_s"] += max(dense_s, 0.0)
        return theta, info

    def _schur(self, program, label):
        from replicate.theory import hsd_ipm

        t0 = time.perf_counter()
        res = hsd_ipm.solve(program, **self.options)
        wall = time.perf_counter() - t0
        info = SolverInfo(solver="SCHUR_IPM", status=res.status, iterations=res.iterations,
                          solve_time_s=res.solve_time_s,
                          extra={"wall_time_s": wall, "build_time_s": 0.0,
                                 "pres": res.pres, "dres": res.dres, "gap": res.gap})
        if res.status not in ("optimal", "optimal_inaccurate"):  # inaccurate: A-QLPV-13
            raise SynthesisError(
                f"{label}: solver SCHUR_IPM returned status {res.status!r} after "
                f"{res.iterations} iterations (primal residual {res.pres:.3g}, dual residual "
                f"{res.dres:.3g}, gap {res.gap:.3g}); settings {self.options}")
        return res.x, info
