"""``python -m snakemake ARGS``, each run forked from a process that has imported Snakemake.

A Snakemake start costs about 2.1 s on the 2-core reference machine, and 1.2 s of it is
importing Snakemake and what it imports (its command line, scheduler, persistence, pandas
for its params check, the plugin registries): the same in every run. The suite starts
Snakemake some forty times. Here one *warm* process per test worker imports all that once,
and every run is a fork of it: a fresh process, with its own working directory,
environment, ``sys.path`` (the copy's ``src/`` first, as ``PYTHONPATH`` puts it), argv,
stdout and stderr, that then runs Snakemake's own entry point (``snakemake.cli.main``), as
``python -m snakemake`` does. Nothing of the workflow is imported before the fork: the
``Snakefile`` and the package ``replicate`` are read by the child, from the copy.

The runs of one worker share the warm process's string-hash seed (``PYTHONHASHSEED``),
where plain runs each draw one: only the order of a set's items in Snakemake's usage
message was seen to differ. The warm process is single-threaded and holds no open files but
its two pipes, so the fork is safe. The runs that a test signals or that must be the command
a user types (the interruption tests, the README's commands, a cluster executor's job
scripts) start Snakemake as a plain subprocess. ``REPLICATE_TEST_WARM_SNAKEMAKE=0`` makes
every run a plain subprocess. ``tests/test_warm_snakemake.py`` checks that a forked run is
the plain run (issue 24: the suite's budget).

Protocol (one request at a time, JSON lines on the warm process's stdin and stdout): a
request ``{"argv", "cwd", "env", "stdout", "stderr"}`` (the last two are file paths);
replies ``{"pid"}`` at once, then ``{"status"}`` (the exit code, or minus the signal number)
when the run ends.
"""

from __future__ import annotations

import atexit
import json
import os
import select
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

PREIMPORT = ("snakemake.cli", "snakemake.api", "snakemake.workflow", "snakemake.dag",
             "snakemake.persistence", "snakemake.scheduling.milp", "pandas")
"""What the warm process imports: most of a Snakemake start (not the workflow)."""

REGISTRIES = ("executor", "storage", "logger", "scheduler", "report")
"""Snakemake's plugin registries, which the warm process fills (installed plugins)."""


def enabled() -> bool:
    """Whether runs fork from the warm process (``REPLICATE_TEST_WARM_SNAKEMAKE``, default
    on where ``os.fork`` exists)."""
    return hasattr(os, "fork") and os.environ.get("REPLICATE_TEST_WARM_SNAKEMAKE", "1") != "0"


# ---- the warm process ----------------------------------------------------------------------


