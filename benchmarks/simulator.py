"""Benchmark: the project's simulator vs python-control on the same closed loop.

Closed loop: the game-theory controller of phase AAA (config ``game_theory.AAA``) on the
experiment of Section VI-A (``experiments.fully_actuated``: quintic reference, disturbance
from 2 s, nominal plant), 6 s of simulated time. Two comparisons, each against a
reference solution computed with scipy's DOP853 at ``rtol = atol = 1e-12``; errors are
``max_k max_j |q_j(t_k) - q_j,ref(t_k)|`` over the control samples ``t_k = k * 5 ms``.

1. **Sampled-data loop** (what the workflow simulates): the torque is computed at the
   samples and held (zero-order hold) for ``Ts = 5 ms``; the disturbance acts in
   continuous time. Project: ``replicate.simulation.simulate.Simulation`` (RK4, 5 substeps).
   python-control: the plant as ``control.nlsys`` integrated by
   ``control.input_output_response`` over each sample interval with the held torque
   (solve_ivp RK45), ``rtol`` tuned until it meets the tolerance.
2. **Continuous loop** (controller evaluated inside the right-hand side): python-control
   ``input_output_response`` of the closed loop as one ``nlsys`` with ``rtol`` tuned; the
   project's (sampled-data) simulator approaches it only as ``Ts -> 0`` (the hold error is
   first order in ``Ts``), so it is run at the largest ``Ts`` (a divisor of 5 ms, one RK4
   step per sample) that meets the tolerance.

Run ``python benchmarks/simulator.py [--tol 1e-6]``; prints a table and updates the
"simulator" section of benchmarks/results.md.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import re
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).resolve().parent / "results.md"
T_SAMPLE = 0.005  # grid on which trajectories are compared (the workflow's Ts)


# --- shared helpers (also used by benchmarks/pipeline.py) -------------------------------
def machine() -> str:
    """CPU model and core count of this machine."""
    model = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (f"{model}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"{platform.system()} {platform.release()}")


def update_results(section: str, text: str, path: Path = RESULTS) -> None:
    """Replace (or append) the block between ``<!-- section -->`` markers in results.md."""
    start, end = f"<!-- {section} -->", f"<!-- /{section} -->"
    block = f"{start}\n{text.rstrip()}\n{end}\n"
    old = path.read_text() if path.exists() else "# Benchmark results\n\n"
    pat = re.compile(re.escape(start) + r".*?" + re.escape(end) + r"\n?", re.S)
    new = pat.sub(lambda _: block, old) if pat.search(old) else old.rstrip() + "\n\n" + block
    path.write_text(new)


def md_table(header, rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


# --- the closed loop -----------------------------------------------------------------------
def closed_loop(cfg: dict | None = None):
    """(controller, Simulation of VI-A) from the configuration."""
    from replicate.arm.model import nominal_parameters
    from replicate.arm.partition import PARTITIONS
    from replicate.config import load_config
    from replicate.controllers import game_theory as gt
    from replicate.paper import experiments

    cfg = cfg or load_config(ROOT)
    arm = nominal_parameters()
    p = cfg["game_theory"]["AAA"]
    d = gt.design(p["Q1"], p["Q2"], p["Q12"], p["R"], p["gamma"], 3)
    ctrl = gt.GameTheoryController(d.T0, d.R, PARTITIONS["AAA"], arm)
    sim = experiments.build_simulation("fully_actuated", cfg, lambda phase: ctrl, arm)
    return ctrl, sim


def _law(ctrl, sim):
    from replicate.simulation.simulate import ReferenceSample

    traj = sim.phases[0].reference.trajectory

    def law(t, q, dq):
        qd, dqd, ddqd = traj(t)
        return np.asarray(ctrl(t, q, dq, ReferenceSample(qd, dqd, ddqd)), dtype=float)

    return law


def _plant_rhs(sim):
    from replicate.arm import model

    dist = sim.disturbance

    def f(t, x, tau):
        q, dq = x[:3], x[3:]
        return np.concatenate((dq, model.forward_dynamics(q, dq, tau + dist(t), sim.plant)))

    return f


def project_run(sim, Ts: float, substeps: int):
    """Positions of the project's simulator on the comparison grid, and the wall time."""
    from dataclasses import replace

    s = replace(sim, Ts=Ts, substeps=substeps)
    t0 = time.perf_counter()
    frame = s.run().frame
    elapsed = time.perf_counter() - t0
    step = round(T_SAMPLE / Ts)
    return frame[["q1", "q2", "q3"]].to_numpy()[::step], elapsed


