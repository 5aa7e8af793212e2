"""Reproduce Snakemake's SIGTERM deadlock: a SIGTERM while Snakemake registers a finished
job's outputs hangs it for good (docs/assumptions.md, A-REL-3; issue 24).

Snakemake 9.27's local scheduler (``snakemake/scheduling/job_scheduler.py``) handles SIGTERM
with ``exit_gracefully``, which takes ``self._lock``, a non-reentrant ``threading.Lock``.
Python runs a signal handler in the main thread, between two bytecodes of whatever that
thread is doing; the main thread holds the same lock while it post-processes finished jobs
(``schedule`` -> ``with self._lock: self._finish_jobs()``: output checks and metadata). A
SIGTERM delivered there makes the handler wait for a lock that only the interrupted frame
below it can release: Snakemake never exits, and a SIGINT afterwards does not help either
(only SIGKILL, then ``snakemake --unlock``).

The script makes that window long and deterministic: a job with 20000 outputs, so that
registering them takes seconds; it sends SIGTERM to Snakemake once the outputs' metadata is
being written, and reports whether Snakemake exited. A control run sends the signal while the
job is still running (Snakemake then exits after the job, as documented).

    python benchmarks/snakemake_sigterm_race.py [--outputs 20000] [--wait 60]

The project's workflow jobs write one or two outputs, but a job's exit and its registration
still take up to about a second on a loaded machine: ``tests/test_workflow.py`` hung in about
one SIGTERM run in five while it signalled 0.2-0.5 s after an output appeared, and now
signals once the running jobs and the outputs have not changed for a second, when only one
long design is left running.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SNAKEFILE = """
rule all:
    input: "done.txt"
rule many:
    output: [f"o/{{i}}" for i in range({n})]
    shell: "{python} make.py"
rule after:
    input: rules.many.output
    output: "done.txt"
    shell: "touch {{output}}"
"""

MAKE = """import os, time
time.sleep({sleep})
os.makedirs("o", exist_ok=True)
for i in range({n}):
    open(f"o/{{i}}", "w").close()
"""


def trial(n: int, wait_s: float, in_window: bool) -> str:
    """Run the workflow in a new folder, SIGTERM Snakemake (while the job runs, or while its
    outputs are registered), and say what happened."""
    with tempfile.TemporaryDirectory() as d:
        Path(d, "Snakefile").write_text(SNAKEFILE.format(n=n, python=sys.executable))
        Path(d, "make.py").write_text(MAKE.format(n=n, sleep=0 if in_window else 3))
        proc = subprocess.Popen([sys.executable, "-m", "snakemake", "--cores", "1", "-q"],
                                cwd=d, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True, start_new_session=True)
        metadata = Path(d, ".snakemake", "metadata")
        t0 = time.monotonic()
        while proc.poll() is None and time.monotonic() - t0 < 300:
            if in_window and metadata.is_dir() and len(os.listdir(metadata)) > 100:
                break  # the job has ended: Snakemake is registering its outputs
            incomplete = Path(d, ".snakemake", "incomplete")
            if not in_window and incomplete.is_dir() and any(incomplete.iterdir()):
                time.sleep(1.0)
                break  # the job is running (it sleeps 3 s before writing)
            time.sleep(0.01)
        if proc.poll() is not None:
            return f"finished before the signal (rc {proc.returncode})"
        os.kill(proc.pid, signal.SIGTERM)
        t = time.monotonic()
        try:
            out, _ = proc.communicate(timeout=wait_s)
            said = " (Snakemake: 'Will exit after finishing currently running jobs')" if (
                "Will exit after finishing" in out) else ""
            return (f"exited {time.monotonic() - t:.1f} s after SIGTERM (rc {proc.returncode})"
                    + said)
        except subprocess.TimeoutExpired:
            pass
        os.kill(proc.pid, signal.SIGINT)
        try:
            proc.communicate(timeout=10)
            return f"HUNG {wait_s:g} s after SIGTERM; exited after a SIGINT"
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
            return f"HUNG {wait_s:g} s after SIGTERM and 10 s after a SIGINT; killed"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--outputs", type=int, default=20000, help="outputs of the one job")
    ap.add_argument("--wait", type=float, default=60.0, help="seconds to wait for the exit")
    args = ap.parse_args(argv)
    import snakemake

    print(f"Snakemake {snakemake.__version__}, one job with {args.outputs} outputs")
    print("SIGTERM while the job runs (control):        ",
          trial(args.outputs, args.wait, in_window=False), flush=True)
    print("SIGTERM while its outputs are registered:    ",
          trial(args.outputs, args.wait, in_window=True), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
