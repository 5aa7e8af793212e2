"""Cross-kernel reproducibility check (issue 24): the same designs and runs under several
OpenBLAS kernels. A script, not a test; exit status 1 when a difference exceeds the stated
tolerances (docs/assumptions.md, A-REL-8).

Usage (from the repository root)::

    python benchmarks/reproducibility.py                      # default, Prescott, Haswell
    python benchmarks/reproducibility.py --kernels default Prescott Sandybridge
    python benchmarks/reproducibility.py --workdir /tmp/repro --keep
    python benchmarks/reproducibility.py --all-designs   # + variants, general-fault designs

For every kernel (``default`` leaves ``OPENBLAS_CORETYPE`` unset) a fresh copy of the
workflow (:func:`tests.workspace.copy_workflow`) makes the nine runs of Sections VI-VII with
``snakemake --cores 1 <the nine trajectories>`` in a subprocess with ``OPENBLAS_CORETYPE``
set, which designs every gains file they need with the workflow's own commands. Then, against
the first kernel:

* **gains**: every matrix of every gains file under ``results/gains``, largest relative
  difference ``max |a - b| / max |a|`` (tolerance :data:`GAINS_RTOL`);
* **runs**: the pinned numbers of ``tests/data/pinned_runs.csv``, computed as
  ``tests/paper/test_regression.py`` does (:func:`key_numbers`), relative difference
  (tolerance :data:`RUNS_RTOL`; the settling time within one control sample);
* **statuses**: the solver status of every solve recorded in the gains metadata (the
  quasi-LPV X-N steps, ``solver_status``); a status that differs is listed (the interior
  point method's ``optimal`` / ``optimal_inaccurate`` on a stalled solve is a rounding
  matter, A-QLPV-13; the stored design does not depend on it, A-QLPV-19), and fails the
  check only with ``--strict-status``.

Prints markdown tables of the largest differences. Takes about 3-6 minutes per kernel on
the 2-core reference machine.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from replicate.config import load_config  # noqa: E402
from replicate.core import io  # noqa: E402
from replicate.core.markdown import markdown_table  # noqa: E402
from replicate.core.reproducibility import GAINS_RTOL, RUNS_RTOL  # noqa: E402
from replicate.core.vocabulary import RUNS, trajectory_path  # noqa: E402
from replicate.paper.metrics import pinned_numbers as key_numbers  # noqa: E402
from tests.workspace import copy_workflow, workflow_env  # noqa: E402

KERNELS = ("default", "Prescott", "Haswell")


def _table(df: pd.DataFrame, spec: str) -> str:
    return markdown_table(list(df.columns), df.itertuples(index=False, name=None),
                          formats={c: spec for c in df.columns})


def extra_designs() -> list[str]:
    """The stored designs the nine runs do not use: the quasi-LPV zero-velocity variants,
    the general-fault quasi-LPV phases and the 56-mode Markov gains (issue 15)."""
    from replicate.arm.faults import NEW_FAULT_PHASES
    from replicate.core.vocabulary import (
        PHASES,
        QUASI_LPV_VARIANTS,
        gains_pattern,
        quasi_lpv_gains_path,
    )
    from replicate.studies.general_faults.names import GENERAL_MARKOV_GAINS

    return ([quasi_lpv_gains_path(p, QUASI_LPV_VARIANTS[1]) for p in PHASES]
            + [gains_pattern("quasi_lpv").format(phase=p) for p in NEW_FAULT_PHASES]
            + [GENERAL_MARKOV_GAINS])


def run_kernel(kernel: str, workdir: Path, all_designs: bool = False) -> Path:
    """The nine runs (and their designs; with ``all_designs`` also :func:`extra_designs`) in
    a fresh copy under ``kernel``; returns the copy."""
    repo = copy_workflow(ROOT, workdir / kernel / "repo")
    targets = [trajectory_path(e, c) for e, c in RUNS] + (extra_designs() if all_designs
                                                         else [])
    env = {k: v for k, v in workflow_env(repo).items() if k != "OPENBLAS_CORETYPE"}
    if kernel != "default":
        env["OPENBLAS_CORETYPE"] = kernel
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "snakemake", "--cores", "1", *targets],
                          cwd=repo, env=env, capture_output=True, text=True, timeout=3600,
                          stdin=subprocess.DEVNULL)
    proc.out = proc.stdout + proc.stderr
    if proc.returncode != 0:
        raise SystemExit(f"kernel {kernel}: snakemake failed\n{proc.out[-4000:]}")
    print(f"kernel {kernel}: {len(targets)} runs in {time.perf_counter() - t0:.0f} s",
          file=sys.stderr)
    return repo


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        return float("inf")
    scale = float(np.abs(a).max(initial=0.0))
    diff = float(np.abs(a - b).max(initial=0.0))
    return diff / scale if scale > 0 else diff


def _statuses(meta: dict) -> list:
    return list(meta.get("solver_status") or [meta.get("synthesis", {}).get("status")])


def compare_gains(ref: Path, other: Path) -> pd.DataFrame:
    """Largest relative difference per gains file (over its matrices) and its statuses."""
    rows = []
    for path in sorted((ref / "results" / "gains").rglob("*.parquet")):
        rel_path = path.relative_to(ref)
        ga, ma = io.read_gains(path)
        gb, mb = io.read_gains(other / rel_path)
        worst, name = 0.0, ""
        for key, value in ga.items():
            if np.issubdtype(np.asarray(value).dtype, np.number):
                r = _rel(value, gb[key])
                if r >= worst:
                    worst, name = r, key
        rows.append({"gains": str(rel_path), "matrix": name, "rel_diff": worst,
                     "status_ref": ",".join(map(str, _statuses(ma))),
                     "status_other": ",".join(map(str, _statuses(mb)))})
    return pd.DataFrame(rows)


def compare_runs(ref: Path, other: Path) -> pd.DataFrame:
    """The pinned numbers of every run under both kernels, relative differences."""
    cfg = load_config(ref)
    rows = []
    for e, c in RUNS:
        nums = []
        for repo in (ref, other):
            df, meta = io.read_trajectory(repo / trajectory_path(e, c))
            nums.append((key_numbers(df, cfg["experiments"][e]["qf_deg"]), meta["Ts"]))
        (a, Ts), (b, _) = nums
        for key in a:
            diff = abs(a[key] - b[key])
            rel = diff / max(abs(a[key]), 1e-300)
            ok = diff <= Ts + 1e-9 if key == "settling_time_s" else rel <= RUNS_RTOL
            rows.append({"run": f"{e}/{c}", "number": key, "ref": a[key], "other": b[key],
                         "rel_diff": rel, "ok": ok})
    return pd.DataFrame(rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--kernels", nargs="+", default=list(KERNELS))
    ap.add_argument("--workdir", type=Path)
    ap.add_argument("--keep", action="store_true", help="keep the copies")
    ap.add_argument("--all-designs", action="store_true",
                    help="also the zero-velocity variants, general-fault designs (~+3 min)")
    ap.add_argument("--strict-status", action="store_true",
                    help="fail when a solver status differs between kernels")
    args = ap.parse_args(argv)
    workdir = args.workdir or Path(tempfile.mkdtemp(prefix="repro-"))
    try:
        repos = {k: run_kernel(k, workdir, args.all_designs) for k in args.kernels}
        ref_k = args.kernels[0]
        failed = False
        for k in args.kernels[1:]:
            g = compare_gains(repos[ref_k], repos[k])
            r = compare_runs(repos[ref_k], repos[k])
            status_diff = g[g["status_ref"] != g["status_other"]]
            bad_g = g[g["rel_diff"] > GAINS_RTOL]
            bad_r = r[~r["ok"]]
            print(f"\n## {k} against {ref_k}\n")
            print(f"Gains (tolerance {GAINS_RTOL:g} relative), largest first:\n")
            print(_table(g.sort_values("rel_diff", ascending=False).head(12), ".3g"))
            print(f"\nRuns' pinned numbers (tolerance {RUNS_RTOL:g} relative; settling time "
                  "one sample), largest first:\n")
            print(_table(r.sort_values("rel_diff", ascending=False).head(12), ".6g"))
            print(f"\nSolver statuses that differ: {len(status_diff)}")
            if len(status_diff):
                print(_table(status_diff[["gains", "status_ref", "status_other"]], "s"))
            print(f"\n{k}: {len(bad_g)} gains files and {len(bad_r)} numbers beyond tolerance")
            failed |= bool(len(bad_g) or len(bad_r) or (args.strict_status and len(status_diff)))
        print("\nRESULT:", "FAIL" if failed else "PASS")
        return 1 if failed else 0
    finally:
        if not args.keep and args.workdir is None:
            shutil.rmtree(workdir, ignore_errors=True)


if __name__ == "__main__":
    raise SystemExit(main())
