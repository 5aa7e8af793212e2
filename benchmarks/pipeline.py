"""Benchmark of the whole replication: cold run, no-op rerun, one figure, syntheses, runs.

Measured on a temporary copy of the repository (Snakefile, workflow/, config/, data/,
docs/, profiles/, src/, README.md; the jobs import the copy's ``src/``), with
``snakemake --cores 2``:

* **cold run**: the complete replication from a clean checkout (no results);
* **no-op rerun**: the same command again (nothing to do);
* **one figure**: after a per-figure option change (``figures.fig10.title``), the rerun
  (only rule ``figure`` for Fig. 10 runs);
* **each synthesis**: the rule's own shell command (printed by ``snakemake -n -p``) run
  again and timed; the solver time stored in the gains file's metadata
  (``replicate.core.io.read_gains(path)[1]["synthesis"]``) gives the share of time inside the
  solver (the rest is Python start-up, imports, model set-up and writing);
* **each simulated experiment**: ``replicate.paper.experiments.run_experiment`` in-process
  (after one warm-up run), per experiment and controller.

Side by side (ratios) it adds the solver comparisons of the other benchmark scripts when
present: Clarabel vs SCS on the quasi-LPV designs (benchmarks/quasi_lpv.py), the coupled
Riccati iteration vs the LMI method on the Markov design (benchmarks/markov.py), and the
project's simulator vs python-control (benchmarks/simulator.py).

Run ``python benchmarks/pipeline.py [--skip-others]``; it prints a table and writes the
"pipeline" section of benchmarks/results.md. ``python benchmarks/pipeline.py --noop DIR``
only times the parse of the workflow in the completed workspace ``DIR`` (a repository or
a copy after ``snakemake --cores 2``): ``snakemake -n --cores 1`` and the no-op rerun
``snakemake --cores 2``, each repeated (median and all values printed), nothing written.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))

from tests.workspace import copy_workflow, workflow_env  # noqa: E402

TARGETS = {"cold": 120.0, "noop": 2.0, "figure": 15.0, "experiment_8s": 1.0}
"""Targets on the 2-core machine, in s."""


def _load(name: str):
    """Import benchmarks/<name>.py (None if absent)."""
    path = HERE / f"{name}.py"
    if not path.is_file():
        return None
    spec = importlib.util.spec_from_file_location(f"bench_{name}", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


simulator = _load("simulator")


def copy_repo(dst: Path) -> Path:
    return copy_workflow(ROOT, dst)


_env = workflow_env


def snakemake(repo: Path, *args) -> tuple[float, str]:
    """Run ``snakemake ARGS`` in ``repo``; return (wall time, output). Raises on failure."""
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "snakemake", *args], cwd=repo, env=_env(repo),
                          capture_output=True, text=True)
    elapsed = time.perf_counter() - t0
    out = proc.stdout + proc.stderr
    if proc.returncode != 0:
        raise RuntimeError(f"snakemake {' '.join(args)} failed:\n{out[-4000:]}")
    return elapsed, out


def jobs_run(out: str) -> int:
    m = re.search(r"^total\s+(\d+)$", out, re.M)
    return int(m.group(1)) if m else 0


def synthesis_commands(repo: Path) -> dict[str, str]:
    """{output gains file: shell command} of every synthesis job, from ``snakemake -n -p``."""
    _, out = snakemake(repo, "-n", "-p", "--forceall", "--cores", "1")
    cmds = {}
    blocks = re.split(r"\n(?=\[[^\]]+\]\n(?:local)?rule )", out)
    for b in blocks:
        m = re.search(r"(?:local)?rule (\w+):\n((?:    .*\n)*)((?:.*\n?)*)", b)
        if not m:
            continue
        outs = re.search(r"    output: (.*)", m.group(2))
        if not outs or "results/gains/" not in outs.group(1):
            continue
        shell = [ln for ln in m.group(3).splitlines() if "python -m replicate" in ln]
        if shell:
            cmd = shell[0].strip()
            cmd = cmd.removeprefix("Shell command:").strip()  # Snakemake >= 9 prefix
            cmds[outs.group(1).split(",")[0].strip()] = cmd
    return cmds


def time_syntheses(repo: Path) -> list[dict]:
    from replicate.core import io

    rows = []
    for gains, cmd in sorted(synthesis_commands(repo).items()):
        t0 = time.perf_counter()
        proc = subprocess.run(["bash", "-c", f"set -euo pipefail; {cmd}"], cwd=repo,
                              env=_env(repo), capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            raise RuntimeError(f"{cmd} failed:\n{proc.stderr[-2000:]}")
        info = io.read_gains(repo / gains)[1]["synthesis"]  # a SolverInfo, every method
        solve = float(info["solve_time_s"])
        setup = float(info["setup_time_s"] or 0.0)
        name, status = info["solver"], info["status"]
        rows.append({"gains": gains, "wall_s": wall, "solve_s": solve, "setup_s": setup,
                     "solver": name, "status": status, "share": solve / wall})
    return rows


def time_experiments(repo: Path) -> list[dict]:
    from replicate.arm.model import nominal_parameters
    from replicate.config import load_config
    from replicate.core import vocabulary
    from replicate.paper import experiments

    cfg = load_config(repo)
    arm = nominal_parameters()
    rows = []
    for ctrl in vocabulary.CONTROLLERS:
        for name in (e for e, c in vocabulary.RUNS if c == ctrl):
            gains = {k: str(repo / v) for k, v in vocabulary.run_gains(name, ctrl).items()}
            experiments.run_experiment(name, ctrl, cfg, gains, arm)  # warm-up (imports, caches)
            t0 = time.perf_counter()
            frame, meta = experiments.run_experiment(name, ctrl, cfg, gains, arm)
            rows.append({"experiment": name, "controller": ctrl,
                         "t_end_s": float(cfg["experiments"][name]["t_end_s"]),
                         "samples": len(frame), "wall_s": time.perf_counter() - t0})
    return rows


def run_pipeline(keep: bool = False) -> dict:
    res: dict = {}
    tmp = Path(tempfile.mkdtemp(prefix="replicate-bench-"))
    try:
        repo = copy_repo(tmp / "repo")
        print("cold run ...", flush=True)
        res["cold"], out = snakemake(repo, "--cores", "2")
        res["cold_jobs"] = jobs_run(out)
        print(f"  {res['cold']:.1f} s, {res['cold_jobs']} jobs", flush=True)
        res["noop"], out = snakemake(repo, "--cores", "2")
        res["noop_jobs"] = jobs_run(out)
        print(f"no-op rerun {res['noop']:.2f} s ({res['noop_jobs']} jobs)", flush=True)
        import yaml

        cfg_path = repo / "config" / "config.yaml"
        cfg = yaml.safe_load(cfg_path.read_text())
        cfg["figures"]["fig10"] = {"title": "Fig. 10 (benchmark restyle)"}
        cfg_path.write_text(yaml.safe_dump(cfg, sort_keys=False))
        res["figure"], out = snakemake(repo, "--cores", "2")
        res["figure_jobs"] = jobs_run(out)
        print(f"one figure {res['figure']:.2f} s ({res['figure_jobs']} jobs incl. 'all')",
              flush=True)
        res["experiments"] = time_experiments(repo)
        for r in res["experiments"]:
            print(f"  {r['experiment']}/{r['controller']}: {r['wall_s']:.3f} s", flush=True)
        res["syntheses"] = time_syntheses(repo)
        for r in res["syntheses"]:
            print(f"  {r['gains']}: {r['wall_s']:.2f} s, solver {r['solve_s']:.2f} s",
                  flush=True)
    finally:
        if keep:
            print(f"kept {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    return res


def time_noop(repo: Path, repeat: int = 5) -> dict:
    """Wall times of ``snakemake -n --cores 1`` and of ``snakemake --cores 2`` (the no-op
    rerun) in the completed workspace ``repo``; each run ``repeat`` times after one warm-up
    (which also leaves the parse-time checks' markers of a first parse)."""
    import resource
    import statistics

    res = {}
    for label, args in (("dry run `snakemake -n --cores 1`", ("-n", "--cores", "1")),
                        ("no-op rerun `snakemake --cores 2`", ("--cores", "2"))):
        _, out = snakemake(repo, *args)
        if jobs_run(out):
            raise RuntimeError(f"{repo} is not a completed workspace: {label} runs jobs")
        times, cpu = [], []
        for _ in range(repeat):
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            times.append(snakemake(repo, *args)[0])
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu.append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
        res[label] = {"median": statistics.median(times), "times": times,
                      "cpu_median": statistics.median(cpu)}
        print(f"{label}: median {statistics.median(times):.2f} s wall "
              f"({', '.join(f'{t:.2f}' for t in times)}), {statistics.median(cpu):.2f} s CPU "
              "(robust to other load)", flush=True)
    return res


def others() -> dict:
    """Output of the other benchmark scripts (each optional), run as they are documented.

    ``benchmarks/quasi_lpv.py`` and ``benchmarks/markov.py`` are run as scripts from the
    repository root (their printed tables are kept verbatim, their ratio lines quoted);
    the simulator comparison is called in-process.
    """
    out: dict = {}
    for name in ("quasi_lpv", "markov"):
        path = HERE / f"{name}.py"
        if not path.is_file():
            out[name] = None
            continue
        print(f"running benchmarks/{name}.py ...", flush=True)
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, str(path)], cwd=ROOT, capture_output=True,
                              text=True)
        text = proc.stdout + (f"\n(exit status {proc.returncode})\n{proc.stderr[-1500:]}"
                              if proc.returncode else "")
        out[name] = {"text": text.rstrip(), "wall_s": time.perf_counter() - t0,
                     "ratios": _ratio_lines(proc.stdout)}
    if simulator is not None:
        print("running benchmarks/simulator.py ...", flush=True)
        out["simulator"] = simulator.benchmark(verbose=False)
    return out


