"""Quasi-LPV nonlinear H-infinity control of the UArm II (Sections II-IV, VI-A/VI-B).

The tracking-error dynamics (4) (fully actuated) and (7) (underactuated) are written as
the quasi-LPV model (11) with ``B1 = B2 = [I; 0]``, ``C1 = I``, ``C2 = 0`` and
``A(rho) = [[-M^-1 C, 0], [I, 0]]`` (``Mbar, Cbar`` of eq. (5)-(7) for APA phases); a
quasi-LPV reading may weight the errors, ``C1 = diag(v I, w I)`` (A-QLPV-17). The
state feedback of Theorem IV.1 is ``u = -(B2' X^-1(rho) + C2) x`` (eq. (13), whose printed
``B2`` lacks the transpose); :mod:`replicate.theory.lmi` solves LMI (12) on a grid with
the X-N iteration.

Interpretations (docs/assumptions.md, A-QLPV-*):

* rho is a vector of tracking errors (``q2_err = q2 - q2^d`` ...) in rad / rad/s; at design
  time ``M`` and ``C`` are evaluated at ``q = design_q + rho`` for scheduled positions
  (A-QLPV-2) and at ``dq`` with scheduled velocities equal to rho and the others at the
  vertices of a velocity box (``velocity.mode = vertices``: the stored, certified designs)
  or zero (``velocity.mode = zero``: the paper's LMI count, made as the ``zero_velocity``
  variant) (A-QLPV-3, A-QLPV-15); the controller flags samples outside the certified
  envelope (A-QLPV-14);
* ``N(rho) = sum g_i(rho) N_i r(rho)`` with ``r`` built from the scheduled states only
  (A-QLPV-4); duplicate basis functions are dropped (A-QLPV-5);
* the literal problem has infimum gamma = 1, reached only with unbounded gain; the stored
  controller satisfies the gain bound ``||K(rho)|| <= k_max`` through
  ``X(rho) >= I / k_max`` (A-QLPV-6, docs/quasi_lpv_gamma.md).

Examples
--------
>>> from replicate.config import load_config
>>> from replicate.arm.model import nominal_parameters
>>> cfg = load_config()
>>> params = {**cfg["quasi_lpv"]["AAA"], "solver": "SCHUR_IPM", "seed": cfg["seed"]}
>>> spec = parse_params("AAA", params)
>>> model, _ = build_model(spec, nominal_parameters())  # 2^3 velocity vertices
>>> model.n, model.m, model.frozen_A(np.zeros((1, 2))).shape
(6, 2, (1, 8, 6, 6))
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, replace

import numpy as np

from replicate.arm import model as arm
from replicate.arm.partition import GENERAL_PARTITIONS as PARTITIONS  # + issue 15 phases
from replicate.arm.partition import Partition, reduced_dynamics
from replicate.arm.state import error_state, velocity_first
from replicate.controllers import quasi_lpv_envelope as envelope
from replicate.controllers.quasi_lpv_params import KEYS, DesignSpec, parse_params
from replicate.core.io import Gains
from replicate.core.vocabulary import QUASI_LPV_VARIANTS as VARIANTS
from replicate.theory import lmi, xn_iteration
from replicate.theory.result import STATUS_OK, SolverInfo, SynthesisResult

__all__ = [
    "KEYS",
    "DesignSpec",
    "parse_params",
    "build_model",
    "QuasiLPVDesign",
    "VARIANTS",
    "design",
    "certified_envelope",
    "synthesize",
    "synthesis_result",
    "gains_entries",
    "QuasiLPVController",
    "controller_from_gains",
    "summary",
]

# --------------------------------------------------------------------------- model
def state_index(part: Partition, sched) -> tuple[int, ...]:
    """Index in ``x_c = [dq~_c; q~_c]`` (6) of each scheduling parameter."""
    pos = {j: i for i, j in enumerate(part.controlled)}
    na = part.n_controlled
    return tuple(pos[j] if kind == "dq" else na + pos[j] for kind, j in sched)


def build_model(spec: DesignSpec, params: arm.ArmParameters,
                velocity_mode: str | None = None) -> tuple[lmi.LPVModel, dict]:
    """The quasi-LPV model (11) of ``spec.phase`` (eq. (4) or (7)) with frozen ``A(rho)``.

    The state is the paper's ``x_c = [dq~_c; q~_c]`` of eq. (3)/(6) (velocity first; the
    rest of the project orders positions first, :mod:`replicate.arm.state`). ``params`` is the
    arm model (Table I). At design time ``q = design_q`` plus ``rho`` on the scheduled
    positions; ``dq`` equals ``rho`` on scheduled velocities, zero on locked joints and, on
    the other joints, zero (``zero``) or every vertex of ``+-velocity_bound``
    (``vertices``).
    """
    mode = velocity_mode or spec.velocity_mode
    part = PARTITIONS[spec.phase]
    na = part.n_controlled
    n = 2 * na
    sched_v = {j for kind, j in spec.sched if kind == "dq"}
    free = [j for j in range(3) if j not in part.locked and j not in sched_v]
    if mode == "vertices":
        combos = list(itertools.product(*[(-spec.velocity_bound[j], spec.velocity_bound[j])
                                          for j in free]))
    else:
        combos = [tuple(0.0 for _ in free)]
    verts = np.zeros((len(combos), 3))
    for v, combo in enumerate(combos):
        verts[v, free] = combo
    sched = spec.sched

    def A_of(rho):
        q = spec.design_q.copy()
        dq0 = np.zeros(3)
        for (kind, j), r in zip(sched, rho, strict=True):
            if kind == "q":
                q[j] += r
            else:
                dq0[j] = r
        out = np.zeros((len(verts), n, n))
        for v, dv in enumerate(verts):
            rd = reduced_dynamics(part, q, dq0 + dv, params)
            out[v, :na, :na] = -np.linalg.solve(rd.Mbar, rd.Cbar)  # eq. (4) / (7)
            out[v, na:, :na] = np.eye(na)
        return out

    B = np.vstack([np.eye(na), np.zeros((na, na))])
    v, w = spec.z_weights  # z1 = C1 x_c = [v dq~_c; w q~_c] (eq. (11); A-QLPV-17)
    C1 = np.diag(np.r_[np.full(na, v), np.full(na, w)])
    model = lmi.LPVModel(
        A_of=A_of, B1=B, B2=B, C1=C1, C2=np.zeros((na, n)), box=spec.box,
        rate_lower=-spec.rate, rate_upper=spec.rate,
        fbasis=lmi.Basis(spec.basis, spec.m), gbasis=lmi.Basis(spec.n_basis, spec.m),
        sched_state=state_index(part, sched),
    )
    return model, {"velocity_mode": mode, "velocity_vertices_rad_s": verts.tolist()}


def check_points(spec: DesignSpec) -> np.ndarray:
    """Certificate points: a grid ``refine`` times finer than the design grid plus random
    points drawn uniformly in the box with ``numpy.random.default_rng(seed)``."""
    fine = lmi.grid_points(spec.box, spec.refine * (spec.L - 1) + 1)
    rng = np.random.default_rng(spec.seed)
    rand = spec.box[:, 0] + (spec.box[:, 1] - spec.box[:, 0]) * rng.random(
        (spec.random_points, spec.m))
    return np.vstack([fine, rand])


# --------------------------------------------------------------------------- synthesis
@dataclass
class QuasiLPVDesign:
    """A synthesised quasi-LPV controller of one phase with its checks and metadata."""

    spec: DesignSpec
    model: lmi.LPVModel
    result: xn_iteration.XNResult
    gamma_infimum: float
    rho_grid: np.ndarray
    A_grid: np.ndarray
    K_grid: np.ndarray
    certificate: lmi.Certificate
    certificate_velocity: lmi.Certificate | None
    sampled: dict
    timings: dict
    metadata: dict
    variant: str = VARIANTS[0]


def design(phase: str, params: dict, arm_params: arm.ArmParameters, *,
           with_infimum: bool = True, variant: str = VARIANTS[0]) -> QuasiLPVDesign:
    """Run the design of ``phase`` from its parameters (:data:`KEYS`); see module docstring.

    ``variant`` is one of :data:`VARIANTS`: ``certified`` uses the configured velocity
    mode (``vertices`` by default: A(rho) over the velocity box), ``zero_velocity`` the
    paper's LMI count (A at dq = 0 on the non-scheduled joints) whatever the configuration;
    a design that is not made over the velocity box is also checked over it
    (``certificate_velocity_box``).

    Raises
    ------
    ValueError
        Bad parameters or variant.
    SynthesisError
        A solve ended infeasible, inaccurate or failed.
    """
    if variant not in VARIANTS:
        raise ValueError(f"variant = {variant!r}: expected one of {', '.join(VARIANTS)}")
    t0 = time.perf_counter()
    spec = parse_params(phase, params)
    if variant == "zero_velocity":
        spec = replace(spec, velocity_mode="zero")
    model, vinfo = build_model(spec, arm_params)
    rho_grid = lmi.grid_points(spec.box, spec.L)
    t_model = time.perf_counter() - t0
    label = f"quasi-LPV {phase}" + ("" if variant == VARIANTS[0] else f" ({variant})")
    common = dict(solver=spec.solver, options=spec.solver_options, margin=spec.lmi_margin,
                  seed=spec.seed)
    res = xn_iteration.xn_synthesis(model, rho_grid, x_min=spec.x_min,
                                    xn_iterations=spec.xn_iterations, backoff=spec.backoff,
                                    xn_rtol=spec.xn_rtol, label=label, **common)
    t_syn = time.perf_counter() - t0 - t_model
    gamma_inf, inf_info = float("nan"), None
    if with_infimum:
        inf = xn_iteration.xn_synthesis(model, rho_grid, x_min=1.0 / spec.infimum_k_max,
                                        xn_iterations=0, centre=False,
                                        label=f"{label} infimum", **common)
        gamma_inf, inf_info = inf.gamma_opt, inf.solver_infos[0].as_dict()
    t_inf = time.perf_counter() - t0 - t_model - t_syn
    cert, cert_v, sampled = _checks(spec, model, arm_params, res)
    t_check = time.perf_counter() - t0 - t_model - t_syn - t_inf
    grid_pts = model.at(rho_grid)
    Xg, _ = lmi.x_of(grid_pts, res.Xc)
    A_grid = build_model(spec, arm_params, "zero")[0].frozen_A(rho_grid)[:, 0]
    timings = {"model_s": t_model, "synthesis_s": t_syn, "infimum_s": t_inf,
               "certificate_s": t_check, "total_s": time.perf_counter() - t0,
               "solver_s": sum(i.solve_time_s for i in res.solver_infos),
               "build_s": sum(i.extra["build_time_s"] + i.extra["assembly_s"]
                              for i in res.solver_infos)}
    out = QuasiLPVDesign(spec=spec, model=model, result=res, gamma_infimum=gamma_inf,
                         rho_grid=rho_grid, A_grid=A_grid, K_grid=model.gain(Xg),
                         certificate=cert, certificate_velocity=cert_v, sampled=sampled,
                         timings=timings, metadata={}, variant=variant)
    out.metadata = _metadata(out, vinfo, inf_info)
    return out


def _checks(spec: DesignSpec, model: lmi.LPVModel, arm_params, res):
    """The a posteriori checks (A-QLPV-11): LMI (12) on the check points over the design's
    own A-vertices, over the velocity box when the design is not, and the sampled loop."""
    pts = check_points(spec)
    cert = lmi.certificate(model, pts, res.Xc, res.Nc, res.gamma)
    cert_v = None
    if spec.velocity_mode != "vertices":
        model_v, _ = build_model(spec, arm_params, "vertices")
        cert_v = lmi.certificate(model_v, pts, res.Xc, res.Nc, res.gamma)
    return cert, cert_v, lmi.sampled_data_check(model, pts, res.Xc, spec.Ts)


def certified_envelope(spec: DesignSpec, passed: bool) -> dict:
    """Where the design's certificate holds (A-QLPV-14): the rho box and rate bounds, and per
    joint the velocity range its A(rho) covered -- ``+-bound`` on a free joint in the
    ``vertices`` mode, ``[0, 0]`` in the ``zero`` mode, the rho box for a scheduled velocity
    (the design takes dq = rho there), ``None`` for a locked joint (dq is not in A)."""
    part = PARTITIONS[spec.phase]
    ranges: list = []
    for j in range(3):
        sched = [i for i, (kind, jj) in enumerate(spec.sched) if kind == "dq" and jj == j]
        if j in part.locked:
            ranges.append(None)
        elif sched:
            ranges.append(spec.box[sched[0]].tolist())
        elif spec.velocity_mode == "vertices":
            ranges.append([-float(spec.velocity_bound[j]), float(spec.velocity_bound[j])])
        else:
            ranges.append([0.0, 0.0])
    return {"box_rad": spec.box.tolist(), "rate_bound_rad_s": spec.rate.tolist(),
            "velocity_mode": spec.velocity_mode, "velocity_range_rad_s": ranges,
            "certified": bool(passed)}


def _metadata(d: QuasiLPVDesign, vinfo: dict, inf_info: dict | None) -> dict:
    """The metadata stored with the gains (a flat record of the design and its checks)."""
    spec, res, part = d.spec, d.result, PARTITIONS[d.spec.phase]
    return {
        "controller": "quasi_lpv", "phase": spec.phase, "partition": part.label,
        "controlled": list(part.controlled), "active": list(part.active),
        "scheduling": list(spec.scheduling), "sched_state": list(d.model.sched_state),
        "basis": list(spec.basis), "n_basis": list(spec.n_basis),
        "basis_dropped_duplicates": list(spec.dropped),
        "n_basis_dropped_duplicates": list(spec.n_dropped),
        "box_rad": spec.box.tolist(), "rate_bound_rad_s": spec.rate.tolist(), "L": spec.L,
        "n_grid_points": int(d.rho_grid.shape[0]), "n_lmis": res.n_lmis,
        "n_lmis_paper_formula": int((2**spec.m + 1) * spec.L**spec.m),
        "velocity": {**vinfo, "bound_rad_s": spec.velocity_bound.tolist()},
        "design_q_rad": spec.design_q.tolist(), "k_max": spec.k_max, "x_min": spec.x_min,
        "infimum_k_max": spec.infimum_k_max, "backoff": spec.backoff,
        "lmi_margin": spec.lmi_margin, "centring_margin": res.margin,
        "xn_iterations": spec.xn_iterations, "gamma": res.gamma, "gamma_xn": res.gamma_opt,
        "gamma_infimum": d.gamma_infimum, "gamma_history": res.history,
        "solver": spec.solver, "solver_options": spec.solver_options,
        "lmi_form": xn_iteration.form_for(spec.solver),
        "solver_status": [i.status for i in res.solver_infos],
        "solver_iterations": [i.iterations for i in res.solver_infos],
        "solver_infos": [i.as_dict() for i in res.solver_infos],
        "infimum_solver_info": inf_info,
        "certificate": {**d.certificate.as_dict(), "refine": spec.refine,
                        "random_points": spec.random_points, "seed": spec.seed},
        "certificate_velocity_box": (None if d.certificate_velocity is None
                                     else d.certificate_velocity.as_dict()),
        "certificate_max_eig": d.certificate.max_eig,
        "certificate_passed": d.certificate.passed, "max_gain_norm": d.certificate.max_gain,
        "variant": d.variant,
        "certified_envelope": certified_envelope(spec, d.certificate.passed),
        "sampled_data": d.sampled, "timings_s": d.timings,
        "units": "rad, rad/s; X in the state coordinates x_c = [dq~_c; q~_c]",
        "z_weights": {"velocity": spec.z_weights[0], "position": spec.z_weights[1]},
        "params": spec.raw,
    }


def synthesize(phase: str, params: dict, arm_params: arm.ArmParameters, *,
               variant: str = VARIANTS[0]) -> SynthesisResult:
    """The quasi-LPV design of ``phase`` (``variant`` of :data:`VARIANTS`) as the common
    :class:`SynthesisResult`.

    ``result.design`` holds the :class:`QuasiLPVDesign` (model, X-N history, checks).
    """
    return synthesis_result(phase, design(phase, params, arm_params, variant=variant))


def synthesis_result(phase: str, d: QuasiLPVDesign) -> SynthesisResult:
    """The common :class:`SynthesisResult` of the design ``d`` of ``phase`` (made by
    :func:`design` with its infimum): the gains, gamma, and one :class:`SolverInfo` that
    sums the X-N solves and the infimum solve."""
    infos = [i.as_dict() for i in d.result.solver_infos]
    if d.metadata["infimum_solver_info"]:  # the infimum solve is part of the synthesis
        infos.append(d.metadata["infimum_solver_info"])
    info = SolverInfo(
        solver=f"{d.spec.solver} ({len(infos)} solves)", status=STATUS_OK,
        iterations=sum(i["iterations"] for i in infos),
        solve_time_s=sum(i["solve_time_s"] for i in infos),
        setup_time_s=d.timings["build_s"],
        extra={"wall_time_s": d.timings["total_s"], "solves": [i["status"] for i in infos]})
    return SynthesisResult("quasi_lpv", phase, d.result.gamma, gains_entries(d), info,
                           d.metadata, design=d)


def gains_entries(design: QuasiLPVDesign) -> dict:
    """The tidy-gains entries of a design (see :func:`replicate.core.io.write_gains`)."""
    res, model = design.result, design.model
    m = design.spec.m
    entries = {
        "X_i": res.Xc,  # k = basis index of f_i
        "N_i": np.swapaxes(res.Nc, 1, 2),  # k = basis index of g_i; (n, pairs)
        "gamma": res.gamma,
        "gamma_xn": res.gamma_opt,
        "gamma_infimum": design.gamma_infimum,
        "rho": design.rho_grid.reshape(-1, 1, m),  # k = grid point, col = parameter
        "A": design.A_grid,
        "K": design.K_grid,
        "B1": model.B1,
        "B2": model.B2,
        "C1": model.C1,
        "C2": model.C2,
        "box": design.spec.box,
        "certificate_max_eig": design.certificate.max_eig,
        "certificate_passed": float(design.certificate.passed),
    }
    if design.spec.k_max is not None:
        entries["k_max"] = design.spec.k_max
    if res.Nc.shape[1] == 0:
        entries.pop("N_i")
    if not np.isfinite(design.gamma_infimum):
        entries.pop("gamma_infimum")
    return entries


# --------------------------------------------------------------------------- controller
class QuasiLPVController:
    """Sampled quasi-LPV controller ``(t, q, dq, ref) -> tau`` of one phase (nominal model).

    ``u = -(B2' X^-1(rho) + C2) x~_c`` (eq. (13)) with ``rho`` taken from the actual error and
    clipped to the design box; torque by eq. (4) (AAA) / eq. (8) (APA phases) computed with
    :func:`replicate.arm.partition.reduced_dynamics`, placed at the active joints. ``params`` is
    the arm model (Table I).
    """

    def __init__(self, gains: dict, meta: dict, phase: str,
                 params: arm.ArmParameters) -> None:
        if meta.get("controller") != "quasi_lpv":
            raise ValueError(f"gains metadata controller = {meta.get('controller')!r}: not a "
                             "quasi-LPV design")
        if meta.get("phase") != phase:
            raise ValueError(f"phase = {phase!r}: the gains file was designed for "
                             f"{meta.get('phase')!r}")
        self.phase = phase
        self.part = PARTITIONS[phase]
        self.params = params
        Xc = np.asarray(gains["X_i"], dtype=float)
        self.Xc = Xc if Xc.ndim == 3 else Xc[None]
        self.B2 = np.atleast_2d(gains["B2"])
        self.C2 = np.atleast_2d(gains["C2"])
        self.box = np.atleast_2d(gains["box"])
        m = self.box.shape[0]
        self.basis = lmi.Basis(tuple(meta["basis"]), m)
        if len(self.basis) != self.Xc.shape[0]:
            raise ValueError(f"gains: {self.Xc.shape[0]} X_i for basis {meta['basis']}")
        self._parts = list(self.basis._parts())  # (kind, rho index) per basis function
        self.sched_state = np.asarray(meta["sched_state"], dtype=int)
        self.c = np.asarray(self.part.controlled, dtype=int)
        self.r = np.asarray(self.part.remaining, dtype=int)
        self.a = np.asarray(self.part.active, dtype=int)
        self.gamma = float(np.asarray(gains["gamma"]).ravel()[0])
        self.velocity_range = envelope.velocity_ranges(meta)  # (3, 2); NaN: not in A
        self._last = {"lpv_rho1": math.nan, "lpv_rho2": math.nan, "lpv_clipped": 0.0,
                      "lpv_outside_velocity": math.nan, "lpv_outside_envelope": math.nan}

    def feedback(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
        """``u`` of eq. (13) at the state ``x = [dq~_c; q~_c]`` (the paper's ordering of
        eq. (3)/(6)); returns (u, rho used, clipped)."""
        rho_raw = x[self.sched_state]
        rho = np.clip(rho_raw, self.box[:, 0], self.box[:, 1])
        X = np.zeros_like(self.Xc[0])
        for (kind, d), Xi in zip(self._parts, self.Xc, strict=True):
            X += Xi if kind is None else (math.cos(rho[d]) if kind == "cos"
                                          else math.sin(rho[d])) * Xi
        u = -(self.B2.T @ np.linalg.solve(X, x) + self.C2 @ x)
        return u, rho, bool(np.any(rho != rho_raw))

    def __call__(self, t, q, dq, ref) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        c = self.c
        # eq. (3) / (6): the paper's velocity-first ordering of the tracking error
        x = velocity_first(error_state(q, dq, ref.qd, ref.dqd, c))
        u, rho, clipped = self.feedback(x)
        rd = reduced_dynamics(self.part, q, dq, self.params)
        tau_a = (rd.Mbar @ (ref.ddqd[c] + u) + rd.Cbar @ ref.dqd[c] + rd.Fbar + rd.Gbar)
        if self.r.size:
            tau_a = tau_a + rd.Dbar @ dq[self.r]  # eq. (8)
        tau = np.zeros(3)
        tau[self.a] = tau_a
        self._last = {f"lpv_rho{i + 1}": float(v) for i, v in enumerate(rho)}
        self._last["lpv_clipped"] = float(clipped)
        vel = envelope.outside_velocity(dq, self.velocity_range)
        self._last["lpv_outside_velocity"] = vel
        self._last["lpv_outside_envelope"] = envelope.outside(float(clipped), vel)
        return tau

    def info(self) -> dict[str, float]:
        """At the last call: the scheduling parameters used, whether they were clipped
        (rho outside the box), whether a joint velocity was outside the range the
        certificate covers, and either (A-QLPV-8, A-QLPV-14); NaN when the gains file
        records no certified envelope."""
        return dict(self._last)


def controller_from_gains(gains: Gains, phase: str,
                          arm_params: arm.ArmParameters) -> QuasiLPVController:
    """The controller of a stored design (``results/gains/quasi_lpv/<phase>.parquet``, read
    by :func:`replicate.core.io.load_gains`)."""
    return QuasiLPVController(dict(gains.matrices), dict(gains.metadata), phase, arm_params)


def summary(design: QuasiLPVDesign) -> str:
    """A few lines describing a design (printed by the synthesis command)."""
    md = design.metadata
    lines = [
        f"quasi-LPV {md['phase']} [{md['variant']}] ({md['partition']}): {md['n_lmis']} LMIs on "
        f"{md['n_grid_points']} grid points (paper formula {md['n_lmis_paper_formula']}), "
        f"velocity mode {md['velocity']['velocity_mode']}",
        f"  gamma = {md['gamma']:.6g} (X-N optimum {md['gamma_xn']:.6g}, back-off "
        f"{md['backoff']}), gamma_infimum = {md['gamma_infimum']:.7f}, k_max = {md['k_max']}",
        "  gamma per X-N step: " + ", ".join(
            f"{h['step']}{h['iteration']}={h['gamma']:.6g}" for h in md["gamma_history"]),
        f"  certificate: max eig {md['certificate_max_eig']:.3g} on "
        f"{md['certificate']['n_points']} points -> "
        f"{'PASS' if md['certificate_passed'] else 'FAIL'}; max ||K|| = "
        f"{md['max_gain_norm']:.4g}",
        f"  sampled-data (Ts = {md['sampled_data']['Ts_s']} s): max spectral radius "
        f"{md['sampled_data']['max_spectral_radius']:.4f}, fastest pole |lambda| Ts = "
        f"{md['sampled_data']['max_pole_modulus_times_Ts']:.3f}",
        f"  time: total {md['timings_s']['total_s']:.2f} s, solver "
        f"{md['timings_s']['solver_s']:.2f} s, build {md['timings_s']['build_s']:.2f} s "
        f"({md['solver']} on the {md['lmi_form']} form of (12))",
    ]
    cv = md.get("certificate_velocity_box")
    if cv:
        lines.insert(4, f"  certificate over the velocity box (not designed for): max eig "
                        f"{cv['max_eig']:.3g} -> {'PASS' if cv['passed'] else 'FAIL'}")
    return "\n".join(lines)
