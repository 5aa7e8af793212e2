"""Every command the README shows works after its first Quick start command alone (issue 22).

The commands are read from README.md itself: every line of a shell code block (```sh``) and
every inline ```snakemake ...``` / ```python -m replicate ...``` command of the prose. So a
command added to the README is tested without anyone having to list it here; a command that
cannot run on this machine is listed in :data:`INSTEAD` or :data:`NOT_RUN` with its reason,
and an entry whose command has left the README fails
(:func:`test_every_exception_is_still_in_the_readme`).

Each command runs in an environment built like the first Quick start command: a copy of the
shared complete run (fixture ``clean_run``) in which that command itself is run, i.e.
``python3 -m venv .venv`` (no system site packages), ``pip install -e .`` (no test extra,
so no pygments, sympy or hypothesis from the test tools) and ``snakemake --cores 2`` (a
no-op after the complete run). The commands after it run with that ``.venv`` activated
and nothing of the test environment on ``PATH`` or ``PYTHONPATH``.

The virtual environment takes a minute or more to install, so the workspace is kept at
``.cache/readme-workspace/`` of the repository and its ``.venv`` is reused while the SHA-256
of the project's runtime dependencies and the Python version is the one it was built for;
a changed dependency gives a new, empty environment (``REPLICATE_FRESH_VENV=1`` forces
one). Everything else in the workspace is replaced by the session's complete run. The first
command (with its ``pip install -e .``, 15-20 s) runs again when ``pyproject.toml``, the
command or the environment's dependencies changed since it last ran there (a fresh clone
and CI always run it); its ``snakemake --cores 2`` part runs in every session as a README
command of its own (one session at a time per checkout: the workspace is not per session).

The report test opens ``report.html`` (built by the README's report command) in headless
Chromium over the DevTools protocol, collects console errors and uncaught exceptions, and
walks the page as a reader would: the result categories, then Fig. 2, then the comparison.
It skips, saying why, where Chromium is not installed (``.ci/run`` installs Debian's).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
SHELL_LANGUAGES = {"sh", "bash", "shell", "console"}
FENCE = re.compile(r"^```([\w-]*)[^\n]*\n(.*?)^```", re.M | re.S)
INLINE = re.compile(r"`((?:snakemake|python3? -m replicate)(?: [^`]*)?)`")
TIMEOUT = 600  # s, one command


def readme_commands(text: str) -> list[str]:
    """The shell commands README.md shows, in order, each once.

    >>> readme_commands("Run `snakemake --cores 2 x`.\\n```sh\\na && b  # c\\n```\\n"
    ...                 "```\\nnot a shell block\\n```\\n")
    ['a && b', 'snakemake --cores 2 x']
    """
    found = []
    for lang, body in FENCE.findall(text):
        if lang in SHELL_LANGUAGES:
            for line in body.splitlines():
                line = re.sub(r"\s+#.*$", "", line).strip()
                if line and not line.startswith("#"):
                    found.append(line)
    found += [" ".join(c.split()) for c in INLINE.findall(FENCE.sub("", text))]
    return list(dict.fromkeys(found))


COMMANDS = readme_commands(README.read_text(encoding="utf-8"))
QUICK_START = COMMANDS[0]
"""The first Quick start command: builds the environment and runs the replication."""

PLACEHOLDERS = {"<output>": "results/comparison.md"}
"""A placeholder of the README's prose and the file used for it."""

SLURM = "snakemake --profile profiles/slurm --configfile profiles/slurm/large_study.yaml"
INSTEAD = {
    SLURM: ("snakemake -n --profile profiles/slurm --configfile profiles/slurm/large_study.yaml",
            "submits 40 shard jobs to a SLURM cluster from its login node; the dry run plans "
            "them with the profile (needs `pip install -e \".[cluster]\"`)"),
    "snakemake --cores 2 sensitivity": (
        "snakemake -n --cores 2 sensitivity",
        "runs every variant of docs/choices.yaml (far beyond the suite's 150 s); its jobs run "
        "on a small study in tests/studies/sensitivity/test_sensitivity_workflow.py"),
    "snakemake --cores 2 general_faults": (
        "snakemake -n --cores 2 general_faults",
        "the 56-mode design and the runs with a fault in each joint take minutes; the "
        "designs and runs are tested on their own in tests/studies/general_faults/"),
    "snakemake --cores 1 quasi_lpv_readings": (
        "snakemake -n --cores 1 quasi_lpv_readings",
        "designs six more quasi-LPV designs and their runs (minutes); the readings are tested "
        "in tests/studies/quasi_lpv_readings/ (and its degrees AAA design stops, A-QLPV-20)"),
    "snakemake --cores 2 verdicts": (
        "snakemake -n --cores 2 verdicts",
        "72 run sets over 32 plants (about 5 min on 2 cores); the study is tested on 4 plants "
        "in tests/studies/verdicts/"),
}
"""Commands that cannot run within the suite: what runs instead, and why."""