def _ratio_lines(stdout: str) -> list[str]:
    """Lines of a script's output that state a ratio, and ratio columns of its tables.

    benchmarks/markov.py prints "time ratio LMI synthesis / Riccati synthesis: ...";
    benchmarks/quasi_lpv.py prints a markdown table with a column "SCS/Clarabel wall".
    """
    lines = [ln.strip() for ln in stdout.splitlines()
             if re.search(r"\bratio\b", ln, re.I) and not ln.lstrip().startswith("|")]
    header = None
    for ln in stdout.splitlines():
        if not ln.startswith("|"):
            header = None
            continue
        cells = [c.strip() for c in ln.strip().strip("|").split("|")]
        if header is None:
            header = cells
            continue
        if set("".join(cells)) <= set("-: "):
            continue
        for i, h in enumerate(header):
            if ("/" in h or "ratio" in h.lower()) and i < len(cells) and i > 0:
                lines.append(f"{cells[0]}: {h} = {cells[i]}")
    return lines


def _ok(value: float, target: float) -> str:
    return "yes" if value <= target else "**no**"


def report(res: dict, other: dict | None) -> str:
    machine = simulator.machine() if simulator else "unknown"
    L = ["## Pipeline (benchmarks/pipeline.py)", "", f"Machine: {machine}.", "",
         "| measurement | wall time [s] | target [s] | met |", "|---|---|---|---|"]
    L.append(f"| cold full replication, `snakemake --cores 2` ({res['cold_jobs']} jobs) | "
             f"{res['cold']:.1f} | {TARGETS['cold']:g} | {_ok(res['cold'], TARGETS['cold'])} |")
    L.append(f"| no-op rerun | {res['noop']:.2f} | {TARGETS['noop']:g} | "
             f"{_ok(res['noop'], TARGETS['noop'])} |")
    L.append(f"| one figure after `figures.fig10.title` changed | {res['figure']:.2f} | "
             f"{TARGETS['figure']:g} | {_ok(res['figure'], TARGETS['figure'])} |")
    for r in res["experiments"]:
        if r["t_end_s"] == 8.0:
            L.append(f"| one 8 s experiment ({r['experiment']}/{r['controller']}, "
                     f"`run_experiment`) | {r['wall_s']:.3f} | {TARGETS['experiment_8s']:g} | "
                     f"{_ok(r['wall_s'], TARGETS['experiment_8s'])} |")
    L += ["", "Syntheses (the rule's command run alone; solver time from the gains metadata):",
          "", "| gains | solver | status | wall [s] | solver [s] | set-up [s] | "
              "share in solver |", "|---|---|---|---|---|---|---|"]
    for r in res["syntheses"]:
        L.append(f"| `{r['gains']}` | {r['solver']} | {r['status']} | {r['wall_s']:.2f} | "
                 f"{r['solve_s']:.3f} | {r['setup_s']:.3f} | {100 * r['share']:.0f} % |")
    L += ["", "Simulated experiments (`replicate.paper.experiments.run_experiment`, in-process, "
              "after a warm-up run):", "",
          "| experiment | controller | simulated [s] | samples | wall [s] |",
          "|---|---|---|---|---|"]
    for r in res["experiments"]:
        L.append(f"| {r['experiment']} | {r['controller']} | {r['t_end_s']:g} | "
                 f"{r['samples']} | {r['wall_s']:.3f} |")
    if other:
        L += ["", "Side by side (ratios; details in the scripts' own sections below):", ""]
        L += _ratios(other)
    return "\n".join(L)