def _child(req: dict, proto: tuple[int, int]) -> None:
    """In the fork: become the run ``python -m snakemake ARGV`` in ``cwd`` with ``env``."""
    code = 1
    try:
        os.setpgrp()  # its own process group: a timeout kills the run and its jobs
        for fd in proto:
            os.close(fd)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        for sig in (signal.SIGTERM, signal.SIGHUP):
            signal.signal(sig, signal.SIG_DFL)
        null = os.open(os.devnull, os.O_RDONLY)
        out = os.open(req["stdout"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        err = os.open(req["stderr"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        for fd, target in ((null, 0), (out, 1), (err, 2)):
            os.dup2(fd, target)
            os.close(fd)
        os.chdir(req["cwd"])
        os.environ.clear()
        os.environ.update(req["env"])
        # sys.path of `python -m snakemake` started in cwd with this PYTHONPATH
        extra = [p for p in req["env"].get("PYTHONPATH", "").split(os.pathsep) if p]
        sys.path[:] = [req["cwd"], *extra, *sys.path[1:]]
        sys.dont_write_bytecode = bool(req["env"].get("PYTHONDONTWRITEBYTECODE"))
        import snakemake
        from snakemake.cli import main
        from snakemake.workflow import Workflow

        Workflow._rundir = str(Path.cwd().absolute())  # read when Snakemake is imported

        # as `python -m snakemake` sets it (the log's "Command:" line)
        sys.argv = [str(Path(snakemake.__file__).with_name("__main__.py")), *req["argv"]]

        try:
            main(req["argv"])
            code = 0
        except SystemExit as exc:
            if exc.code is None or isinstance(exc.code, int):
                code = exc.code or 0
            else:  # sys.exit("message"), as the interpreter reports it
                print(exc.code, file=sys.stderr)
                code = 1
        except KeyboardInterrupt:
            code = 130
        except BaseException:  # what the interpreter would print before exiting
            import traceback

            traceback.print_exc()
            code = 1
        import logging

        atexit._run_exitfuncs()  # what a normal interpreter exit does
        logging.shutdown()
    finally:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(code)


def serve() -> None:
    """The warm process: import :data:`PREIMPORT`, then fork one run per request."""
    import importlib

    proto_in, proto_out = os.dup(0), os.dup(1)
    null = os.open(os.devnull, os.O_RDWR)
    os.dup2(null, 0)
    os.dup2(null, 1)  # nothing the imports print reaches the protocol
    os.close(null)
    for name in PREIMPORT:
        importlib.import_module(name)
    for kind in REGISTRIES:  # each registry (a singleton) collects its plugins once
        getattr(importlib.import_module(f"snakemake_interface_{kind}_plugins.registry"),
                f"{kind.capitalize()}PluginRegistry")()
    sys.stdout.flush()  # (nothing an import printed is left to reach a run's output)
    sys.stderr.flush()

    def reply(msg: dict) -> None:
        os.write(proto_out, (json.dumps(msg) + "\n").encode())

    running = {"pid": 0}

    def forward(sig, _frame):  # a Ctrl-C or kill of the test run reaches the run, too
        if running["pid"]:
            try:
                os.killpg(running["pid"], sig)
            except ProcessLookupError:
                pass

    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, forward)
    reply({"ready": True})
    with os.fdopen(proto_in, "r", encoding="utf-8") as requests:
        for line in requests:
            req = json.loads(line)
            pid = os.fork()
            if pid == 0:
                _child(req, (requests.fileno(), proto_out))
            running["pid"] = pid
            reply({"pid": pid})
            _, status = os.waitpid(pid, 0)
            running["pid"] = 0
            reply({"status": os.waitstatus_to_exitcode(status)})


# ---- the test side ---------------------------------------------------------------------------


class _Warm:
    """The test worker's warm process (started on first use, one run at a time)."""

    def __init__(self) -> None:
        self.proc: subprocess.Popen | None = None
        self.lock = threading.Lock()
        self.buf = b""

    def _start(self) -> subprocess.Popen:
        env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        self.buf = b""
        self.proc = subprocess.Popen(
            [sys.executable, "-c", "from tests.warm_snakemake import serve; serve()"],
            cwd=Path(__file__).resolve().parents[1], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, env=env, bufsize=0)
        atexit.register(self._stop, self.proc)
        if (self._read(120) or {}).get("ready") is not True:
            raise RuntimeError("the warm Snakemake process did not start "
                               f"(exit status {self.proc.poll()})")

    @staticmethod
    def _stop(proc: subprocess.Popen) -> None:
        """At the worker's exit: end the warm process (its runs' CPU time is then counted
        in the worker's children, as a plain subprocess's is)."""
        if proc.poll() is None:
            proc.stdin.close()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()

    def _read(self, timeout: float | None) -> dict | None:
        """The next reply, or None after ``timeout`` s (unbuffered: a reply already read
        from the pipe is never waited for)."""
        deadline = None if timeout is None else time.monotonic() + timeout
        fd = self.proc.stdout.fileno()
        while b"\n" not in self.buf:
            left = None if deadline is None else max(0.0, deadline - time.monotonic())
            if not select.select([fd], [], [], left)[0]:
                return None
            chunk = os.read(fd, 65536)
            if not chunk:
                raise RuntimeError("the warm Snakemake process ended")
            self.buf += chunk
        line, self.buf = self.buf.split(b"\n", 1)
        return json.loads(line)

    def run(self, argv: list[str], cwd, env: dict, timeout: float):
        with self.lock:
            if self.proc is None or self.proc.poll() is not None:
                self._start()
            with tempfile.TemporaryDirectory(prefix="warm-snakemake-") as tmp:
                out, err = Path(tmp) / "stdout", Path(tmp) / "stderr"
                self.proc.stdin.write((json.dumps({
                    "argv": argv, "cwd": str(Path(cwd).resolve()), "env": env,
                    "stdout": str(out), "stderr": str(err)}) + "\n").encode())
                pid = self._read(None)["pid"]
                done = self._read(timeout)
                if done is None:  # as subprocess.run: kill, then raise
                    os.killpg(pid, signal.SIGKILL)
                    self._read(None)
                    raise subprocess.TimeoutExpired(["snakemake", *argv], timeout,
                                                    out.read_text(), err.read_text())
                return subprocess.CompletedProcess(
                    [sys.executable, "-m", "snakemake", *argv], done["status"],
                    out.read_text(errors="replace"), err.read_text(errors="replace"))


_WARM = _Warm()


def run(argv: list[str], cwd, env: dict, timeout: float) -> subprocess.CompletedProcess:
    """``python -m snakemake ARGV`` in ``cwd`` with ``env``: forked from the warm process
    when :func:`enabled`, else a plain subprocess. As :func:`subprocess.run` with
    ``capture_output=True, text=True``: ``.returncode``, ``.stdout``, ``.stderr``, and
    :class:`subprocess.TimeoutExpired` after ``timeout`` s (the run and its jobs killed)."""
    if not enabled():
        return subprocess.run([sys.executable, "-m", "snakemake", *argv], cwd=cwd, env=env,
                              capture_output=True, text=True, timeout=timeout)
    return _WARM.run(list(argv), cwd, env, timeout)
