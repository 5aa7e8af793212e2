"""A disposable copy of the workflow, for tests and benchmarks that run Snakemake.

:func:`copy_workflow` copies the files a run needs (not results, logs, figures or
``.snakemake``) and :func:`workflow_env` gives the environment that makes the copy's
``data/`` the one the package reads.

Examples
--------
>>> import tempfile, pathlib
>>> root = pathlib.Path(__file__).resolve().parents[2]
>>> with tempfile.TemporaryDirectory() as d:
...     repo = copy_workflow(root, pathlib.Path(d) / "repo")
...     sorted(p.name for p in repo.iterdir())[:3]
['README.md', 'Snakefile', 'config']
"""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

__all__ = ["WORKFLOW_FILES", "copy_workflow", "workflow_env"]

WORKFLOW_FILES = ("Snakefile", "workflow", "config", "data", "docs", "profiles", "README.md")
"""What a copy of the workflow contains."""


def copy_workflow(root: str | os.PathLike, dst: str | os.PathLike) -> Path:
    """Copy the workflow's files from ``root`` to ``dst``; return ``dst``."""
    root, dst = Path(root), Path(dst)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".snakemake")
    dst.mkdir(parents=True, exist_ok=True)
    for name in WORKFLOW_FILES:
        src = root / name
        if src.is_dir():
            shutil.copytree(src, dst / name, ignore=ignore)
        elif src.is_file():
            shutil.copy2(src, dst / name)
    (dst / "figures").mkdir(exist_ok=True)
    return dst


def workflow_env(repo: str | os.PathLike) -> dict:
    """Environment for running Snakemake in ``repo``: its data, this interpreter first on
    ``PATH``, and no profile from the caller's environment."""
    env = dict(os.environ)
    env["REPLICATE_DATA"] = str(Path(repo) / "data")
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    env.pop("SNAKEMAKE_PROFILE", None)
    return env