NOT_RUN = {
    COMMANDS[1]: "installs the test extra and runs this test suite (CI runs it through "
                 ".ci/run); from inside the suite it would recurse",
    "python -m replicate ...": "stands for the rules' commands, which the completed run ran "
                               "(`python -m replicate --help` lists them)",
}
"""Commands not run at all, with the reason."""


# --- the environment of the first Quick start command -------------------------------------
def _venv_key() -> str:
    """SHA-256 of what the environment's packages depend on: the runtime dependencies,
    the build system and the Python version (not the test extra)."""
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    what = {"dependencies": meta["project"]["dependencies"],
            "build-system": meta["build-system"],
            "python": subprocess.run(["python3", "-c", "import sys; print(sys.version)"],
                                     env=user_env(), capture_output=True, text=True).stdout}
    return hashlib.sha256(json.dumps(what, sort_keys=True).encode()).hexdigest()[:16]


def _install_key(venv_key: str) -> str:
    """SHA-256 of what the first Quick start command's ``pip install -e .`` is a function
    of: the environment's dependencies (``venv_key``), ``pyproject.toml`` (the package's
    metadata, entry points and package data) and the command itself. The editable install
    maps the package to the workspace's ``src/``, whose contents each session replaces, so
    an install made for the same key stays valid."""
    h = hashlib.sha256(venv_key.encode())
    h.update((ROOT / "pyproject.toml").read_bytes())
    h.update(QUICK_START.encode())
    return h.hexdigest()[:16]


def user_env() -> dict:
    """A user's shell: nothing of the test environment (its venv, PYTHONPATH, profile)."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("VIRTUAL_ENV", "PYTHONPATH", "PYTHONHOME", "SNAKEMAKE_PROFILE",
                        "REPLICATE_PARSE_CACHE")
           and not k.startswith("PYTEST")}
    mine = str(Path(sys.executable).parent)
    env["PATH"] = os.pathsep.join(p for p in env.get("PATH", "").split(os.pathsep)
                                  if p and p != mine)
    return env


def run_shell(workspace: Path, command: str, activate: bool = True):
    """``bash -c COMMAND`` in ``workspace`` (after ``. .venv/bin/activate``); ``.out``
    holds stdout and stderr merged."""
    script = f". .venv/bin/activate && {command}" if activate else command
    proc = subprocess.run(["bash", "-c", script], cwd=workspace, env=user_env(),
                          capture_output=True, text=True, timeout=TIMEOUT)
    proc.out = proc.stdout + proc.stderr
    return proc


WORKSPACE = ROOT / ".cache" / "readme-workspace"
"""Where the README's commands run: a fixed place, so that the environment's scripts (their
``#!`` lines name it) stay valid from one session to the next."""


@pytest.fixture(scope="session")
def readme_workspace(clean_run) -> Path:
    """The complete run, copied to :data:`WORKSPACE`, in which the first Quick start
    command has run (its ``.venv`` kept from an earlier session with the same runtime
    dependencies)."""
    if shutil.which("python3", path=user_env()["PATH"]) is None:
        pytest.skip("no python3 on the PATH: the Quick start cannot be run here")
    ws, key = WORKSPACE, _venv_key()
    key_file, installed_file = ws / ".venv-dependencies", ws / ".quick-start-installed"
    keep = (os.environ.get("REPLICATE_FRESH_VENV") != "1" and key_file.is_file()
            and key_file.read_text() == key)
    installed = _install_key(key)
    kept = (".venv", key_file.name, installed_file.name, "quick_start.log")
    if ws.exists():
        for child in ws.iterdir():
            if not (keep and child.name in kept):
                shutil.rmtree(child) if child.is_dir() and not child.is_symlink() else (
                    child.unlink())
    shutil.copytree(clean_run, ws, symlinks=True, dirs_exist_ok=True)  # keeps the mtimes
    for name in ("pyproject.toml", "benchmarks", "tests"):  # the rest of a clone
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, ws / name, dirs_exist_ok=True,
                            ignore=shutil.ignore_patterns("__pycache__", ".*", "*.pyc"))
        else:
            shutil.copy2(src, ws / name)
    if keep and installed_file.is_file() and installed_file.read_text() == installed:
        return ws  # installed by an earlier session from the same pyproject.toml
    installed_file.unlink(missing_ok=True)
    proc = run_shell(ws, QUICK_START, activate=False)
    (ws / "quick_start.log").write_text(proc.out)
    assert proc.returncode == 0, proc.out[-5000:]
    key_file.write_text(key)
    installed_file.write_text(installed)
    return ws


