"""Shared fixtures: the repository root and the validated configuration."""

from __future__ import annotations

import copy
import shutil
import time
from pathlib import Path

import pytest

from replicate.arm.model import nominal_parameters
from replicate.config import load_config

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
