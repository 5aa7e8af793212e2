"""The design parameters of a quasi-LPV phase (Section IV; VI-A, VI-B), checked.

:func:`parse_params` turns the ``quasi_lpv.<phase>`` config slice (plus ``solver`` and the
project ``seed``, which the rule adds) into a :class:`DesignSpec` in SI units, with an error
naming the key, the value and the rule for bad input. Used by
:mod:`replicate.controllers.quasi_lpv`.

Examples
--------
>>> from replicate.config import load_config
>>> cfg = load_config()
>>> spec = parse_params("APA_l", {**cfg["quasi_lpv"]["APA_l"], "solver": "SCHUR_IPM",
...                               "seed": cfg["seed"]})
>>> spec.sched, spec.dropped, round(spec.x_min, 3)
((('q', 2), ('dq', 2)), ('cos_rho1',), 0.05)
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from replicate.arm.fault_partition import GENERAL_PARTITIONS as PARTITIONS  # + issue 15 phases
from replicate.theory import lmi
from replicate.theory.lmi_program import SOLVERS

__all__ = ["DesignSpec", "parse_params", "KEYS", "OPTIONAL_KEYS", "DEG", "OPTIONS_OF",
           "UNITS", "z_weights"]

DEG = math.pi / 180.0
_SCHED_RE = re.compile(r"^(d?)q([1-9])_err$")
KEYS = (
    "scheduling", "box_deg", "rate_deg_s", "basis", "n_basis", "L", "xn_iterations",
    "velocity", "design_q_deg", "k_max", "infimum_k_max", "backoff", "lmi_margin",
    "xn_rtol", "certificate", "Ts_s", "solver_options", "solver", "seed",
)
"""Keys of a design's parameters: the ``quasi_lpv.<phase>`` config slice (defaults in
``config/schema.yaml``) plus ``solver`` and the project ``seed``, which the rule adds."""
OPTIONAL_KEYS = ("performance",)
"""Keys a design's parameters may hold beyond :data:`KEYS`: ``performance``, the units and
weights of the error in ``z1 = C1 x`` (a quasi-LPV reading's, A-QLPV-17); absent, the
literal ``C1 = I`` on the error in rad and rad/s."""
UNITS = {"rad": 1.0, "deg": 180.0 / math.pi}
"""Scale of an error in ``z1`` per unit: the code's rad (rad/s), or degrees (deg/s)."""
OPTIONS_OF = {"CLARABEL_DIRECT": "CLARABEL"}
"""Solver routes that take another route's ``solver_options`` (the same solver)."""


@dataclass(frozen=True)
class DesignSpec:
    """Validated design parameters of one phase (SI units inside).

    Built by :func:`parse_params` from the ``quasi_lpv.<phase>`` config slice.
    """

    phase: str
    scheduling: tuple[str, ...]
    sched: tuple[tuple[str, int], ...]  # ("q"|"dq", 0-based joint)
    box: np.ndarray  # (m, 2) rad or rad/s
    rate: np.ndarray  # (m,) symmetric bound on |rho_dot|
    basis: tuple[str, ...]
    n_basis: tuple[str, ...]
    dropped: tuple[str, ...]
    n_dropped: tuple[str, ...]
    L: int
    xn_iterations: int
    velocity_mode: str
    velocity_bound: np.ndarray  # (3,) rad/s
    design_q: np.ndarray  # (3,) rad
    k_max: float | None
    infimum_k_max: float
    backoff: float
    lmi_margin: float
    xn_rtol: float
    refine: int
    random_points: int
    Ts: float
    solver: str
    solver_options: dict
    seed: int
    raw: dict = field(default_factory=dict)
    z_weights: tuple[float, float] = (1.0, 1.0)  # (v, w): z1 = [v dq~; w q~] (A-QLPV-17)

    @property
    def m(self) -> int:
        return len(self.scheduling)

    @property
    def x_min(self) -> float:
        """Lower bound of X(rho): ``1 / k_max`` (or ``1 / infimum_k_max`` without a bound)."""
        return 1.0 / (self.k_max if self.k_max is not None else self.infimum_k_max)


def _num(key, value, *, positive=False, nonneg=False, integer=False, lo=None):
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"quasi_lpv.{key} = {value!r}: must be a number")
    if integer and int(value) != value:
        raise ValueError(f"quasi_lpv.{key} = {value!r}: must be an integer")
    if not math.isfinite(value):
        raise ValueError(f"quasi_lpv.{key} = {value!r}: must be finite")
    if positive and not value > 0:
        raise ValueError(f"quasi_lpv.{key} = {value!r}: must be > 0")
    if nonneg and value < 0:
        raise ValueError(f"quasi_lpv.{key} = {value!r}: must be >= 0")
    if lo is not None and value < lo:
        raise ValueError(f"quasi_lpv.{key} = {value!r}: must be >= {lo}")
    return int(value) if integer else float(value)


