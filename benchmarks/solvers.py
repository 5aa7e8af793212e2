"""The project's interior-point method against library routes, under several BLAS kernels
(issue 24, part 3). A script, not a test; prints the table of docs/quasi_lpv_gamma.md
section 5.

Usage (from the repository root)::

    python benchmarks/solvers.py                       # the default jobs below
    python benchmarks/solvers.py --kernels default Prescott --routes SCHUR_IPM CVXOPT
    python benchmarks/solvers.py --jobs AAA:design APA_l:design AAA:x-step

A job is ``PHASE:design`` (the stored, certified design of the phase with every X-N step and
selection, as ``synth-quasi-lpv`` makes it, without the infimum solve) or ``PHASE:x-step``
(the first X-step program alone, the largest single solve). Each (kernel, route, job) runs in
its own process with ``OPENBLAS_CORETYPE`` set (``default``: unset) and BLAS on one thread;
the CPU seconds of that process's solve are reported (robust to other load on the machine),
with gamma, the statuses of the solves and, for designs, the largest relative difference of
the gain K on the design grid from SCHUR_IPM under the first kernel.

Routes (``replicate.theory.lmi_program.ProgramSolver``): ``SCHUR_IPM`` (the project's
homogeneous self-dual method on the structured Schur complement), ``CVXOPT`` (CVXOPT's
``conelp``, the same method, with a KKT solver on the same Schur complement, equilibrated),
``CVXOPT_DENSE`` (``conelp`` with its own dense KKT solver, equilibrated), ``CLARABEL``
(Clarabel through cvxpy on (12) as printed). CVXOPT routes take SCHUR_IPM's tolerances.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
KERNELS = ("default", "Prescott", "Haswell")
ROUTES = ("SCHUR_IPM", "CVXOPT", "CVXOPT_DENSE", "CLARABEL")
JOBS = ("APA_l:design", "AAA:x-step", "AAA:design")


def child(route: str, job: str, out: Path) -> None:
    """One job in this process; writes JSON (and the gains on the grid) to ``out``."""
    import time

    from replicate.arm.model import nominal_parameters
    from replicate.config import load_config
    from replicate.controllers import quasi_lpv
    from replicate.controllers.quasi_lpv_params import OPTIONS_OF
    from replicate.core.errors import SynthesisError
    from replicate.theory import lmi, lmi12_programs, xn_iteration
    from replicate.theory.lmi_program import ProgramSolver

    phase, scope = job.split(":")
    cfg = load_config(ROOT)
    params = {**cfg["quasi_lpv"][phase], "solver": route, "seed": cfg["seed"]}
    rec = {"route": route, "job": job,
           "kernel": os.environ.get("OPENBLAS_CORETYPE", "default")}
    t0 = time.process_time()
    try:
        if scope == "design":
            d = quasi_lpv.design(phase, params, nominal_parameters(), with_infimum=False)
            rec.update(gamma=d.result.gamma, statuses=[i.status for i in d.result.solver_infos],
                       certificate=bool(d.certificate.passed),
                       solver_cpu_s=time.process_time() - t0)
            np.save(out.with_suffix(".npy"), d.K_grid)
        else:
            spec = quasi_lpv.parse_params(phase, params)
            model, _ = quasi_lpv.build_model(spec, nominal_parameters())
            pts = model.at(lmi.grid_points(spec.box, spec.L))
            form = xn_iteration.form_for(route)
            prog = lmi12_programs.x_program(model, pts, np.zeros((len(model.gbasis),
                                            model.n_pairs, model.n)), spec.x_min,
                                            spec.lmi_margin, form)
            opts = cfg["quasi_lpv"][phase]["solver_options"][OPTIONS_OF.get(route, route)]
            t0 = time.process_time()
            theta, info = ProgramSolver(route, opts).solve("X", prog)
            rec.update(gamma=lmi12_programs.gamma_of(theta[-1], form), statuses=[info.status],
                       iterations=info.iterations, solver_cpu_s=time.process_time() - t0)
    except SynthesisError as exc:
        rec.update(error=str(exc)[:300], solver_cpu_s=time.process_time() - t0)
    out.write_text(json.dumps(rec))


def run(kernel: str, route: str, job: str, tmp: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_CORETYPE"}
    env.update(OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    if kernel != "default":
        env["OPENBLAS_CORETYPE"] = kernel
    out = tmp / f"{kernel}_{route}_{job.replace(':', '_')}.json"
    subprocess.run([sys.executable, __file__, "--child", route, job, str(out)], env=env,
                   check=True, stdin=subprocess.DEVNULL, timeout=3600)
    rec = json.loads(out.read_text())
    k_path = out.with_suffix(".npy")
    rec["K"] = np.load(k_path) if k_path.exists() else None
    return rec


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--kernels", nargs="+", default=list(KERNELS))
    ap.add_argument("--routes", nargs="+", default=list(ROUTES))
    ap.add_argument("--jobs", nargs="+", default=list(JOBS))
    ap.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        child(args.child[0], args.child[1], Path(args.child[2]))
        return 0
    from replicate.core.markdown import markdown_table

    rows, ref = [], {}
    with tempfile.TemporaryDirectory() as d:
        for job in args.jobs:
            for route in args.routes:
                for kernel in args.kernels:
                    rec = run(kernel, route, job, Path(d))
                    if rec["K"] is not None and job not in ref:
                        ref[job] = rec["K"]
                    dk = (float(np.abs(rec["K"] - ref[job]).max() / np.abs(ref[job]).max())
                          if rec["K"] is not None else float("nan"))
                    status = ("error: " + rec["error"]) if "error" in rec else (
                        "all optimal" if set(rec["statuses"]) == {"optimal"}
                        else ", ".join(rec["statuses"]))
                    rows.append([job, route, kernel, rec.get("gamma", float("nan")), status,
                                 rec["solver_cpu_s"], dk])
                    print(rows[-1], file=sys.stderr, flush=True)
    print(markdown_table(["job", "route", "OPENBLAS_CORETYPE", "gamma", "statuses",
                          "CPU [s]", "K: rel. diff. from the first row"], rows,
                         formats={"gamma": ".10g", "CPU [s]": ".1f",
                                  "K: rel. diff. from the first row": ".2g"}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
