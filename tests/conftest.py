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


def pytest_collection_modifyitems(items):
    """The README's commands run in one fixed workspace (tests/test_readme.py), so every
    test that uses it runs on the same xdist worker (``--dist loadgroup`` in
    pyproject.toml). The tests of the complete run need no group: the run is kept on disk
    and made or updated under a lock (fixture ``clean_run``), so the two workers share it."""
    for item in items:
        if "readme_workspace" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.xdist_group("readme"))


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
    check. The run starts from nothing when there is none kept (a fresh clone, CI), when
    ``REPLICATE_CLEAN_RUN=1``, or when bringing the kept one up to date fails (then a
    failure of the fresh run fails the tests). The session works on its own copy."""
    CLEAN_RUN.mkdir(parents=True, exist_ok=True)
    kept = CLEAN_RUN / "repo"
    with open(CLEAN_RUN / "lock", "w") as lock:
        import fcntl

        fcntl.flock(lock, fcntl.LOCK_EX)  # one session at a time brings it up to date
        fresh = (os.environ.get("REPLICATE_CLEAN_RUN") == "1"
                 or not (CLEAN_RUN / "complete").is_file())
        (CLEAN_RUN / "complete").unlink(missing_ok=True)
        proc, seconds = _complete_run(kept, fresh)
        if proc.returncode != 0 and not fresh:
            fresh = True
            proc, seconds = _complete_run(kept, fresh)
        assert proc.returncode == 0, proc.out[-5000:]
        _prune(kept)
        (CLEAN_RUN / "complete").write_text("fresh\n" if fresh else "updated\n")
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
