"""Benchmark: the batched simulator (replicate.simulation.batch) vs the single-plant loop.

The work: N plants (default 256, ``replicate.arm.plant.sample_plants`` with the configured
``robustness`` section and the project seed) x all 9 runs of Sections VI-VII, each with the
gains of the workflow (``results/gains``; synthesized into a temporary folder when missing).
Measured in the same process run:

1. **batched**, ``replicate.studies.robustness.runs.run_batch`` (numba engine, every robustness
   item of the config on), one job per run on a pool of ``--workers`` processes (default 2, the
   cores of the reference machine): the wall time of all 9 x N, and each run's time inside its job;
2. **single-plant loop**, ``replicate.simulation.simulate.Simulation.run`` of ``--single`` plants
   (default 2) for every run, each plant's rigid-body parameters as the true plant (the single
   simulator has no Coulomb friction, sensors or actuator model, so it does *less* work);
3. **numpy engine** of the batch for two runs, to show what numba buys;
4. **check**: for every run, the batch of one nominal plant with exact I/O equals
   ``Simulation.run`` at full length (largest difference over every sample and column).

Targets (issue 11): 256 x 9 in <= 60 s wall on 2 cores, and >= 30x less time per plant than
the single-plant loop. numba's compilation is cached on disk (``cache=True``); its first
load is timed separately (warm-up) and not counted.

Run ``python benchmarks/batch.py [--plants 256] [--workers 2] [--single 2]``; prints a table
and updates the "batch" section of benchmarks/results.md.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one thread per process, as the workflow's jobs

import argparse  # noqa: E402
import importlib.util  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("bench_simulator", Path(__file__).parent /
                                               "simulator.py")
simulator = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(simulator)  # machine(), update_results(), md_table()


def gains_files(tmp: Path) -> tuple[dict[str, str], str]:
    """Every gains file of the 9 runs: the workflow's, or synthesized into ``tmp``."""
    from replicate.core import vocabulary as V

    have = {p: str(ROOT / p) for p in V.all_gains()}
    if all(Path(f).is_file() for f in have.values()):
        return have, "results/gains (the workflow's designs)"
    from replicate.arm.model import nominal_parameters
    from replicate.config import load_config
    from replicate.controllers import game_theory, markov, quasi_lpv
    from replicate.core import io
    from replicate.theory.transition import read_transition

    cfg, arm, out = load_config(ROOT), nominal_parameters(), {}
    for ph in V.PHASES:
        for name, res in (("game_theory", game_theory.synthesize(ph, cfg["game_theory"][ph])),
                          ("quasi_lpv", quasi_lpv.synthesize(ph, {
                              **cfg["quasi_lpv"][ph], "solver": cfg["quasi_lpv"]["solver"],
                              "seed": cfg["seed"]}, arm))):
            out[V.gains_path(name, ph)] = str(tmp / f"{name}_{ph}.parquet")
            io.write_gains(out[V.gains_path(name, ph)], res.gains, res.file_metadata())
    P = read_transition(ROOT / cfg["markov"]["transition"], markov.N_MODES)
    res = markov.synthesize(cfg["markov"], P, arm)
    out[V.gains_path("markovian")] = str(tmp / "markov.parquet")
    io.write_gains(out[V.gains_path("markovian")], res.gains, res.file_metadata())
    return out, "synthesized now (results/gains missing)"


def _run_gains(files, e, c):
    from replicate.core.vocabulary import run_gains

    return {k: files[v] for k, v in run_gains(e, c).items()}


def _context(n: int):
    from replicate.arm.model import nominal_parameters
    from replicate.arm.plant import sample_plants
    from replicate.config import load_config

    cfg, arm = load_config(ROOT), nominal_parameters()
    return cfg, arm, sample_plants(cfg["robustness"], arm, n=n, seed=cfg["seed"])


