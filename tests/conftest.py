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
    """Every test that uses the shared complete run runs on the same xdist worker, so the
    run is made once (``--dist loadgroup`` in pyproject.toml)."""
    for item in items:
        if "clean_run" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.xdist_group("workflow"))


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


@pytest.fixture(scope="session")
def clean_run(tmp_path_factory) -> Path:
    """One complete clean run of ``snakemake --cores 2`` in a copy of the workflow and its
    package (shared by the workflow, report, README and regression tests; do not modify
    it)."""
    from tests.workspace import copy_workflow, run_snakemake

    repo = copy_workflow(ROOT, tmp_path_factory.mktemp("clean_run") / "repo")
    t0 = time.perf_counter()
    proc = run_snakemake(repo, "--cores", "2")
    assert proc.returncode == 0, proc.out[-5000:]
    (repo / "run_time_s").write_text(f"{time.perf_counter() - t0:.1f}\n")
    return repo


@pytest.fixture()
def done_copy(clean_run, tmp_path) -> Path:
    """A private copy of the complete run (results, logs and .snakemake metadata)."""
    dst = tmp_path / "repo"
    shutil.copytree(clean_run, dst, symlinks=True)  # copy2 keeps the modification times
    return dst
