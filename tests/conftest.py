"""Shared fixtures: the repository root and the validated configuration."""

from __future__ import annotations

import os

# One BLAS thread per process, as in every job of the workflow (workflow/rules/common.smk):
# the two xdist workers share two cores, and a threaded BLAS on both made the designs
# slower, not faster. Set before numpy is first imported (OpenBLAS reads it when loaded).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import copy  # noqa: E402
import shutil  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import pytest  # noqa: E402

from replicate.arm.model import nominal_parameters  # noqa: E402
from replicate.config import load_config  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT.parent / "shared" / "paper" / "siqueira-terra-2004.md"
"""The paper's extracted text, beside the repository (``../shared/paper``); tests that
need it skip, visibly, when it is absent (e.g. on a bare clone)."""

_CONFIG = load_config(ROOT)


SPREAD = ("tests/test_workflow.py", "tests/studies/robustness/test_robustness_workflow.py",
          "tests/studies/sensitivity/test_sensitivity_workflow.py")
"""Test files whose tests the two workers share out one by one: each test runs Snakemake in
its own copy of the workflow and shares nothing but the session's complete run."""


def pytest_collection_modifyitems(items):
    """The tests of one file run on one xdist worker (``--dist loadgroup`` in
    pyproject.toml), so that a module-scoped fixture (a batch of simulations, a grid of
    designs) is made once, not once on each worker; only the files of :data:`SPREAD` are
    shared out test by test. The README's commands run in one fixed workspace
    (tests/test_readme.py), so every test that uses it runs on the same worker. The tests of
    the complete run need no group: the run is kept on disk and made or updated under a lock
    (fixture ``clean_run``), so the two workers share it."""
    for item in items:
        if "readme_workspace" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.xdist_group("readme"))
            continue
        path = Path(str(item.fspath)).resolve()
        rel = path.relative_to(ROOT).as_posix() if path.is_relative_to(ROOT) else str(path)
        if rel not in SPREAD:
            item.add_marker(pytest.mark.xdist_group(rel))
    # The longest first (``--no-loadscope-reorder`` in pyproject.toml keeps this order):
    # xdist's default order, the groups with the most tests first, left the single Snakemake
    # tests of SPREAD, the longest of all, to the end, and one worker alone for the last
    # 40 s. The tests marked slow (and the groups holding one) go first, in file order.
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)


@pytest.fixture(scope="session", autouse=True)
def _session_tmp(tmp_path_factory):
    """The session's temporary folder, shared by its xdist workers (REPLICATE_SESSION_TMP:
    where tests/designs.py keeps its designs with REPLICATE_TEST_CACHE=session)."""
    base = tmp_path_factory.getbasetemp()
    os.environ["REPLICATE_SESSION_TMP"] = str(
        base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base)


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture()
def config() -> dict:
    """A fresh copy of config/config.yaml validated with the schema's defaults (tests may
    modify it)."""
    return copy.deepcopy(_CONFIG)


@pytest.fixture(scope="session")
def arm():
    """Table I (data/uarm2_parameters.csv)."""
    return nominal_parameters()


@pytest.fixture(scope="session")
def fresh_copy(tmp_path_factory) -> Path:
    """A copy of the workflow with no results (for dry runs only; run no job in it)."""
    from tests.workspace import copy_workflow

    return copy_workflow(ROOT, tmp_path_factory.mktemp("fresh") / "repo")


CLEAN_RUN = ROOT / ".cache" / "workflow-run"
"""Where the tests' complete run is kept between sessions (``repo/``), like the README
test's virtual environment."""


def _complete_run(repo: Path, fresh: bool):
    """Run ``snakemake --cores 2`` in ``repo``, from nothing when ``fresh`` (else bringing
    the kept run up to date); the process and the run time."""
    from tests.workspace import copy_workflow, run_snakemake, small_study, sync_workflow

    if fresh:
        shutil.rmtree(repo, ignore_errors=True)
        copy_workflow(ROOT, repo)
    sync_workflow(ROOT, repo, small_study)  # also the small study into a fresh copy
    t0 = time.perf_counter()
    proc = run_snakemake(repo, "--cores", "2")
    return proc, time.perf_counter() - t0