def _scheduling(phase: str, names) -> tuple[tuple[str, int], ...]:
    """``("q" | "dq", 0-based joint)`` of each scheduling parameter ``q<j>_err``."""
    part = PARTITIONS[phase]
    if not names:
        raise ValueError(f"quasi_lpv.{phase}.scheduling = []: at least one parameter")
    if len(set(names)) != len(names):
        raise ValueError(f"quasi_lpv.{phase}.scheduling = {list(names)}: a parameter repeats")
    sched = []
    for name in names:
        mt = _SCHED_RE.match(str(name))
        if mt is None or not 1 <= int(mt.group(2)) <= 3:
            raise ValueError(f"quasi_lpv.{phase}.scheduling entry {name!r}: expected "
                             "q<j>_err or dq<j>_err with j in 1..3")
        joint = int(mt.group(2)) - 1
        if joint not in part.controlled:
            raise ValueError(
                f"quasi_lpv.{phase}.scheduling entry {name!r}: joint {joint + 1} is not a "
                f"controlled joint of {part.label}; rho must be part of the state x_c (6)")
        sched.append(("dq" if mt.group(1) else "q", joint))
    return tuple(sched)


def _box_and_rate(phase: str, params: dict, sched) -> tuple[np.ndarray, np.ndarray]:
    m = len(sched)
    box = np.asarray(params["box_deg"], dtype=float)
    if box.shape != (m, 2):
        raise ValueError(f"quasi_lpv.{phase}.box_deg = {params['box_deg']!r}: needs {m} "
                         "[lower, upper] pairs (one per scheduling parameter)")
    if not np.all(np.isfinite(box)) or not np.all(box[:, 0] < box[:, 1]):
        raise ValueError(f"quasi_lpv.{phase}.box_deg = {box.tolist()}: lower < upper, finite")
    for (kind, _), (lo, hi), name in zip(sched, box, params["scheduling"], strict=True):
        if kind == "q" and (lo <= -180 or hi >= 180):
            raise ValueError(f"quasi_lpv.{phase}.box_deg for {name} = {[lo, hi]}: a position "
                             "error box must lie inside (-180, 180) deg")
    rate = np.asarray(params["rate_deg_s"], dtype=float)
    if rate.shape != (m,) or not np.all(np.isfinite(rate)) or not np.all(rate > 0):
        raise ValueError(f"quasi_lpv.{phase}.rate_deg_s = {params['rate_deg_s']!r}: needs {m} "
                         "positive bounds on |rho_dot|")
    return box * DEG, rate * DEG


def _velocity(phase: str, vel: dict) -> tuple[str, np.ndarray]:
    if vel["mode"] not in ("zero", "vertices"):
        raise ValueError(f"quasi_lpv.{phase}.velocity.mode = {vel['mode']!r}: 'zero' or "
                         "'vertices'")
    vb = np.asarray(vel["bound_deg_s"], dtype=float)
    if vb.shape != (3,) or not np.all(np.isfinite(vb)) or np.any(vb < 0):
        raise ValueError(f"quasi_lpv.{phase}.velocity.bound_deg_s = {vb.tolist()}: three "
                         "values >= 0")
    return vel["mode"], vb * DEG


def z_weights(phase: str, perf) -> tuple[float, float]:
    """``(v, w)`` of ``z1 = [v dq~_c; w q~_c]`` from a ``performance`` mapping
    (``velocity_unit``, ``position_unit``: rad or deg; ``velocity_weight``,
    ``position_weight``: positive numbers), eq. (11)'s ``C1 = diag(v I, w I)``.

    >>> [round(x, 4) for x in z_weights("AAA", {"position_unit": "deg"})]
    [1.0, 57.2958]
    """
    keys = ("velocity_unit", "position_unit", "velocity_weight", "position_weight")
    if not isinstance(perf, dict) or set(perf) - set(keys):
        raise ValueError(f"quasi_lpv.{phase}.performance = {perf!r}: a mapping with keys "
                         f"{list(keys)} only")
    out = []
    for what in ("velocity", "position"):
        unit = perf.get(f"{what}_unit", "rad")
        if unit not in UNITS:
            raise ValueError(f"quasi_lpv.{phase}.performance.{what}_unit = {unit!r}: one of "
                             f"{list(UNITS)}")
        weight = _num(f"{phase}.performance.{what}_weight", perf.get(f"{what}_weight", 1.0),
                      positive=True)
        out.append(UNITS[unit] * weight)
    return out[0], out[1]


