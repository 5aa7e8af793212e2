"""How far results may differ between machines (issue 24; docs/assumptions.md, A-REL-8).

Every stored design ends in a step with a unique solution (A-QLPV-19, A-MJ-13), so what
remains between machines (another CPU, another BLAS kernel, another order of floating-point
operations) is rounding propagated through solvers stopped at their tolerances. The stated
bounds are

* :data:`GAINS_RTOL` -- a stored gain, ``max |a - b| / max |a|`` over each matrix;
* :data:`RUNS_RTOL` -- the nine runs' pinned numbers (``tests/data/pinned_runs.csv``),
  relative; the settling time (a sample instant) within one control sample.

``tests/paper/test_regression.py`` and ``benchmarks/reproducibility.py`` use these.

>>> GAINS_RTOL < RUNS_RTOL
True
"""

from __future__ import annotations

__all__ = ["GAINS_RTOL", "RUNS_RTOL", "RUNS_ATOL"]

GAINS_RTOL = 1e-6
"""A stored gain may differ between machines by this much, relative to its largest entry."""
RUNS_RTOL = 1e-5
"""A pinned number of a run may differ between machines by this much, relative."""
RUNS_ATOL = 1e-7
"""Absolute floor beside :data:`RUNS_RTOL` (a number near zero in its unit: deg, N m)."""