def _prune(repo: Path) -> None:
    """Delete result files that are no outputs of the complete run's DAG any more (a kept
    run whose workflow dropped or renamed an output), from a forced dry run's listing."""
    import re

    from tests.workspace import run_snakemake

    proc = run_snakemake(repo, "-n", "--forceall", "--cores", "2", timeout=300)
    assert proc.returncode == 0, proc.out[-3000:]
    outputs = {f.strip() for m in re.finditer(r"^    output: (.*)$", proc.out, re.M)
               for f in m.group(1).split(",")}
    for d in ("results", "figures"):
        for p in (repo / d).rglob("*"):
            rel = str(p.relative_to(repo))
            if p.is_file() and rel not in outputs and rel != "figures/README.md":
                p.unlink()


@pytest.fixture(scope="session")
def clean_run(tmp_path_factory) -> Path:
    """The complete run of ``snakemake --cores 2`` in a copy of the workflow and its
    package, on the small robustness study of :data:`tests.workspace.SMALL_STUDY` (shared
    by the workflow, report, README and regression tests; do not modify it).

    The run is kept in :data:`CLEAN_RUN` between sessions, and each session brings it up
    to date with a plain ``snakemake --cores 2`` after syncing the repository's workflow,
    configuration, data and package into it (:func:`tests.workspace.sync_workflow`:
    changed files are newer than their outputs): Snakemake reruns exactly the jobs whose
    code, parameters or inputs changed, which the rerun tests of tests/test_workflow.py
    check. When the sync changes no file of a completed kept run (the other worker brought
    it up to date, or nothing changed since the last session), that run is skipped: it
    would schedule nothing (test_noop_rerun_schedules_nothing checks a no-op rerun). The
    run starts from nothing when there is none kept (a fresh clone, CI), when
    ``REPLICATE_CLEAN_RUN=1``, or when bringing the kept one up to date fails (then a
    failure of the fresh run fails the tests). The session works on its own copy."""
    CLEAN_RUN.mkdir(parents=True, exist_ok=True)
    kept = CLEAN_RUN / "repo"
    with open(CLEAN_RUN / "lock", "w") as lock:
        import fcntl

        fcntl.flock(lock, fcntl.LOCK_EX)  # one session at a time brings it up to date
        from tests.workspace import small_study, sync_workflow

        marker = CLEAN_RUN / "complete"
        state = marker.read_text() if marker.is_file() else None
        fresh = os.environ.get("REPLICATE_CLEAN_RUN") == "1" or state is None
        marker.unlink(missing_ok=True)  # (a crash from here on leaves no marker: fresh)
        if not fresh and not sync_workflow(ROOT, kept, small_study):
            # brought up to date since the repository's files last changed (by the other
            # xdist worker, or an earlier session): the run would schedule nothing
            seconds = 0.0
            marker.write_text(state)
        else:
            proc, seconds = _complete_run(kept, fresh)
            if proc.returncode != 0 and not fresh:
                fresh = True
                proc, seconds = _complete_run(kept, fresh)
            assert proc.returncode == 0, proc.out[-5000:]
            _prune(kept)
            marker.write_text("fresh\n" if fresh else "updated\n")
        repo = tmp_path_factory.mktemp("clean_run") / "repo"
        shutil.copytree(kept, repo, symlinks=True)  # copy2 keeps the modification times
    (repo / "run_time_s").write_text(f"{seconds:.1f}\n")
    return repo


@pytest.fixture()
def done_copy(clean_run, tmp_path) -> Path:
    """A private copy of the complete run (results, logs and .snakemake metadata)."""
    dst = tmp_path / "repo"
    shutil.copytree(clean_run, dst, symlinks=True)  # copy2 keeps the modification times
    return dst
