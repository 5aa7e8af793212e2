"""Rigid-body model of the UArm II planar three-link arm (Table I and the Appendix).

The arm moves in a horizontal plane, so gravity is absent (``G(q) = 0``, see
``docs/assumptions.md`` entry A-MODEL-2). The dynamics are eq. (1),

    tau = M(q) ddq + C(q, dq) dq + F(dq) + G(q),

with viscous friction ``F(dq) = diag(F_i) dq`` (Table I) and ``M``, ``C`` from the
Appendix *as corrected by a Lagrangian derivation* (``data/errata.csv``):

* ``M12`` carries ``m2 (lc2^2 + l1 lc2 cos q2)`` -- the Appendix prints a factor 2.
* ``C13`` reads ``q3`` where the text prints ``theta_3``.
* ``C31`` multiplies ``m3 l2 lc3 sin q3`` by ``dq2``; the extracted text prints ``dq3``.

``C`` is the Christoffel-symbol matrix, so ``dM/dt - 2 C`` is skew-symmetric.

Examples
--------
>>> import numpy as np
>>> from replicate.arm import model
>>> M = model.inertia(np.zeros(3))
>>> M.shape, bool(np.allclose(M, M.T))
((3, 3), True)
>>> round(float(M[2, 2]), 6)   # I3 + m3 lc3^2
0.013706
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass, replace
from functools import cached_property, lru_cache
from pathlib import Path

import numpy as np

from replicate.arm import kernel

__all__ = [
    "ArmParameters",
    "nominal_parameters",
    "load_parameters",
    "data_dir",
    "inertia",
    "inertia_derivative",
    "coriolis",
    "friction",
    "gravity",
    "forward_dynamics",
    "inverse_dynamics",
    "kinetic_energy",
    "printed_inertia",
    "perturbed_parameters",
]

N_JOINTS = 3


@dataclass(frozen=True)
class ArmParameters:
    """Kinematic and dynamic parameters of the three links (SI units).

    Attributes
    ----------
    m : tuple of float
        Link masses m_i in kg.
    I : tuple of float
        Link inertias about the centre of mass I_i in kg m^2.
    L : tuple of float
        Link lengths L_i in m.
    lc : tuple of float
        Distance from joint i to the centre of mass of link i, in m.
    F : tuple of float
        Viscous friction coefficients F_i in N m s/rad (Table I prints kg m^2/s).
    """

    m: tuple[float, float, float]
    I: tuple[float, float, float]
    L: tuple[float, float, float]
    lc: tuple[float, float, float]
    F: tuple[float, float, float]

    @cached_property
    def row(self) -> tuple[float, ...]:
        """The parameters as a :data:`replicate.arm.kernel.PARAMETER_ROW` (m, I, L1, L2, lc,
        F), the form the dynamics kernel reads."""
        return (*self.m, *self.I, self.L[0], self.L[1], *self.lc, *self.F)

    def __post_init__(self) -> None:
        for key in ("m", "I", "L", "lc", "F"):
            values = getattr(self, key)
            if len(values) != N_JOINTS:
                raise ValueError(
                    f"parameter {key!r} = {values!r}: needs exactly {N_JOINTS} values"
                )
            for i, v in enumerate(values):
                if not math.isfinite(v):
                    raise ValueError(f"parameter {key}[{i + 1}] = {v!r}: must be finite")
                if key in ("m", "I", "L") and v <= 0:
                    raise ValueError(f"parameter {key}[{i + 1}] = {v!r}: must be > 0")
                if key in ("lc", "F") and v < 0:
                    raise ValueError(f"parameter {key}[{i + 1}] = {v!r}: must be >= 0")


def data_dir() -> Path:
    """The repository's ``data/`` folder, found above the installed package.

    The commands of the workflow never use it: every data file reaches them as an explicit
    argument. It serves the defaults of interactive use, doctests and tests.
    """
    here = Path(__file__).resolve()
    for parent in here.parents:
        candidate = parent / "data" / "uarm2_parameters.csv"
        if candidate.is_file():
            return candidate.parent
    raise FileNotFoundError(
        "data/uarm2_parameters.csv not found above the installed package; install the "
        "project in editable mode (pip install -e .) or pass the files explicitly"
    )


_COLUMNS = {"m": "m_kg", "I": "I_kgm2", "L": "L_m", "lc": "lc_m", "F": "F_kgm2_per_s"}


def load_parameters(path: str | os.PathLike | None = None) -> ArmParameters:
    """Read Table I from a CSV file (default ``data/uarm2_parameters.csv``).

    Raises
    ------
    ValueError
        If a column or a link is missing, or a value is not a number or is illegal
        (e.g. a negative mass).
    """
    path = Path(path) if path is not None else data_dir() / "uarm2_parameters.csv"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: Table I parameter file not found")
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    if len(rows) != N_JOINTS:
        raise ValueError(f"{path}: expected {N_JOINTS} link rows, found {len(rows)}")
    values: dict[str, list[float]] = {k: [] for k in _COLUMNS}
    for r, row in enumerate(sorted(rows, key=lambda x: int(x.get("link", 0) or 0)), start=1):
        if int(row.get("link", -1)) != r:
            raise ValueError(f"{path}: link numbers must be 1, 2, 3; got {row.get('link')!r}")
        for key, col in _COLUMNS.items():
            if col not in row or row[col] in (None, ""):
                raise ValueError(f"{path}: column {col!r} missing for link {r}")
            try:
                values[key].append(float(row[col]))
            except ValueError as exc:
                raise ValueError(
                    f"{path}: {col} of link {r} = {row[col]!r} is not a number"
                ) from exc
    return ArmParameters(**{k: tuple(v) for k, v in values.items()})


@lru_cache(maxsize=1)
def nominal_parameters() -> ArmParameters:
    """Table I as shipped in ``data/uarm2_parameters.csv`` (cached).

    The default of the model functions for interactive use and tests. The workflow's
    commands read the file named by the config key ``model.parameters`` instead and pass
    it explicitly (``--arm``), so a run never depends on this default.
    """
    return load_parameters(data_dir() / "uarm2_parameters.csv")


def perturbed_parameters(
    base: ArmParameters,
    *,
    mass_scale: float = 1.0,
    inertia_scale: float = 1.0,
    friction_scale: float = 1.0,
    payload_kg: float = 0.0,
) -> ArmParameters:
    """Parametric perturbation of the arm, used as the "true plant" in simulations.

    Masses, inertias and friction coefficients are multiplied by the scales; a point
    payload of ``payload_kg`` at the tip of link 3 then moves link 3's centre of mass
    and adds ``payload * (L3 - lc3')^2`` (parallel axis) to its inertia.

    >>> p = nominal_parameters()
    >>> q = perturbed_parameters(p, payload_kg=0.1)
    >>> round(q.m[2] - p.m[2], 3)
    0.1
    """
    for name, s in (("mass_scale", mass_scale), ("inertia_scale", inertia_scale),
                    ("friction_scale", friction_scale)):
        if not (math.isfinite(s) and s > 0):
            raise ValueError(f"plant.{name} = {s!r}: must be a finite number > 0")
    if not (math.isfinite(payload_kg) and payload_kg >= 0):
        raise ValueError(f"plant.payload_kg = {payload_kg!r}: must be >= 0")
    m = [v * mass_scale for v in base.m]
    inert = [v * inertia_scale for v in base.I]
    lc = list(base.lc)
    if payload_kg > 0:
        m3, lc3, l3 = m[2], lc[2], base.L[2]
        new_m3 = m3 + payload_kg
        new_lc3 = (m3 * lc3 + payload_kg * l3) / new_m3
        inert[2] = inert[2] + m3 * (new_lc3 - lc3) ** 2 + payload_kg * (l3 - new_lc3) ** 2
        m[2], lc[2] = new_m3, new_lc3
    return replace(
        base,
        m=tuple(m),
        I=tuple(inert),
        lc=tuple(lc),
        F=tuple(v * friction_scale for v in base.F),
    )


def _p(params: ArmParameters | None) -> ArmParameters:
    return nominal_parameters() if params is None else params


def inertia(q, params: ArmParameters | None = None) -> np.ndarray:
    """Inertia matrix M(q) of the Appendix, with the M12 misprint corrected.

    Parameters
    ----------
    q : array_like, shape (3,)
        Joint positions in rad.
    params : ArmParameters, optional
        Defaults to the nominal Table I parameters.

    Returns
    -------
    ndarray, shape (3, 3)
        Symmetric positive definite inertia matrix in kg m^2.
    """
    m11, m12, m13, m22, m23, m33 = kernel.inertia_entries(
        math.cos(q[1]), math.cos(q[2]), math.cos(q[1] + q[2]), _p(params).row)
    return np.array([[m11, m12, m13], [m12, m22, m23], [m13, m23, m33]])


def printed_inertia(q, params: ArmParameters | None = None) -> np.ndarray:
    """M(q) exactly as the Appendix prints it (with ``2 l1 lc2 cos q2`` in M12).

    Kept only to document the erratum; :func:`inertia` is the one to use. The printed
    matrix is not symmetric-consistent with the Lagrangian: ``dM/dt - 2C`` is then not
    skew-symmetric.
    """
    p = _p(params)
    M = inertia(q, p)
    extra = p.m[1] * p.L[0] * p.lc[1] * math.cos(q[1])
    M[0, 1] += extra
    M[1, 0] += extra
    return M


def inertia_derivative(q, params: ArmParameters | None = None) -> np.ndarray:
    """Partial derivatives dM/dq_k, stacked as an array of shape (3, 3, 3) ``[k, i, j]``."""
    p = _p(params)
    m2, m3 = p.m[1], p.m[2]
    l1, l2 = p.L[0], p.L[1]
    c2, c3 = p.lc[1], p.lc[2]
    s2 = math.sin(q[1])
    s3 = math.sin(q[2])
    s23 = math.sin(q[1] + q[2])
    a = m2 * l1 * c2 * s2 + m3 * l1 * l2 * s2 + m3 * l1 * c3 * s23
    b3 = m3 * l1 * c3 * s23
    c = m3 * l2 * c3 * s3
    d = np.zeros((3, 3, 3))
    # d/dq2
    d[1] = -np.array([[2 * a, a, b3], [a, 0.0, 0.0], [b3, 0.0, 0.0]])
    # d/dq3
    d[2] = -np.array(
        [[2 * (b3 + c), b3 + 2 * c, b3 + c], [b3 + 2 * c, 2 * c, c], [b3 + c, c, 0.0]]
    )
    return d


def coriolis(q, dq, params: ArmParameters | None = None) -> np.ndarray:
    """Coriolis and centripetal matrix C(q, dq) of the Appendix (Christoffel form).

    Parameters
    ----------
    q, dq : array_like, shape (3,)
        Joint positions (rad) and velocities (rad/s).
    params : ArmParameters, optional
        Defaults to the nominal Table I parameters.

    Returns
    -------
    ndarray, shape (3, 3)
        ``C`` such that ``C(q, dq) dq`` is the Coriolis/centripetal torque in N m.

    Examples
    --------
    >>> import numpy as np
    >>> C = coriolis(np.array([0.0, 0.3, -0.2]), np.array([0.1, 0.2, 0.3]))
    >>> float(C[2, 2])
    0.0
    """
    a, b, c = kernel.coriolis_coefficients(math.sin(q[1]), math.sin(q[2]),
                                           math.sin(q[1] + q[2]), _p(params).row)
    c11, c12, c13, c21, c22, c23, c31, c32 = kernel.coriolis_entries(
        a, b, c, float(dq[0]), float(dq[1]), float(dq[2]))
    return np.array([[c11, c12, c13], [c21, c22, c23], [c31, c32, 0.0]])


def friction(dq, params: ArmParameters | None = None) -> np.ndarray:
    """Viscous friction torque F0(dq) = diag(F_i) dq (Table I), in N m."""
    return np.asarray(_p(params).F) * np.asarray(dq, dtype=float)


def gravity(q, params: ArmParameters | None = None) -> np.ndarray:
    """Gravity torque G(q) = 0: the UArm II moves in a horizontal plane."""
    return np.zeros(N_JOINTS)


def inverse_dynamics(q, dq, ddq, params: ArmParameters | None = None) -> np.ndarray:
    """Torque of eq. (1): ``M ddq + C dq + F(dq) + G(q)``."""
    dq = np.asarray(dq, dtype=float)
    return (
        inertia(q, params) @ np.asarray(ddq, dtype=float)
        + coriolis(q, dq, params) @ dq
        + friction(dq, params)
        + gravity(q, params)
    )


def forward_dynamics(q, dq, tau, params: ArmParameters | None = None) -> np.ndarray:
    """Joint accelerations ``M^-1 (tau - C dq - F - G)`` of the free (unbraked) arm.

    The kernel :func:`replicate.arm.kernel.accelerations` (scalar arithmetic and a cofactor
    solve of the symmetric 3x3 system; the simulator calls it tens of thousands of times per
    run) at one state. It agrees with
    ``np.linalg.solve(inertia(q), tau - coriolis(q, dq) @ dq - friction(dq))`` (tested).
    """
    q2, q3 = float(q[1]), float(q[2])
    return np.array(kernel.accelerations(
        math.cos(q2), math.cos(q3), math.cos(q2 + q3), math.sin(q2), math.sin(q3),
        math.sin(q2 + q3), float(dq[0]), float(dq[1]), float(dq[2]), float(tau[0]),
        float(tau[1]), float(tau[2]), _p(params).row))


def kinetic_energy(q, dq, params: ArmParameters | None = None) -> float:
    """Kinetic energy ``dq^T M(q) dq / 2`` in J."""
    dq = np.asarray(dq, dtype=float)
    return 0.5 * float(dq @ inertia(q, params) @ dq)