def sampled_reference(ctrl, sim, rtol=1e-12):
    """ZOH loop integrated per sample with DOP853 (the reference of comparison 1)."""
    from scipy.integrate import solve_ivp

    law, f = _law(ctrl, sim), _plant_rhs(sim)
    n = round(sim.t_end / T_SAMPLE)
    x = np.zeros(6)
    out = [x[:3].copy()]
    for k in range(n):
        t = k * T_SAMPLE
        tau = law(t, x[:3], x[3:])
        r = solve_ivp(lambda tt, xx, tau=tau: f(tt, xx, tau), (t, t + T_SAMPLE), x,
                      method="DOP853", rtol=rtol, atol=rtol)
        x = r.y[:, -1]
        out.append(x[:3].copy())
    return np.array(out)


def sampled_python_control(ctrl, sim, rtol: float, method: str = "RK45"):
    """ZOH loop with python-control: input_output_response of the plant per sample."""
    import control

    law, f = _law(ctrl, sim), _plant_rhs(sim)
    plant = control.nlsys(lambda t, x, u, params: f(t, x, u), None, states=6, inputs=3,
                          outputs=6, name="uarm2")
    n = round(sim.t_end / T_SAMPLE)
    x = np.zeros(6)
    out = [x[:3].copy()]
    t0 = time.perf_counter()
    for k in range(n):
        t = k * T_SAMPLE
        tau = law(t, x[:3], x[3:])
        r = control.input_output_response(
            plant, [t, t + T_SAMPLE], np.column_stack([tau, tau]), x,
            solve_ivp_method=method, solve_ivp_kwargs={"rtol": rtol, "atol": rtol * 1e-2})
        x = np.asarray(r.states)[:, -1]
        out.append(x[:3].copy())
    return np.array(out), time.perf_counter() - t0


def continuous_reference(ctrl, sim, rtol=1e-12):
    from scipy.integrate import solve_ivp

    law, f = _law(ctrl, sim), _plant_rhs(sim)
    T = np.arange(round(sim.t_end / T_SAMPLE) + 1) * T_SAMPLE
    r = solve_ivp(lambda t, x: f(t, x, law(t, x[:3], x[3:])), (0.0, sim.t_end), np.zeros(6),
                  method="DOP853", rtol=rtol, atol=rtol, t_eval=T)
    return r.y[:3].T


def continuous_python_control(ctrl, sim, rtol: float, method: str = "RK45"):
    import control

    law, f = _law(ctrl, sim), _plant_rhs(sim)
    loop = control.nlsys(lambda t, x, u, params: f(t, x, law(t, x[:3], x[3:])), None,
                         states=6, inputs=0, outputs=6, name="closed_loop")
    T = np.arange(round(sim.t_end / T_SAMPLE) + 1) * T_SAMPLE
    t0 = time.perf_counter()
    r = control.input_output_response(loop, T, 0.0, np.zeros(6), solve_ivp_method=method,
                                      solve_ivp_kwargs={"rtol": rtol, "atol": rtol * 1e-2})
    return np.asarray(r.states)[:3].T, time.perf_counter() - t0


def _tune_rtol(run, ref, tol, start=1e-3):
    """Largest rtol in start, start/10, ... whose error is below tol: (rtol, err, time)."""
    rtol = start
    while rtol >= 1e-13:
        q, el = run(rtol)
        err = float(np.abs(q - ref).max())
        if err <= tol:
            return rtol, err, el
        rtol /= 10
    raise RuntimeError(f"python-control did not reach {tol:g} rad down to rtol = 1e-13")


