"""A disposable copy of the workflow and its package, for tests and benchmarks that run
Snakemake.

:func:`copy_workflow` copies the files a run needs (not results, logs, figures or
``.snakemake``), including the package's sources ``src/``, and :func:`workflow_env` gives
the environment in which the copy's ``src/`` is the package that Snakemake and every job
import (``PYTHONPATH``) and the parse-time cache is shared between copies
(``REPLICATE_PARSE_CACHE``). A test can then edit a module of the copy and watch which jobs
rerun, without touching the repository.

Examples
--------
>>> import tempfile, pathlib
>>> root = pathlib.Path(__file__).resolve().parents[1]
>>> with tempfile.TemporaryDirectory() as d:
...     repo = copy_workflow(root, pathlib.Path(d) / "repo")
...     sorted(p.name for p in repo.iterdir())[:3]
['README.md', 'Snakefile', 'config']
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
from pathlib import Path

__all__ = ["WORKFLOW_FILES", "copy_workflow", "sync_workflow", "small_study", "workflow_env",
           "run_snakemake", "parse_time_error"]

WORKFLOW_FILES = ("Snakefile", "workflow", "config", "data", "docs", "profiles", "src",
                  "README.md")
"""What a copy of the workflow contains."""


PARSE_CACHE = Path(tempfile.gettempdir()) / f"replicate-parse-cache-{os.getuid()}"
"""The parse-time cache the copies share (``REPLICATE_PARSE_CACHE``)."""


def copy_workflow(root: str | os.PathLike, dst: str | os.PathLike) -> Path:
    """Copy the workflow's files from ``root`` to ``dst``; return ``dst``."""
    root, dst = Path(root), Path(dst)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".snakemake", "*.egg-info")
    dst.mkdir(parents=True, exist_ok=True)
    for name in WORKFLOW_FILES:
        src = root / name
        if src.is_dir():
            shutil.copytree(src, dst / name, ignore=ignore)
        elif src.is_file():
            shutil.copy2(src, dst / name)
    (dst / "figures").mkdir(exist_ok=True)
    return dst


def sync_workflow(root: str | os.PathLike, dst: str | os.PathLike, transform=None) -> list[str]:
    """Bring the workflow's files of ``dst`` (an earlier :func:`copy_workflow`) to those of
    ``root``: a file whose bytes differ is rewritten (so it is newer than the outputs made
    from it, and Snakemake reruns what uses it), a file gone from ``root`` is deleted, an
    unchanged file keeps its modification time. ``transform(rel, data)`` gives the bytes a
    file has in the copy (e.g. :func:`small_study`). Returns the changed files."""
    root, dst = Path(root), Path(dst)
    transform = transform or (lambda rel, data: data)

    def files(base: Path) -> set[str]:
        out = set()
        for name in WORKFLOW_FILES:
            p = base / name
            if p.is_file():
                out.add(name)
            elif p.is_dir():
                out |= {str(f.relative_to(base)) for f in p.rglob("*") if f.is_file()
                        and not {"__pycache__", ".snakemake"} & set(f.parts)
                        and f.suffix != ".pyc" and ".egg-info" not in str(f)}
        return out

    want, have = files(root), files(dst)
    changed = sorted(rel for rel in have - want)
    for rel in changed:
        (dst / rel).unlink()
    for rel in sorted(want):
        data = transform(rel, (root / rel).read_bytes())
        target = dst / rel
        if not target.is_file() or target.read_bytes() != data:
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
            shutil.copymode(root / rel, target)
            changed.append(rel)
    return changed


SMALL_STUDY = {"plants": 4, "band_plants": 4, "item_plants": 2}
"""The robustness study of the tests' complete run (``robustness.study``): 4 plants instead
of the default run's 64 (what the tests check of the study does not depend on the count)."""


def small_study(rel: str, data: bytes) -> bytes:
    """``config/config.yaml`` with :data:`SMALL_STUDY` (a :func:`sync_workflow` transform;
    other files unchanged)."""
    import re

    if rel != "config/config.yaml":
        return data
    text = data.decode("utf-8")
    for key, value in SMALL_STUDY.items():
        text, n = re.subn(rf"^(    {key}:) +\d+", rf"\g<1> {value}", text, count=1, flags=re.M)
        if n != 1:
            raise ValueError(f"config/config.yaml: no line 'robustness.study.{key}: <n>'")
    return text.encode("utf-8")


def workflow_env(repo: str | os.PathLike) -> dict:
    """Environment for running Snakemake in ``repo``: its own package sources first on
    ``PYTHONPATH``, this interpreter first on ``PATH``, no profile from the caller."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(Path(repo) / "src"),
                                         *filter(None, [env.get("PYTHONPATH")])])
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    env.pop("SNAKEMAKE_PROFILE", None)
    # the jobs of one copy share its compiled modules (src/**/__pycache__) instead of each
    # compiling the package again (a shell may set PYTHONDONTWRITEBYTECODE)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    # one parse-time cache for every copy (workflow/rules/common.smk: its entries are keyed
    # by the contents of the package, the configuration and the data, not by location), so
    # that each new copy's first parse does not redo the static import analysis
    env.setdefault("REPLICATE_PARSE_CACHE", str(PARSE_CACHE))
    return env


def run_snakemake(repo: str | os.PathLike, *args, timeout: float = 900):
    """``python -m snakemake ARGS`` in ``repo`` (its own package); ``.out`` holds stdout
    and stderr merged. Forked from a process that has imported Snakemake
    (:mod:`tests.warm_snakemake`: 1.2 s less per run, the same run), unless
    ``REPLICATE_TEST_WARM_SNAKEMAKE=0``."""
    from tests import warm_snakemake

    proc = warm_snakemake.run(list(map(str, args)), repo, workflow_env(repo), timeout)
    proc.out = proc.stdout + proc.stderr
    return proc


def parse_time_error(root: str | os.PathLike, overrides: dict) -> str:
    """The message with which the workflow's parse stops on the configuration
    ``config/config.yaml`` of ``root`` with ``overrides`` merged in, as ``--configfile``
    merges them, or ``""`` if it passes: the same two checks the parse runs, in the same
    order, computed in this process (``Snakefile``: Snakemake's ``validate`` against the
    schema, applying its defaults; ``workflow/rules/common.smk``: ``check_config``). A
    Snakemake start costs about 1.5 s; the tests give most bad configurations to this, and a
    few of each kind to Snakemake itself, to show that the parse runs these checks and stops
    before any job (issue 24, the suite's budget)."""
    from snakemake.exceptions import WorkflowError

    from replicate.config import ConfigError, check_config, load_config

    try:
        check_config(load_config(root, overrides), root)
    except (WorkflowError, ConfigError) as exc:
        return str(exc)
    return ""