_RESULTS: dict[str, subprocess.CompletedProcess] = {}


@pytest.fixture(scope="session")
def readme_result(readme_workspace):
    """``readme_result(command)``: the README command's run in the workspace (once)."""
    def result(command: str):
        if command not in _RESULTS:
            line = command
            for key, value in PLACEHOLDERS.items():
                line = line.replace(key, value)
            _RESULTS[command] = run_shell(readme_workspace, line)
        return _RESULTS[command]
    return result


# --- the commands ----------------------------------------------------------------------------
def test_the_readme_shows_its_commands():
    """The extraction finds the Quick start and the documented commands (control case)."""
    assert QUICK_START.startswith("python3 -m venv .venv") and "pip install -e . " in QUICK_START
    assert "snakemake --report report.html" in COMMANDS
    assert "python -m replicate readme" in COMMANDS
    assert len(COMMANDS) >= 10, COMMANDS


def test_every_exception_is_still_in_the_readme():
    """A listed exception whose command has left the README is a stale entry."""
    assert set(INSTEAD) | set(NOT_RUN) <= set(COMMANDS), \
        sorted((set(INSTEAD) | set(NOT_RUN)) - set(COMMANDS))


def test_the_quick_start_installs_no_test_tool(readme_workspace):
    """The environment is the runtime one: the test extra's tools are absent, the
    report's pygments is present."""
    probe = ("import importlib.util as u; "
             "print([m for m in ('pytest', 'hypothesis', 'sympy', 'pygments', 'scs') "
             "if u.find_spec(m)])")
    proc = run_shell(readme_workspace, f"python -c {shlex.quote(probe)}")
    assert proc.returncode == 0, proc.out
    assert proc.stdout.strip() == "['pygments', 'scs']", proc.out


def test_every_package_module_and_benchmark_imports_in_the_runtime_environment(
        readme_workspace):
    """Every module of the package (what any rule's command may import) and every
    benchmark script's top level import with the runtime dependencies alone."""
    probe = "\n".join([
        "import importlib, importlib.util, pkgutil, pathlib, sys, replicate",
        "sys.path.insert(0, '.')",
        "bad = []",
        "for m in pkgutil.walk_packages(replicate.__path__, 'replicate.'):",
        "    if m.name.endswith('.__main__'): continue",
        "    try: importlib.import_module(m.name)",
        "    except Exception as e: bad.append(f'{m.name}: {e!r}')",
        "sys.path.insert(0, 'benchmarks')",
        "for p in sorted(pathlib.Path('benchmarks').glob('*.py')):",
        "    spec = importlib.util.spec_from_file_location('bench_' + p.stem, p)",
        "    try: spec.loader.exec_module(importlib.util.module_from_spec(spec))",
        "    except Exception as e: bad.append(f'{p}: {e!r}')",
        "print('BAD', bad)",
    ])
    proc = run_shell(readme_workspace, f"python -c {shlex.quote(probe)}")
    assert proc.returncode == 0, proc.out[-3000:]
    assert "BAD []" in proc.stdout, proc.out[-3000:]


def _is_run(command: str) -> bool:
    """A command that runs jobs (not a dry run, the linter, the report or --help)."""
    words = command.split()
    return words[0] == "snakemake" and not {"-n", "--dry-run", "--lint", "--report"} & set(
        words)


@pytest.mark.slow
@pytest.mark.parametrize("command", COMMANDS)
def test_readme_command_works(command, readme_workspace, readme_result):
    """The command exits 0 without a traceback; a run after the complete one has nothing
    to do (the Quick start's environment gives the same code paths and parameters)."""
    if command in NOT_RUN:
        pytest.skip(f"not run: {NOT_RUN[command]}")
    if command == QUICK_START:
        out = (readme_workspace / "quick_start.log").read_text()
        assert "Nothing to be done" in out, out[-3000:]
        return
    reason = ""
    if command in INSTEAD:
        substitute, reason = INSTEAD[command]
        if command == SLURM and run_shell(
                readme_workspace, "python -c 'import snakemake_executor_plugin_slurm'"
        ).returncode != 0:
            pytest.skip(f"{reason}; snakemake-executor-plugin-slurm is not installed in the "
                        "Quick start's environment (the cluster extra)")
        command = substitute
    proc = readme_result(command)
    assert proc.returncode == 0, f"{command} ({reason}):\n{proc.out[-4000:]}"
    assert "Traceback" not in proc.out, proc.out[-4000:]
    if _is_run(command):
        assert "Nothing to be done" in proc.out, proc.out[-3000:]