def benchmark(tol: float = 1e-6, verbose: bool = True) -> dict:
    """Run both comparisons; return the figures (times in s, errors in rad)."""
    import control

    ctrl, sim = closed_loop()
    say = print if verbose else (lambda *a, **k: None)
    res = {"tol": tol, "control_version": control.__version__, "t_end": sim.t_end}

    # 1. sampled-data loop, Ts = 5 ms
    ref_s = sampled_reference(ctrl, sim)
    q, el = project_run(sim, T_SAMPLE, 5)
    q, el = project_run(sim, T_SAMPLE, 5)  # second call: warm caches, same work
    res["sd_project"] = {"time": el, "err": float(np.abs(q - ref_s).max()), "Ts": T_SAMPLE,
                         "substeps": 5}
    say(f"sampled-data: project {el:.3f} s, error {res['sd_project']['err']:.2e} rad")
    # equal accuracy: python-control must come as close to the reference as the project
    target = max(2.0 * res["sd_project"]["err"], 1e-12)
    rtol, err, el = _tune_rtol(lambda r: sampled_python_control(ctrl, sim, r), ref_s, target)
    res["sd_target"] = target
    res["sd_control"] = {"time": el, "err": err, "rtol": rtol}
    say(f"sampled-data: python-control {el:.3f} s at rtol {rtol:g}, error {err:.2e} rad")

    # 2. continuous loop
    ref_c = continuous_reference(ctrl, sim)
    rtol, err, el = _tune_rtol(lambda r: continuous_python_control(ctrl, sim, r), ref_c, tol)
    res["ct_control"] = {"time": el, "err": err, "rtol": rtol}
    say(f"continuous: python-control {el:.3f} s at rtol {rtol:g}, error {err:.2e} rad")
    # the hold error is ~ c Ts: estimate c at two periods, then pick Ts = T_SAMPLE / m
    errs = {}
    for m in (5, 10):
        q, el = project_run(sim, T_SAMPLE / m, 1)
        errs[m] = (float(np.abs(q - ref_c).max()), el)
        say(f"continuous: project Ts = {T_SAMPLE / m:g} s: {el:.2f} s, error {errs[m][0]:.2e}")
    c = errs[10][0] / (T_SAMPLE / 10)
    m = max(10, math.ceil(T_SAMPLE / (0.8 * tol / c)))
    while True:
        q, el = project_run(sim, T_SAMPLE / m, 1)
        err = float(np.abs(q - ref_c).max())
        say(f"continuous: project Ts = {T_SAMPLE / m:.3g} s: {el:.2f} s, error {err:.2e}")
        if err <= tol:
            break
        m = math.ceil(m * 1.5 * err / tol)
    res["ct_project"] = {"time": el, "err": err, "Ts": T_SAMPLE / m, "substeps": 1}
    return res


def report(res: dict) -> str:
    tol = res["tol"]
    sp, sc, cp, cc = res["sd_project"], res["sd_control"], res["ct_project"], res["ct_control"]
    rows = [
        ("sampled-data (ZOH, Ts = 5 ms)", "project Simulation, RK4 x 5 substeps",
         f"{sp['time']:.3f}", f"{sp['err']:.1e}", "1"),
        ("", f"python-control {res['control_version']} input_output_response per sample, "
             f"RK45 rtol {sc['rtol']:g} (target error <= {res['sd_target']:.1e})",
         f"{sc['time']:.3f}", f"{sc['err']:.1e}",
         f"{sc['time'] / sp['time']:.1f}"),
        (f"continuous (tolerance {tol:g} rad)", f"project Simulation, Ts = {cp['Ts']:.3g} s, "
                                                 "RK4 x 1", f"{cp['time']:.3f}",
         f"{cp['err']:.1e}", "1"),
        ("", f"python-control input_output_response, RK45 rtol {cc['rtol']:g}",
         f"{cc['time']:.3f}", f"{cc['err']:.1e}", f"{cc['time'] / cp['time']:.3f}"),
    ]
    return "\n".join([
        "## Simulator vs python-control (benchmarks/simulator.py)", "",
        f"Machine: {machine()}.", "",
        f"Closed loop: game-theory AAA on experiment VI-A ({res['t_end']:g} s simulated). "
        "Error: largest |q_j - q_j,ref| over the 5 ms samples against scipy DOP853 at "
        "rtol = atol = 1e-12 of the same loop. Time ratio = python-control / project.", "",
        md_table(["loop", "method", "wall time [s]", "error [rad]", "time ratio"], rows), "",
        "Reading: on the sampled-data loop the workflow simulates, the project's fixed-step "
        "RK4 needs one call per sample and no solver set-up, python-control pays its "
        "per-call overhead 1200 times. On the continuous loop the sampled simulator is the "
        "wrong tool (its hold error is first order in Ts), python-control's adaptive RK45 "
        "is far cheaper at equal accuracy.",
    ])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tol", type=float, default=1e-6, help="accuracy target in rad")
    ap.add_argument("--no-write", action="store_true", help="do not update results.md")
    args = ap.parse_args(argv)
    res = benchmark(args.tol)
    text = report(res)
    print()
    print(text)
    if not args.no_write:
        update_results("simulator", text)
        print(f"\nwrote {RESULTS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
