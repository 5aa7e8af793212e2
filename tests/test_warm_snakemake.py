"""tests/warm_snakemake.py: a run forked from the warm process is the run a plain
``python -m snakemake`` makes (working directory, environment, the copy's package, exit
status, output), and a timeout ends the run and its jobs."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time

import pytest

from tests import warm_snakemake
from tests.workspace import run_snakemake

pytestmark = pytest.mark.skipif(not warm_snakemake.enabled(),
                                reason="REPLICATE_TEST_WARM_SNAKEMAKE=0: plain subprocesses")

SNAKEFILE = """
import replicate

print("package:", replicate.WHERE)


rule all:
    output:
        "out.txt",
    shell:
        "echo $MARKER $(pwd) > {output}"


rule slow:
    shell:
        "echo $$ > pid.txt; sleep 60"


rule fails:
    shell:
        "exit 3"
"""


@pytest.fixture()
def tiny(tmp_path):
    """A tiny workflow (a rule that writes, one that sleeps, one that fails) whose Snakefile
    imports a package ``replicate`` of its own."""
    (tmp_path / "Snakefile").write_text(SNAKEFILE)
    (tmp_path / "src" / "replicate").mkdir(parents=True)
    (tmp_path / "src" / "replicate" / "__init__.py").write_text(f"WHERE = {str(tmp_path)!r}\n")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.update(PYTHONPATH=str(tmp_path / "src"), MARKER="marker-7")
    return tmp_path, env


def _stable(text: str) -> str:
    """Output without what differs between any two runs (dates, times, run ids)."""
    text = re.sub(r"^\[\w{3} \w{3} +\d+ [\d:]+ \d{4}\]$", "[time]", text, flags=re.M)
    return re.sub(r"^  (Date|Workflow ID): .*$", r"  \1: -", text, flags=re.M)


def test_a_forked_run_is_the_plain_run(tiny):
    """Working directory, environment, the workflow's own package first on sys.path, the
    job's shell environment, exit status and output."""
    repo, env = tiny
    argv = ["--cores", "1", "-n"]
    warm = warm_snakemake.run(argv, repo, env, timeout=120)
    plain = subprocess.run([sys.executable, "-m", "snakemake", *argv], cwd=repo, env=env,
                           capture_output=True, text=True, timeout=120)
    assert warm.returncode == plain.returncode == 0
    assert f"package: {repo}" in warm.stdout
    assert _stable(warm.stdout) == _stable(plain.stdout)
    assert _stable(warm.stderr) == _stable(plain.stderr)
    proc = warm_snakemake.run(["--cores", "1"], repo, env, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (repo / "out.txt").read_text().split() == ["marker-7", str(repo)]


def test_a_failing_run_has_the_plain_exit_status(tiny):
    """Snakemake's exit statuses, as a plain run gives them: 1 for a failed job, 2 for a
    usage error (argparse's)."""
    repo, env = tiny
    proc = warm_snakemake.run(["--cores", "1", "fails"], repo, env, timeout=120)
    assert proc.returncode == 1 and "Error in rule fails" in proc.stdout + proc.stderr
    proc = warm_snakemake.run(["--no-such-option"], repo, env, timeout=120)
    assert proc.returncode == 2
    assert "unrecognized arguments: --no-such-option" in proc.stderr.splitlines()[-1]


def test_a_timeout_ends_the_run_and_its_jobs(tiny):
    repo, env = tiny
    t0 = time.monotonic()
    with pytest.raises(subprocess.TimeoutExpired):
        warm_snakemake.run(["--cores", "1", "slow"], repo, env, timeout=1.5)
    assert time.monotonic() - t0 < 30
    pid = int((repo / "pid.txt").read_text())
    for _ in range(100):  # the job's shell is killed with the run's process group
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.05)
    else:
        pytest.fail(f"the job (pid {pid}) still runs after the timeout")
    # the warm process serves the next run
    assert run_snakemake(repo, "--cores", "1", "-n").returncode == 0