# --- the report in a browser --------------------------------------------------------------------
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync")
CATEGORIES = ("Figures of the paper", "Tables of the paper")


def report_categories() -> list[str]:
    """The report categories of the default run's rules (the studies outside the default
    run, sensitivity, general faults, the quasi-LPV readings and the verdicts, put none in
    its report)."""
    found = []
    for smk in sorted((ROOT / "workflow" / "rules").glob("*.smk")):
        if smk.stem not in ("sensitivity", "general_faults", "quasi_lpv_readings", "verdicts"):
            found += re.findall(r'category="([^"]+)"', smk.read_text(encoding="utf-8"))
    return sorted(set(found))


class Browser:
    """Headless Chromium driven over the DevTools protocol; every console error, uncaught
    exception and error log entry of the page is kept in :attr:`errors`."""

    def __init__(self, chromium: str, profile: Path):
        import websocket  # websocket-client (the test extra)

        self.proc = subprocess.Popen(
            [chromium, *CHROMIUM_FLAGS, f"--user-data-dir={profile}",
             "--remote-debugging-port=0", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        url, deadline = None, time.monotonic() + 60
        while url is None and time.monotonic() < deadline:
            line = self.proc.stderr.readline()
            if not line and self.proc.poll() is not None:
                raise RuntimeError(f"chromium exited with {self.proc.returncode}")
            m = re.search(r"DevTools listening on (ws://\S+)", line)
            url = m and m.group(1)
        if url is None:
            raise RuntimeError("chromium did not open its DevTools port within 60 s")
        port = re.search(r":(\d+)/", url).group(1)
        page = self._page_target(port)
        self.ws = websocket.create_connection(page, timeout=60, suppress_origin=True)
        self.next_id, self.errors, self.events = 0, [], []
        for method in ("Runtime.enable", "Log.enable", "Page.enable"):
            self.call(method)

    @staticmethod
    def _page_target(port: str) -> str:
        from urllib.request import urlopen

        for _ in range(100):
            with urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10) as fh:
                pages = [t for t in json.load(fh) if t["type"] == "page"]
            if pages:
                return pages[0]["webSocketDebuggerUrl"]
            time.sleep(0.1)
        raise RuntimeError("chromium opened no page")

    def _event(self, msg: dict) -> None:
        method, p = msg.get("method"), msg.get("params", {})
        if method == "Runtime.exceptionThrown":
            d = p["exceptionDetails"]
            self.errors.append(f"exception: {d.get('exception', {}).get('description', d)}")
        elif method == "Runtime.consoleAPICalled" and p["type"] in ("error", "assert"):
            self.errors.append("console.error: " + " ".join(
                str(a.get("value", a.get("description", ""))) for a in p["args"]))
        elif method == "Log.entryAdded" and p["entry"]["level"] == "error":
            self.errors.append(f"log: {p['entry']['text']} ({p['entry'].get('url', '')})")
        self.events.append(method)

    def call(self, method: str, **params) -> dict:
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == self.next_id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            self._event(msg)

    def js(self, expression: str):
        """The value of a JavaScript expression in the page."""
        res = self.call("Runtime.evaluate", expression=expression, returnByValue=True,
                        awaitPromise=True)
        if "exceptionDetails" in res:
            raise RuntimeError(f"{expression}: {res['exceptionDetails']}")
        return res["result"].get("value")

    def wait_for(self, expression: str, timeout: float = 60.0):
        """Poll ``expression`` until it is truthy; return its value (None on timeout)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = self.js(expression)
            if value:
                return value
            time.sleep(0.25)
        return None

    def close(self) -> None:
        try:
            self.ws.close()
        finally:
            self.proc.kill()
            self.proc.wait()


CLICK = """(text => {
  const all = [...document.querySelectorAll('a, button, li, td, span, div, p, h1, h2, h3')];
  const hits = all.filter(e => e.offsetParent !== null && e.innerText
                               && e.innerText.trim() === text);
  if (!hits.length) return false;
  const e = hits[hits.length - 1];
  (e.closest('a, button') || e).click();
  return true;
})(%s)"""
"""JavaScript: click the innermost visible element whose text is the given one."""


def chromium_path() -> str | None:
    return next(filter(None, map(shutil.which, ("chromium", "chromium-browser"))), None)


@pytest.fixture()
def browser(tmp_path):
    chromium = chromium_path()
    if chromium is None:
        pytest.skip("Chromium is not installed (.ci/run installs Debian's chromium with "
                    "apt-get where it is missing; it could not here): the report is not "
                    "opened in a browser")
    pytest.importorskip("websocket", reason="websocket-client (the test extra) is missing")
    b = Browser(chromium, tmp_path / "chromium-profile")
    yield b
    b.close()


REPORT = "snakemake --report report.html"
SHOW = """(text => {
  const row = [...document.querySelectorAll('tr')].find(
    r => r.cells.length && r.cells[0].innerText.trim() === text);
  if (!row) return null;
  const eye = row.querySelector('a[iconname=eye]');
  if (!eye) return null;
  eye.click();
  return eye.getAttribute('href');
})(%s)"""
"""JavaScript: press the 'show' (eye) button of the table row titled with the given text;
its link (``#`` for what the page shows itself, a ``data:`` URI for a file it opens)."""
FIGURE = """(name => [...document.querySelectorAll('img')].some(
  i => i.src.includes('filename=' + name + ';') && i.complete && i.naturalWidth > 0))(%s)"""
"""JavaScript: an image of that file name is shown (decoded, non-empty)."""
LISTED = """(names => { const t = document.body ? document.body.innerText : '';
  return names.every(n => t.includes(n)) ? t : null; })(%s)"""
"""JavaScript: the page's text once every one of the given names is on it."""
DATA_TEXT = """(href => new TextDecoder().decode(Uint8Array.from(
  atob(href.slice(href.indexOf(',') + 1)), c => c.charCodeAt(0))))(%s)"""
"""JavaScript: the text of a base64 ``data:`` URI."""


def _report(readme_result) -> subprocess.CompletedProcess:
    assert REPORT in COMMANDS, "the README no longer shows the report command"
    proc = readme_result(REPORT)
    assert proc.returncode == 0, proc.out[-4000:]
    return proc


@pytest.mark.slow
def test_report_holds_every_figure_and_table(readme_workspace, readme_result):
    """``report.html`` embeds Figs. 2-21, Tables I-IV (CSV) and the comparison, and every
    caption rendered."""
    proc = _report(readme_result)
    html = (readme_workspace / "report.html").read_text(encoding="utf-8")
    expected = {f"fig{n:02d}.png" for n in range(2, 22)} | {
        f"table{n}.csv" for n in (1, 2, 3, 4)} | {"comparison.md", "disturbance_ratio.csv"}
    missing = sorted(f for f in expected if f"filename={f};" not in html)
    assert missing == [], missing
    assert "ERROR" not in proc.out, proc.out[-2000:]


@pytest.mark.slow
def test_report_renders_in_headless_chromium(readme_workspace, readme_result, browser):
    """The report page renders without a console error, lists the result categories, and a
    reader reaches Fig. 2 (Figures of the paper > VI-A > show) and the comparison (Comparison
    with the paper > results/comparison.md, which opens the file itself)."""
    from replicate.core import vocabulary as V

    _report(readme_result)
    page = (readme_workspace / "report.html").resolve().as_uri()
    categories = report_categories()
    listed = LISTED % json.dumps(categories)
    b = browser
    b.call("Page.navigate", url=page)
    if not b.wait_for(listed):
        text = b.js("document.body ? document.body.innerText : ''")
        pytest.fail(f"categories not listed within 60 s: "
                    f"{[c for c in categories if c not in text]}\n{text[:2000]}")

    fig = V.FIGURES["02"]
    assert b.js(CLICK % json.dumps("Figures of the paper"))
    assert b.wait_for(CLICK % json.dumps(fig.section), 10), "no sub-category " + fig.section
    assert b.wait_for(f"document.body.innerText.includes({json.dumps(fig.caption)})", 10)
    assert b.js(SHOW % json.dumps("Fig. 2")) is not None, "no row for Fig. 2"
    assert b.wait_for(FIGURE % json.dumps("fig02.png"), 10), "Fig. 2 is not shown"

    b.call("Page.navigate", url=page)
    assert b.wait_for(listed)
    assert b.js(CLICK % json.dumps("Comparison with the paper"))
    link = b.wait_for(SHOW % json.dumps(V.COMPARISON), 10)
    assert link and link.startswith("data:text/markdown"), link and link[:80]
    shown = b.js(DATA_TEXT % json.dumps(link))
    assert shown == (readme_workspace / V.COMPARISON).read_text(encoding="utf-8")
    time.sleep(0.5)  # let late errors of the last action arrive
    b.js("0")
    assert b.errors == [], b.errors
