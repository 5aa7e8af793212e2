"""What every synthesis returns and how it fails.

Every synthesis -- game theory (Section V), quasi-LPV (Section IV), Markov-jump (Section
VII) -- returns one shape, a :class:`SynthesisResult`: the tidy gains entries, the
certified ``gamma``, a :class:`SolverInfo` and the metadata stored beside the gains. The
status convention is the same for all: a returned result has ``info.status ==
"optimal"``; solver trouble -- infeasible, unbounded, inaccurate, not converged, or a
violated design condition -- raises :class:`SynthesisError`, whose message states the
status, gamma and the settings, and no gain file is written.

In the gains file's metadata the result appears under ``synthesis`` (the
:class:`SolverInfo`), ``controller``, ``phase`` and ``gamma``, for every method.

Examples
--------
>>> info = SolverInfo(solver="closed-form", status="optimal", iterations=0, solve_time_s=0.0)
>>> res = SynthesisResult("game_theory", "AAA", 1.9, {"gamma": 1.9}, info, {})
>>> sorted(res.file_metadata())
['controller', 'gamma', 'phase', 'synthesis']
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from replicate.core.errors import SynthesisError

__all__ = ["SolverInfo", "SynthesisResult", "STATUS_OK"]

STATUS_OK = "optimal"
"""The status of every returned synthesis result."""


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


@dataclass
class SynthesisResult:
    """The one result shape of the three syntheses.

    Attributes
    ----------
    controller : str
        Controller name (:data:`replicate.core.vocabulary.CONTROLLERS`).
    phase : str
        The phase designed (``AAA``, ``APA_u``, ``APA_l``) or ``all`` (Markov-jump).
    gamma : float
        The attenuation level the design certifies.
    gains : dict
        Tidy-gains entries (:func:`replicate.core.io.write_gains`).
    info : SolverInfo
        Solver, status (``optimal``), iterations and times of the whole synthesis.
    metadata : dict
        Method-specific metadata stored with the gains.
    design : object
        The method's own design object (internals for checks and tests; not stored).
    """

    controller: str
    phase: str
    gamma: float
    gains: dict
    info: SolverInfo
    metadata: dict
    design: object = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.info.status != STATUS_OK:
            raise SynthesisError(f"{self.controller} {self.phase}: status "
                                 f"{self.info.status!r}; only {STATUS_OK!r} results exist")

    def file_metadata(self) -> dict:
        """The metadata written to the gains file: the method's plus the common keys."""
        return {**self.metadata, "controller": self.controller, "phase": self.phase,
                "gamma": float(self.gamma), "synthesis": self.info.as_dict()}