def _ratios(other: dict) -> list[str]:
    L = ["| comparison | ratio (as printed by the script) | script |", "|---|---|---|"]
    labels = {"quasi_lpv": "quasi-LPV: Clarabel vs SCS",
              "markov": "Markov: coupled Riccati vs LMI"}
    for name, label in labels.items():
        r = other.get(name)
        lines = (r or {}).get("ratios") or ["not available"]
        for ln in lines:
            L.append(f"| {label} | {ln.replace('|', '/')} | benchmarks/{name}.py |")
    s = other.get("simulator")
    if s:
        sp, sc, cp, cc = s["sd_project"], s["sd_control"], s["ct_project"], s["ct_control"]
        L.append(f"| simulator, sampled-data loop (Ts = 5 ms) | python-control / project time "
                 f"= {sc['time'] / sp['time']:.2f} | benchmarks/simulator.py |")
        L.append(f"| simulator, continuous loop at {s['tol']:g} rad | python-control / "
                 f"project time = {cc['time'] / cp['time']:.3f} | benchmarks/simulator.py |")
    for name in labels:
        r = other.get(name)
        if r:
            L += ["", f"Output of `python benchmarks/{name}.py` ({r['wall_s']:.0f} s):", "",
                  "```", r["text"], "```"]
    return L


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip-others", action="store_true",
                    help="do not run the solver and simulator comparisons")
    ap.add_argument("--keep", action="store_true", help="keep the temporary copy")
    ap.add_argument("--no-write", action="store_true", help="do not update results.md")
    ap.add_argument("--noop", type=Path, metavar="DIR",
                    help="only time the parse (dry run, no-op rerun) in a completed workspace")
    ap.add_argument("--repeat", type=int, default=5, help="repetitions of --noop timings")
    args = ap.parse_args(argv)
    if args.noop:
        print(f"Machine: {simulator.machine() if simulator else 'unknown'}; load average "
              f"{os.getloadavg()[0]:.1f} at the start")
        time_noop(args.noop.resolve(), args.repeat)
        return 0
    res = run_pipeline(keep=args.keep)
    other = None if args.skip_others else others()
    text = report(res, other)
    print()
    print(text)
    if not args.no_write and simulator is not None:
        simulator.update_results("pipeline", text)
        if other and other.get("simulator"):
            simulator.update_results("simulator", simulator.report(other["simulator"]))
        print(f"\nwrote {simulator.RESULTS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