def parse_params(phase: str, params: dict) -> DesignSpec:
    """Check the parameters of one design (:data:`KEYS`) semantically; SI units inside.

    Raises
    ------
    ValueError
        Naming the key, the value and the rule it breaks (a missing key too: the
        validated configuration holds every key, with the defaults of the schema).
    """
    if phase not in PARTITIONS:
        raise ValueError(f"phase = {phase!r}: expected one of {', '.join(PARTITIONS)}")
    if not isinstance(params, dict):
        raise ValueError(f"quasi_lpv.{phase} = {params!r}: must be a mapping")
    unknown = sorted(set(params) - set(KEYS) - set(OPTIONAL_KEYS))
    missing = [k for k in KEYS if k not in params]
    if unknown or missing:
        raise ValueError(f"quasi_lpv.{phase}: unknown keys {unknown}, missing keys {missing}; "
                         f"expected {list(KEYS)} (defaults: config/schema.yaml)")
    sched = _scheduling(phase, list(params["scheduling"]))
    box, rate = _box_and_rate(phase, params, sched)
    basis_b, dropped = lmi.Basis.from_names(list(params["basis"]), len(sched))
    nbasis_b, dropped_n = lmi.Basis.from_names(list(params["n_basis"]), len(sched))
    mode, vbound = _velocity(phase, params["velocity"])
    dq_deg = np.asarray(params["design_q_deg"], dtype=float)
    if dq_deg.shape != (3,) or not np.all(np.isfinite(dq_deg)):
        raise ValueError(f"quasi_lpv.{phase}.design_q_deg = {dq_deg.tolist()}: three numbers")
    k_max = params["k_max"]
    if k_max is not None:
        k_max = _num(f"{phase}.k_max", k_max, positive=True)
    k_inf = _num(f"{phase}.infimum_k_max", params["infimum_k_max"], positive=True)
    if k_max is not None and k_inf < k_max:
        raise ValueError(f"quasi_lpv.{phase}.infimum_k_max = {k_inf}: must be >= k_max = "
                         f"{k_max} (it approximates the unbounded-gain infimum)")
    solver = params["solver"]
    if solver not in SOLVERS:
        raise ValueError(f"quasi_lpv.solver = {solver!r}: expected one of {', '.join(SOLVERS)}")
    cert = params["certificate"]
    return DesignSpec(
        phase=phase, scheduling=tuple(params["scheduling"]), sched=sched, box=box, rate=rate,
        basis=basis_b.names, n_basis=nbasis_b.names, dropped=tuple(dropped),
        n_dropped=tuple(dropped_n),
        L=_num(f"{phase}.L", params["L"], integer=True, lo=2),
        xn_iterations=_num(f"{phase}.xn_iterations", params["xn_iterations"], integer=True,
                           lo=0),
        velocity_mode=mode, velocity_bound=vbound, design_q=dq_deg * DEG, k_max=k_max,
        infimum_k_max=k_inf,
        backoff=_num(f"{phase}.backoff", params["backoff"], nonneg=True),
        lmi_margin=_num(f"{phase}.lmi_margin", params["lmi_margin"], nonneg=True),
        xn_rtol=_num(f"{phase}.xn_rtol", params["xn_rtol"], nonneg=True),
        refine=_num(f"{phase}.certificate.refine", cert["refine"], integer=True, lo=1),
        random_points=_num(f"{phase}.certificate.random_points", cert["random_points"],
                           integer=True, lo=0),
        Ts=_num(f"{phase}.Ts_s", params["Ts_s"], positive=True), solver=solver,
        solver_options=dict(params["solver_options"][OPTIONS_OF.get(solver, solver)]),
        seed=_num("seed", params["seed"], integer=True, lo=0), raw=dict(params),
        z_weights=z_weights(phase, params.get("performance", {})),
    )