def _batched_job(args):
    """One run on every plant, in a worker process: (run, (wall s, CPU s), diverged)."""
    (e, c), files, n, engine = args
    from replicate.studies.robustness.runs import run_batch

    cfg, arm, table = _context(n)
    t0, c0 = time.perf_counter(), time.process_time()
    metrics, _ = run_batch(e, c, cfg, _run_gains(files, e, c), arm, table, engine=engine)
    return (e, c), (time.perf_counter() - t0, time.process_time() - c0), \
        int(metrics["diverged"].sum())


def warm_up(files) -> float:
    """Load (or compile) numba's kernel and the imports in this process; seconds."""
    t0 = time.perf_counter()
    _batched_job((("fully_actuated", "game_theory"), files, 1, "numba"))
    return time.perf_counter() - t0


def batched(files, n: int, workers: int) -> tuple[float, dict]:
    from replicate.core.vocabulary import RUNS

    jobs = sorted(RUNS, key=lambda r: r[0] == "markov_fault")  # the shortest last
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=workers, initializer=warm_up,
                             initargs=(files,)) as pool:
        # the pool's start-up and warm-up run before the clock of the jobs
        list(pool.map(time.sleep, [2.0] * workers))
        t0 = time.perf_counter()
        out = list(pool.map(_batched_job, [(r, files, n, "numba") for r in jobs]))
    wall = time.perf_counter() - t0
    return wall, {r: (s, d) for r, s, d in out}


def single_loop(files, k: int) -> dict:
    """(wall s, CPU s) per plant of ``Simulation.run`` for each run (mean over ``k``)."""
    from replicate.arm.plant import PlantBatch, coulomb_smoothing
    from replicate.core.vocabulary import RUNS
    from replicate.paper import experiments

    cfg, arm, table = _context(k)
    plants = PlantBatch.from_table(table, coulomb_smoothing(cfg["robustness"]), arm)
    out = {}
    for e, c in RUNS:
        sim = experiments.build_simulation(
            e, cfg, experiments.controller_factory(c, _run_gains(files, e, c), arm), arm)
        t0, c0 = time.perf_counter(), time.process_time()
        for i in range(k):
            try:
                replace(sim, plant=plants.arm(i)).run()
            except FloatingPointError:  # a diverging plant ends the single run early
                pass
        out[(e, c)] = ((time.perf_counter() - t0) / k, (time.process_time() - c0) / k)
    return out


def equality_check(files) -> float:
    """Largest |batch(N = 1, nominal, exact I/O) - Simulation.run| over every run."""
    from replicate.arm.plant import PlantBatch
    from replicate.core.io import TRAJECTORY_COLUMNS
    from replicate.core.vocabulary import RUNS
    from replicate.paper import experiments
    from replicate.simulation.batch import Divergence, simulate_batch
    from replicate.simulation.hardware import Hardware
    from replicate.studies.robustness.runs import run_laws

    cfg, arm, _ = _context(1)
    worst = 0.0
    for e, c in RUNS:
        g = _run_gains(files, e, c)
        sim = experiments.build_simulation(e, cfg, experiments.controller_factory(c, g, arm),
                                           arm)
        f = sim.run().frame
        fb = simulate_batch(sim, PlantBatch.from_arms([arm]), Hardware.ideal(2.27),
                            Divergence.never(), laws=run_laws(sim, g), record="full").frame(0)
        cols = [k for k in TRAJECTORY_COLUMNS if k != "phase"]  # not the controllers' extras
        worst = max(worst, float(np.abs(f[cols].to_numpy() - fb[cols].to_numpy()).max()))
        assert (f["phase"].to_numpy() == fb["phase"].to_numpy()).all(), (e, c)
    return worst


def numpy_engine(files, n: int) -> dict:
    runs = [("fully_actuated", "game_theory"), ("markov_fault", "markovian")]
    out = {}
    for r in runs:
        _, (_, t_np), _ = _batched_job((r, files, n, "numpy"))
        _, (_, t_nb), _ = _batched_job((r, files, n, "numba"))
        out[r] = (t_nb, t_np)
    return out


