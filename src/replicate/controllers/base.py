"""What every synthesis returns and how it fails.

A synthesis returns a result object (one dataclass per method) that carries the gains,
``gamma`` and a :class:`SolverInfo`. Solver trouble -- infeasible, unbounded, inaccurate,
not converged, or a violated design condition -- raises :class:`SynthesisError` whose
message states the status, gamma and the settings; no gain file is then written.

Examples
--------
>>> info = SolverInfo(solver="closed-form", status="optimal", iterations=0, solve_time_s=0.0)
>>> info.as_dict()["status"]
'optimal'
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

__all__ = ["SolverInfo", "SynthesisError"]


@dataclass
class SolverInfo:
    """Outcome of a synthesis: solver name, status, iterations and times in s."""

    solver: str
    status: str
    iterations: int
    solve_time_s: float
    setup_time_s: float = 0.0
    extra: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        """Plain-dict form, stored in the parquet metadata."""
        return asdict(self)


class SynthesisError(RuntimeError):
    """A synthesis could not produce a trustworthy gain (status, gamma, settings)."""
