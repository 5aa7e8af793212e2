"""Benchmark of the test suite: the README's test command, run as a contributor runs it.

Issue 24 set the target: ``python -m pytest`` (the README's test command, after its set-up)
in <= 150 s on the 2-core reference machine, with the caches of an earlier run present
(the contributor's case: the suite before a commit). The first run after a change refills
the caches (the kept workflow run, the designs); the runs after it are the measure.

For each run it prints the wall and CPU seconds (the CPU of every process the suite
started, from ``getrusage(RUSAGE_CHILDREN)``), the pytest summary and the slowest tests.
Around the runs it times a fixed pure-Python loop (10**7 additions), so that a slow period
of a shared host shows: on the AMD EPYC machine of issue 24 the same loop took 0.83-1.78 s
in one day, and the suite's time moves with it.

Run ``python benchmarks/suite.py [--runs 2] [--write]`` from the repository root in the
Quick start's environment; ``--write`` puts the table in the "suite" section of
benchmarks/results.md. Nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import simulator  # noqa: E402  (machine(), update_results(), md_table())

TARGET_S = 150.0
"""The suite's target on the 2-core reference machine (issue 24)."""


def python_loop() -> float:
    """Seconds of a fixed pure-Python loop (the host's speed at this moment)."""
    t0 = time.perf_counter()
    s = 0
    for i in range(10**7):
        s += i
    return time.perf_counter() - t0


def run_suite(durations: int = 10) -> dict:
    """One ``python -m pytest`` in the repository: wall, CPU, summary, slowest tests."""
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)  # as a user's shell has it
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", f"--durations={durations}",
                           "-p", "no:cacheprovider"], cwd=ROOT, env=env, capture_output=True,
                          text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    summary = next((line.strip("= ") for line in reversed(proc.stdout.splitlines())
                    if re.search(r"\d+ (passed|failed)", line)), "no summary")
    slow = re.findall(r"^([\d.]+)s (call|setup|teardown)\s+(.+)$", proc.stdout, re.M)
    return {"wall": wall, "cpu": cpu, "summary": summary, "returncode": proc.returncode,
            "slowest": [(float(s), when, name) for s, when, name in slow]}


def report(runs: list[dict], loops: list[float]) -> str:
    rows = [(i + 1, f"{r['wall']:.1f}", f"{r['cpu']:.1f}",
             "yes" if r["wall"] <= TARGET_S else "no", r["summary"])
            for i, r in enumerate(runs)]
    lines = [f"Machine: {simulator.machine()}. Target: <= {TARGET_S:.0f} s on the 2-core "
             "reference machine, caches present (the runs after the first).",
             f"Fixed Python loop (10^7 additions) around the runs: "
             f"{', '.join(f'{x:.2f}' for x in loops)} s.", "",
             simulator.md_table(["run", "wall (s)", "CPU (s)", f"<= {TARGET_S:.0f} s",
                                 "pytest"], rows), "",
             "Slowest tests of the last run:", ""]
    lines += [f"{i + 1}. {s:.1f} s {when}: `{name}`"
              for i, (s, when, name) in enumerate(runs[-1]["slowest"])]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=2,
                    help="runs of the suite (the first refills the caches; default 2)")
    ap.add_argument("--durations", type=int, default=10, help="slowest tests listed")
    ap.add_argument("--write", action="store_true",
                    help="update the 'suite' section of benchmarks/results.md")
    args = ap.parse_args(argv)
    if args.runs < 1:
        ap.error(f"--runs = {args.runs}: expected >= 1")
    loops, runs = [python_loop()], []
    for i in range(args.runs):
        res = run_suite(args.durations)
        runs.append(res)
        loops.append(python_loop())
        print(f"run {i + 1}: {res['wall']:.1f} s wall, {res['cpu']:.1f} s CPU; "
              f"{res['summary']} (exit {res['returncode']})", flush=True)
    text = report(runs, loops)
    print()
    print(text)
    if args.write:
        simulator.update_results("suite", text)
        print(f"\nwrote {simulator.RESULTS}")
    return max(r["returncode"] for r in runs)


if __name__ == "__main__":
    sys.exit(main())