def report(n, workers, k, wall, per_run, single, numpy_t, worst, warm, source, load) -> str:
    from replicate.core.vocabulary import RUNS

    rows, tot = [], np.zeros(4)
    for r in RUNS:
        (w, cpu), d = per_run[r]
        sw, sc = single[r]
        tot += (sw, sc, w, cpu)
        rows.append([f"{r[0]}/{r[1]}", f"{sc:.3f}", f"{cpu:.2f}", f"{cpu / n * 1e3:.2f}",
                     f"{sc / (cpu / n):.0f}", d])
    sw, sc, w, cpu = tot
    rows.append(["**all 9 runs**", f"{sc:.3f}", f"{cpu:.2f}", f"{cpu / n * 1e3:.2f}",
                 f"{sc / (cpu / n):.0f}", sum(d for _, d in per_run.values())])
    lines = [
        "## Batched simulator (benchmarks/batch.py)", "",
        f"Machine: {simulator.machine()}; load average {load[0]:.1f} at the start, "
        f"{load[1]:.1f} at the end (other processes share the cores when it is above 0).", "",
        f"{n} plants (robustness section as configured, seed = project seed) x 9 runs; gains: "
        f"{source}. Batched: `run_batch`, numba engine, {workers} worker processes; single: "
        f"`Simulation.run` of {k} plants per run (rigid-body parameters only: it does less "
        f"work). numba warm-up (load or compile, not counted): {warm:.1f} s. Times are CPU "
        "times of the process (robust to other load); a plant flagged diverged stops early "
        "in the batch (a diverging single run stops at its overflow).", "",
        simulator.md_table(["run", "single [CPU s/plant]", f"batched {n} plants [CPU s]",
                            "batched [CPU ms/plant]", "speed-up per plant", "diverged"],
                           rows), "",
        f"**Wall time of {n} x 9 on {workers} processes: {wall:.1f} s** (target <= 60 s). Per "
        f"plant: batched {wall / n * 1e3:.1f} ms wall, {cpu / n * 1e3:.1f} ms CPU; single-plant "
        f"loop {sw * 1e3:.0f} ms wall, {sc * 1e3:.0f} ms CPU: **{sc / (cpu / n):.0f}x** less CPU "
        f"time per plant, {sw / (wall / n):.0f}x less wall time with {workers} processes "
        "(target >= 30x).", "",
        "numba vs numpy engine (same batch, one process, CPU s): " + "; ".join(
            f"{e}/{c} {t_nb:.2f} s vs {t_np:.2f} s ({t_np / t_nb:.1f}x)"
            for (e, c), (t_nb, t_np) in numpy_t.items()) + ".", "",
        f"Check: N = 1, nominal plant, exact I/O vs `Simulation.run`, all 9 runs at full "
        f"length: largest difference {worst:.1e} (every sample and column).",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plants", type=int, default=256)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--single", type=int, default=2, help="plants of the single-plant loop")
    ap.add_argument("--no-write", action="store_true", help="do not update results.md")
    args = ap.parse_args(argv)
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        files, source = gains_files(Path(tmp))
        warm = warm_up(files)
        print(f"warm-up {warm:.1f} s; batched {args.plants} x 9 ...", flush=True)
        wall, per_run = batched(files, args.plants, args.workers)
        print(f"batched wall {wall:.1f} s; single-plant loop ...", flush=True)
        single = single_loop(files, args.single)
        numpy_t = numpy_engine(files, args.plants)
        worst = equality_check(files)
    text = report(args.plants, args.workers, args.single, wall, per_run, single, numpy_t,
                  worst, warm, source, (load0, os.getloadavg()[0]))
    print(text)
    if not args.no_write:
        simulator.update_results("batch", text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
