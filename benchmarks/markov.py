"""Benchmark of the Markov-jump H-infinity synthesis (Section VII): coupled Riccati vs LMI.

Builds the 24-mode UArm II design of ``config/config.yaml`` and times

* the coupled-Riccati synthesis (value iteration + gamma bisection, what the workflow runs),
* the LMI synthesis (bounded-real lemma, cvxpy + Clarabel, gamma minimized in one solve),
  on the 12 orbits of the mode symmetry (what the workflow's LMI check solves) and on all
  24 modes (Clarabel ends that one "optimal_inaccurate" and the after-check rejects it),
* the LMI analysis of the Riccati closed loop (its H-infinity norm),

then prints a table with times, iterations, gamma and the LMI / Riccati time ratio.

Run from the repository root: ``python benchmarks/markov.py [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings
from pathlib import Path

from replicate.arm.model import nominal_parameters
from replicate.config import load_config
from replicate.controllers import markov as mk
from replicate.theory import mjls, mjls_lmi
from replicate.theory.transition import read_transition

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="timed runs of the Riccati synthesis")
    ap.add_argument("--skip-lmi", action="store_true", help="time only the Riccati synthesis")
    args = ap.parse_args(argv)
    cfg = mk.check_params(load_config(ROOT)["markov"])
    P = read_transition(ROOT / cfg["transition"], mk.N_MODES)
    arm = nominal_parameters()
    t0 = time.perf_counter()
    mm = mk.build_markov_model(cfg, P, arm)
    t_model = time.perf_counter() - t0

    times = []
    for _ in range(max(1, args.repeat)):
        t0 = time.perf_counter()
        res = mjls.synthesize(mm.system, gamma_tol=cfg["gamma_bisection_tol"],
                              gamma_max=cfg["gamma_max"], riccati_tol=cfg["riccati_tol"],
                              max_iter=cfg["riccati_max_iter"])
        times.append(time.perf_counter() - t0)
    t_ric = statistics.median(times)
    rows = [("model (linearize + ZOH, 24 modes)", t_model, "-", "-"),
            ("coupled Riccati + bisection", t_ric,
             f"{res.info.iterations} ({len(res.history)} gammas)", f"{res.gamma:.5f}")]
    if not args.skip_lmi:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t0 = time.perf_counter()
            lmi = mjls_lmi.lmi_synthesis(mm.system, symmetries=[mk.mode_symmetry()])
            t_lmi = time.perf_counter() - t0
            t0 = time.perf_counter()
            try:
                full = mjls_lmi.lmi_synthesis(mm.system)
                full_status, full_gamma = full["status"], f"{full['gamma']:.5f}"
            except mjls_lmi.LMIInaccurateError:
                full_status, full_gamma = "inaccurate: rejected", "-"
            t_full = time.perf_counter() - t0
            t0 = time.perf_counter()
            cl = mjls_lmi.lmi_closed_loop_norm(mm.system, res.F)
            t_cl = time.perf_counter() - t0
        rows.append(("LMI synthesis (mode symmetry, 12 modes)", t_lmi, lmi["status"],
                     f"{lmi['gamma']:.5f}" if lmi["gamma"] else "-"))
        rows.append(("LMI synthesis (all 24 modes)", t_full, full_status, full_gamma))
        rows.append(("LMI analysis of Riccati closed loop", t_cl, cl["status"],
                     f"{cl['gamma']:.5f}" if cl["gamma"] else "-"))
    print(f"Markov-jump H-infinity design: N = {mm.system.N} modes, n = {mm.system.n}, "
          f"Ts = {cfg['Ts']} s; Riccati time = median of {len(times)} runs")
    print(f"{'step':40s} {'time [s]':>9s}  {'iterations / status':>26s}  {'gamma':>8s}")
    print("-" * 90)
    for name, t, it, g in rows:
        print(f"{name:40s} {t:9.3f}  {it:>26s}  {g:>8s}")
    if not args.skip_lmi:
        print("-" * 90)
        print(f"time ratio LMI synthesis / Riccati synthesis: {t_lmi / t_ric:.1f}x "
              f"(bisection bracket [{res.info.extra['gamma_lower']:.5f}, {res.gamma:.5f}], "
              f"r_sigma(L) = {res.rho_L:.5f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
