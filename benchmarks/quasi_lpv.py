"""Benchmark and studies of the quasi-LPV synthesis (issues 4 and 12). A script, not a test.

Usage (from the repository root)::

    python benchmarks/quasi_lpv.py timing      # per design (SCHUR_IPM) and one X-step per route
    python benchmarks/quasi_lpv.py routes      # every route on the whole design (~40 min)
    python benchmarks/quasi_lpv.py velocities  # largest |dq| of every run in results/
    python benchmarks/quasi_lpv.py envelope    # frozen-loop H-infinity norms vs gamma
    python benchmarks/quasi_lpv.py gamma [--quick]   # tables of docs/quasi_lpv_gamma.md

Every design uses the ``quasi_lpv`` section of config/config.yaml with the overrides named
in the table. BLAS is single-threaded, as in the workflow's jobs (workflow/rules/common.smk);
the load average of the machine is printed with the tables (other jobs on the two cores
slow every route alike; the CPU seconds of the process, printed beside each wall time, are
robust to that load: every route runs on one thread). Output: markdown tables on stdout.

Routes (replicate.theory.lmi_program.ProgramSolver):

* ``SCHUR_IPM`` -- the project's homogeneous self-dual interior-point method on the
  structured Schur complement (replicate.theory.hsd_ipm, congruence_lmi);
* ``CLARABEL_DIRECT`` -- Clarabel on the conic problem assembled with scipy.sparse;
* ``CLARABEL`` -- Clarabel through cvxpy (sparse Parameters, compiled once per step kind);
* ``SCS`` -- SCS through cvxpy, warm-started across the X-N steps (``warm_start``);
Programs: SCHUR_IPM solves the Schur complement F' of (12) in mu = gamma^-2 (12 x 12 blocks for
AAA), the others (12) as printed (15 x 15; Clarabel stops "AlmostSolved" on the reduced AAA
problem); the timing mode's X-step table crosses routes and forms. CLARABEL on the literal
form is the route before issue 12.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # before numpy: as in the workflow's jobs

import argparse  # noqa: E402
import copy  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from replicate.arm.model import nominal_parameters  # noqa: E402
from replicate.config import load_config  # noqa: E402
from replicate.controllers import quasi_lpv as qlpv  # noqa: E402
from replicate.controllers.quasi_lpv_params import OPTIONS_OF  # noqa: E402
from replicate.core.errors import SynthesisError  # noqa: E402
from replicate.theory import lmi, lmi12_programs, xn_iteration  # noqa: E402
from replicate.theory.lmi_program import ProgramSolver  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CONFIG = load_config(ROOT)
ARM = nominal_parameters()
PHASES = ("AAA", "APA_u", "APA_l")
PAPER_GAMMA = {"AAA": 1.2, "APA_u": 1.35, "APA_l": 1.8}
ROUTES = ("SCHUR_IPM", "CLARABEL_DIRECT", "CLARABEL", "SCS")
SCS_LIMIT_S = {"timing": 60.0, "routes": 300.0}  # SCS's time_limit_secs per solve


def params(phase: str, solver: str | None = None, **over) -> dict:
    p = copy.deepcopy(CONFIG["quasi_lpv"][phase])
    p.update(solver=solver or CONFIG["quasi_lpv"]["solver"], seed=CONFIG["seed"])
    p.update(over)
    return p


def route_params(phase: str, route: str, mode: str, **over) -> dict:
    p = params(phase, route, **over)
    if route == "SCS":  # warm start across the X-N steps, and a time limit
        p["solver_options"]["SCS"] = {**p["solver_options"]["SCS"], "warm_start": True,
                                      "time_limit_secs": SCS_LIMIT_S[mode]}
    return p


def load() -> str:
    return "load average " + " ".join(f"{v:.2f}" for v in os.getloadavg())


def table(header: list[str], rows: list[list]) -> str:
    def fmt(v):
        if isinstance(v, float):
            if not math.isfinite(v):
                return str(v)
            if 0.5 <= abs(v) < 10:
                return f"{v:.4f}"
            return f"{v:.4g}" if abs(v) >= 1e-3 or v == 0 else f"{v:.2e}"
        return str(v)

    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(fmt(v) for v in r) + " |" for r in rows]
    return "\n".join(out)


# --------------------------------------------------------------------------- timing
def cli_wall(phase: str, variant: str, tmp: Path) -> tuple[float, float]:
    """Wall and CPU time of the workflow's job: ``python -m replicate synth-quasi-lpv``
    alone (CPU: user + system of the child process)."""
    import resource

    out = tmp / f"{phase}_{variant}.parquet"
    cmd = [sys.executable, "-m", "replicate", "synth-quasi-lpv", "--phase", phase,
           "--variant", variant, "--params", json.dumps(params(phase)), "--arm",
           str(ROOT / CONFIG["model"]["parameters"]), "--out", str(out)]
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode:
        print(proc.stderr[-2000:], file=sys.stderr)
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def design_rows(phase: str, variant: str, tmp: Path) -> list:
    c0 = time.process_time()
    d = qlpv.design(phase, params(phase), ARM, variant=variant)
    cpu = time.process_time() - c0
    t, md = d.timings, d.metadata
    cv = d.certificate_velocity or d.certificate
    its = [h["solver_iterations"] for h in md["gamma_history"]]
    its.append(md["infimum_solver_info"]["iterations"])
    return [phase, variant, md["n_lmis"], "+".join(map(str, its)), t["total_s"], cpu,
            t["synthesis_s"], t["infimum_s"], t["certificate_s"],
            t["solver_s"] + md["infimum_solver_info"]["solve_time_s"], t["build_s"],
            *cli_wall(phase, variant, tmp), d.result.gamma,
            "pass" if cv.passed else f"FAIL ({cv.max_eig:.2g})"]


X_STEP_ROUTES = (("SCHUR_IPM", "reduced"), ("SCHUR_IPM", "literal"),
                 ("CLARABEL_DIRECT", "literal"), ("CLARABEL", "literal"),
                 ("CLARABEL", "reduced"), ("SCS", "literal"))
"""(route, program form) of the X-step table; the default pairs are SCHUR_IPM / reduced and
literal for the others (xn_iteration.form_for). CLARABEL / literal is the route before
issue 12 (cvxpy + Clarabel on LMI (12) as printed)."""


def x_step_routes(phase: str) -> list[list]:
    """One X-step (pass 1, N = 0) of the certified design by every route and form."""
    spec = qlpv.parse_params(phase, params(phase))
    model, _ = qlpv.build_model(spec, ARM)
    pts = model.at(lmi.grid_points(spec.box, spec.L))
    Nc = np.zeros((len(model.gbasis), model.n_pairs, model.n))
    rows = []
    for route, form in X_STEP_ROUTES:
        tb, cb = time.perf_counter(), time.process_time()
        prog = lmi12_programs.x_program(model, pts, Nc, spec.x_min, spec.lmi_margin, form)
        assembly = time.perf_counter() - tb
        opts = route_params(phase, route, "timing")["solver_options"][
            OPTIONS_OF.get(route, route)]
        t0 = time.perf_counter()
        try:
            theta, info = ProgramSolver(route, opts).solve("X", prog, label=phase)
            gamma, status = lmi12_programs.gamma_of(theta[-1], form), info.status
            solve, its = info.solve_time_s, info.iterations
        except SynthesisError as exc:
            gamma, status, solve, its = math.nan, str(exc).split("status ")[-1][:22], \
                math.nan, ""
        wall = time.perf_counter() - t0 + assembly
        cpu = time.process_time() - cb
        size = prog.groups[0].size
        rows.append([phase, route, f"{form} ({size}x{size})", its, wall, cpu, solve,
                     wall - solve, gamma, status])
    return rows


def timing() -> None:
    import tempfile

    t_start = time.perf_counter()
    print(f"({load()} at the start)\n")
    print("### Time per design (config as is: SCHUR_IPM; seconds)\n")
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for phase in PHASES:
            for variant in qlpv.VARIANTS:
                rows.append(design_rows(phase, variant, Path(d)))
    print(table(["phase", "variant", "LMIs", "IPM iterations (X, centre, N, X, inf.)",
                 "design wall", "design CPU", "X-N synthesis", "infimum solve", "checks",
                 "solver", "build", "CLI job wall", "CLI job CPU", "gamma",
                 "certificate over the velocity box"],
                rows))
    print("\n### One X-step (pass 1, N = 0, 825 / 825 / 225 LMIs) by every route "
          f"(seconds; SCS limited to {SCS_LIMIT_S['timing']:g} s)\n")
    rows = []
    for phase in PHASES:
        rows += x_step_routes(phase)
    ref = {r[0]: r[5] for r in rows if r[1] == "SCHUR_IPM" and r[2].startswith("reduced")}
    for r in rows:
        r.insert(8, r[5] / ref[r[0]])
    print(table(["phase", "route", "form (block)", "iterations", "wall", "CPU", "solver",
                 "build", "CPU/SCHUR_IPM CPU", "gamma", "status"], rows))
    print(f"\n(run time {time.perf_counter() - t_start:.0f} s, {load()} at the end)")


# --------------------------------------------------------------------------- routes
def routes() -> None:
    t_start = time.perf_counter()
    print(f"({load()} at the start; SCS limited to {SCS_LIMIT_S['routes']:g} s per "
          "solve)\n")
    print("### The certified design by every route (X-N synthesis and infimum solve; "
          "seconds)\n")
    rows = []
    for phase in PHASES:
        for route in ROUTES:
            t0, c0 = time.perf_counter(), time.process_time()
            try:
                d = qlpv.design(phase, route_params(phase, route, "routes"), ARM)
            except SynthesisError as exc:
                rows.append([phase, route, time.perf_counter() - t0,
                             time.process_time() - c0, "", "", "", "", "",
                             f"failed: {str(exc)[:90]}"])
                continue
            cpu = time.process_time() - c0
            t, md = d.timings, d.metadata
            solver = t["solver_s"] + md["infimum_solver_info"]["solve_time_s"]
            build = sum(i["extra"]["build_time_s"] + i["extra"]["assembly_s"]
                        for i in md["solver_infos"])
            rows.append([phase, route, t["total_s"], cpu, solver, build, md["n_lmis"],
                         d.result.gamma, d.result.gamma_opt,
                         "pass" if d.certificate.passed else "FAIL"])
        ref = next(r[3] for r in rows if r[0] == phase and r[1] == "SCHUR_IPM")
        for r in rows:
            if r[0] == phase and len(r) == 10:
                r.insert(4, r[3] / ref if isinstance(r[3], float) else "")
        print(f"(phase {phase} done, {load()})", file=sys.stderr)
    print(table(["phase", "route", "design wall", "design CPU", "CPU/SCHUR_IPM CPU",
                 "solver", "build", "LMIs", "gamma", "gamma X-N opt.", "certificate"], rows))
    print(f"\n(run time {time.perf_counter() - t_start:.0f} s, {load()} at the end)")


# --------------------------------------------------------------------------- velocities
def velocities() -> None:
    from replicate.core import io
    from replicate.core.vocabulary import RUNS, trajectory_path

    rows = []
    for exp, ctrl in RUNS:
        path = ROOT / trajectory_path(exp, ctrl)
        if not path.is_file():
            rows.append([exp, ctrl, "missing", "", ""])
            continue
        frame, _ = io.read_trajectory(path)
        dq = np.degrees(np.abs(frame[["dq1", "dq2", "dq3"]].to_numpy()))
        k, j = np.unravel_index(int(np.argmax(dq)), dq.shape)
        rows.append([exp, ctrl, float(dq[k, j]), int(j) + 1, float(frame["t"].iloc[k])])
    print("### Largest joint velocity of every run (results/trajectories)\n")
    print(table(["experiment", "controller", "max abs(dq) deg/s", "joint", "t s"], rows))
    vmax = max(r[2] for r in rows if isinstance(r[2], float))
    print(f"\nlargest of all runs: {vmax:.2f} deg/s")


# --------------------------------------------------------------------------- envelope
def hinf_norm(A, B, C, rtol=1e-7) -> float:
    """H-infinity norm of (A, B, C, 0) by bisection on the Hamiltonian."""
    w = np.concatenate([[0.0], np.logspace(-3, 3, 300)])
    n = A.shape[0]
    lo = max(np.linalg.svd(C @ np.linalg.solve(1j * wk * np.eye(n) - A, B),
                           compute_uv=False)[0] for wk in w)

    def below(g):
        H = np.block([[A, B @ B.T / g**2], [-C.T @ C, -A.T]])
        ev = np.linalg.eigvals(H)
        return bool(np.any(np.abs(ev.real) < 1e-9 * max(1.0, np.abs(ev).max())))

    hi = 2.0 * lo
    while below(hi):
        hi *= 2.0
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if below(mid) else (lo, mid)
    return hi


def frozen_norms(d, count: int, vertices: bool, seed: int) -> list[float]:
    from replicate.arm.partition import PARTITIONS, reduced_dynamics

    model, spec, res = d.model, d.spec, d.result
    part = PARTITIONS[spec.phase]
    rng = np.random.default_rng(seed)
    rho = spec.box[:, 0] + (spec.box[:, 1] - spec.box[:, 0]) * rng.random((count, spec.m))
    dq = rng.uniform(-1.0, 1.0, (count, 3)) * spec.velocity_bound
    if vertices:
        dq = np.sign(dq) * spec.velocity_bound
    dq[:, list(part.locked)] = 0.0
    pts = model.at(rho)
    X, _ = lmi.x_of(pts, res.Xc)
    N = lmi.n_of(pts, res.Nc)
    K = model.gain(X)
    na = part.n_controlled
    out = []
    for k in range(count):
        q, dqk = spec.design_q.copy(), dq[k].copy()
        for (kind, j), r in zip(spec.sched, rho[k], strict=True):
            if kind == "q":
                q[j] += r
            else:
                dqk[j] = r
        rd = reduced_dynamics(part, q, dqk, ARM)
        A = np.zeros((2 * na, 2 * na))
        A[:na, :na] = -np.linalg.solve(rd.Mbar, rd.Cbar)
        A[na:, :na] = np.eye(na)
        Acl = A + N[k] - model.B2 @ K[k]
        if np.linalg.eigvals(Acl).real.max() >= 0:
            out.append(math.inf)
            continue
        out.append(hinf_norm(Acl, model.B1, np.vstack([model.C1, -K[k]])))
    return out


def envelope() -> None:
    print("### Frozen loops A(rho, dq) + N - B2 K(rho), w -> z = [C1 x; u]: H-infinity norm "
          "(Hamiltonian bisection) at 40 random rho in the box\n")
    rows = []
    for phase in PHASES:
        for variant in qlpv.VARIANTS:
            d = qlpv.design(phase, params(phase), ARM, variant=variant, with_infimum=False)
            inside = frozen_norms(d, 40, False, 1)
            verts = frozen_norms(d, 40, True, 2)
            rows.append([phase, variant, d.result.gamma, max(inside), max(verts),
                         "yes" if max(verts) <= d.result.gamma else "**no**"])
    bound = CONFIG["quasi_lpv"]["AAA"]["velocity"]["bound_deg_s"][0]
    print(table(["phase", "variant", "gamma", f"max norm, dq uniform in +-{bound:g} deg/s",
                 "max norm, dq at the vertices", "norm <= gamma"], rows))


# --------------------------------------------------------------------------- gamma study
def x_step_gamma(phase: str, k_max: float, mode: str, **over) -> float:
    """gamma of Theorem IV.1 with N = 0 (step 1 of the first X-N pass), no back-off."""
    spec = qlpv.parse_params(phase, params(phase, k_max=k_max, velocity={
        "mode": mode, "bound_deg_s": CONFIG["quasi_lpv"][phase]["velocity"]["bound_deg_s"]},
        **over))
    model, _ = qlpv.build_model(spec, ARM)
    r = xn_iteration.xn_synthesis(model, lmi.grid_points(spec.box, spec.L), x_min=spec.x_min,
                                  xn_iterations=0, centre=False, solver=spec.solver,
                                  options=spec.solver_options, margin=spec.lmi_margin)
    return r.gamma_opt


def full_rows(phase: str, mode: str, k_values, with_infimum=False) -> list[list]:
    rows = []
    for k in k_values:
        p = params(phase, k_max=k, velocity={
            "mode": mode, "bound_deg_s": CONFIG["quasi_lpv"][phase]["velocity"]["bound_deg_s"]})
        t0 = time.perf_counter()
        try:
            d = qlpv.design(phase, p, ARM, with_infimum=with_infimum)
        except Exception as exc:
            why = "infeasible" if "infeasible" in str(exc) else "solver error"
            rows.append([phase, mode, k, f"failed ({why})"] + [""] * 10)
            continue
        md = d.metadata
        sd = md["sampled_data"]
        steps = " ".join(f"{h['step']}{h['iteration']}={h['gamma']:.4f}"
                         for h in md["gamma_history"])
        cv = md["certificate_velocity_box"]
        rows.append([
            phase, mode, k, d.result.gamma_opt, d.result.gamma, d.result.gamma_opt**2,
            "pass" if d.certificate.passed else "FAIL",
            "-" if cv is None else ("pass" if cv["passed"] else f"FAIL ({cv['max_eig']:.2g})"),
            d.certificate.max_gain, sd["min_pole_modulus"], sd["max_pole_modulus_times_Ts"],
            sd["max_spectral_radius"], steps, time.perf_counter() - t0,
        ])
    return rows


BOUND = CONFIG["quasi_lpv"]["AAA"]["velocity"]["bound_deg_s"][0]
FULL_HEADER = ["phase", "velocity", "k_max", "gamma (X-N opt.)", "gamma stored (+1 %)",
               "gamma^2", "certificate", f"cert. over dq box {BOUND:g} deg/s", "max norm K",
               "slowest pole (rad/s)", "max pole x Ts", "sampled radius", "gamma per step",
               "time s"]


def k_for_gamma(phase: str, target: float, mode: str, lo=0.5, hi=1e4) -> tuple[float, int]:
    """Gain bound k_max at which the step-1 gamma equals ``target`` (Brent on log k)."""
    from scipy.optimize import brentq

    calls = 0

    def f(logk):
        nonlocal calls
        calls += 1
        try:
            return x_step_gamma(phase, float(np.exp(logk)), mode) - target
        except SynthesisError:  # below the smallest feasible gain bound: gamma = inf
            return 1e3

    flo, fhi = f(np.log(lo)), f(np.log(hi))
    if flo < 0 or fhi > 0:
        return float("nan"), calls
    return float(np.exp(brentq(f, np.log(lo), np.log(hi), xtol=2e-3))), calls


def gamma_study(quick: bool) -> None:
    t_start = time.perf_counter()
    print(f"({load()} at the start)\n")
    print("### A. Infimum (no gain bound: X >= 1e-6 I) and the stored designs of both "
          "variants\n")
    rows = []
    for phase in PHASES:
        for variant in qlpv.VARIANTS:
            d = qlpv.design(phase, params(phase), ARM, variant=variant)
            md = d.metadata
            cv = d.certificate_velocity or d.certificate
            rows.append([phase, variant, md["n_lmis"], d.gamma_infimum, d.result.gamma_opt,
                         d.result.gamma, PAPER_GAMMA[phase], md["k_max"],
                         "pass" if d.certificate.passed else "FAIL", d.certificate.max_eig,
                         cv.max_eig, " ".join(f"{h['step']}{h['iteration']}={h['gamma']:.4f}"
                                              for h in md["gamma_history"])])
    print(table(["phase", "variant", "LMIs", "gamma_infimum", "gamma X-N opt.",
                 "gamma stored", "paper", "k_max", "certificate", "max eig (12)",
                 f"max eig (12) over dq box {BOUND:g} deg/s", "gamma per X-N step"], rows))

    print("\n### B. gamma versus the gain bound k_max, velocity mode `zero` (paper's 125 "
          "LMIs)\n")
    ks = [2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 1000.0]
    rows = []
    for phase in PHASES:
        rows += full_rows(phase, "zero", ks)
    print(table(FULL_HEADER, rows))

    print("\n### C. k_max at which step 1 (N = 0) reaches the paper's gamma (tuned, for "
          "comparison only)\n")
    rows = []
    for phase in PHASES:
        for mode in (("zero",) if quick else ("zero", "vertices")):
            for label, target in (("gamma", PAPER_GAMMA[phase]),
                                  ("gamma^2", PAPER_GAMMA[phase])):
                tgt = target if label == "gamma" else math.sqrt(target)
                k, calls = k_for_gamma(phase, tgt, mode)
                rows.append([phase, mode, f"{label} = {target}", tgt, k, calls])
    print(table(["phase", "velocity", "paper value read as", "gamma target", "k_max",
                 "solves"], rows))

    if not quick:
        print(f"\n### D. Velocity mode `vertices` (A robust over |dq_j| <= {BOUND:g} "
              "deg/s)\n")
        rows = []
        for phase in PHASES:
            rows += full_rows(phase, "vertices", [5.0, 20.0, 100.0])
        print(table(FULL_HEADER, rows))
    print(f"\n(study run time {time.perf_counter() - t_start:.0f} s, {load()} at the end)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", nargs="?", default="timing",
                    choices=["timing", "routes", "velocities", "envelope", "gamma", "all"])
    ap.add_argument("--quick", action="store_true", help="gamma: skip the slow vertex runs")
    args = ap.parse_args(argv)
    modes = {"timing": timing, "routes": routes, "velocities": velocities,
             "envelope": envelope, "gamma": lambda: gamma_study(args.quick)}
    for name, fn in modes.items():
        if args.what in (name, "all"):
            fn()
            print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
