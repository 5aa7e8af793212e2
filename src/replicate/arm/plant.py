"""The true plant of the simulations: the nominal arm, a perturbed one, or a family of plants.

The controllers always use the nominal model (Table I, ``model.parameters``); the plant the
simulator integrates is :func:`plant_parameters` of the ``plant`` config section (A-SIM-2).

The *plant family* of the robustness study (config section ``robustness``, A-ROB-*) is a
table with one row per plant (:func:`sample_plants`, column names :data:`PLANT_COLUMNS`):
per-link relative errors of ``m, I, lc, F`` drawn from stated distributions, a point payload
at the tip of link 3 and a Coulomb (dry) friction torque per joint. :class:`PlantBatch` holds
such a table as arrays for the batched simulator (:mod:`replicate.simulation.batch`). The sensor and
actuator effects are not plant parameters: they live in :mod:`replicate.simulation.hardware`.

Examples
--------
>>> from replicate.arm.model import nominal_parameters
>>> base = nominal_parameters()
>>> plant = plant_parameters({"kind": "payload", "mass_scale": 1.0, "inertia_scale": 1.0,
...                           "friction_scale": 1.0, "payload_kg": 0.1}, base)
>>> round(plant.m[2] - base.m[2], 3)
0.1
>>> from replicate.config import load_config
>>> table = sample_plants(load_config()["robustness"], base, n=4, seed=1)
>>> len(table), list(table.columns[:4])
(4, ['plant', 'm1_kg', 'm2_kg', 'm3_kg'])
>>> PlantBatch.from_table(table, smoothing=0.005).size
4
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from replicate.arm import model
from replicate.core.errors import ConfigError

__all__ = [
    "PLANT_KINDS",
    "plant_parameters",
    "LINK_PARAMETERS",
    "PLANT_COLUMNS",
    "DRAW_COLUMNS",
    "DISTRIBUTIONS",
    "PlantBatch",
    "sample_plants",
    "check_robustness",
    "coulomb_smoothing",
]

PLANT_KINDS = ("nominal", "scaled", "payload")


def plant_parameters(plant_cfg: dict, base: model.ArmParameters) -> model.ArmParameters:
    """The true plant's parameters: ``base`` (Table I) perturbed by the ``plant`` section.

    ``base`` is the controllers' nominal model; the plant equals it for ``kind: nominal``.
    """
    if plant_cfg.get("kind") not in PLANT_KINDS:
        raise ConfigError("plant.kind", plant_cfg.get("kind"), f"one of {', '.join(PLANT_KINDS)}")
    if plant_cfg["kind"] == "nominal":
        return base
    return model.perturbed_parameters(
        base,
        mass_scale=plant_cfg["mass_scale"],
        inertia_scale=plant_cfg["inertia_scale"],
        friction_scale=plant_cfg["friction_scale"],
        payload_kg=plant_cfg["payload_kg"] if plant_cfg["kind"] == "payload" else 0.0,
    )


# --------------------------------------------------------------------------- plant family
LINK_PARAMETERS = {"m": "kg", "I": "kgm2", "lc": "m", "F": "Nms"}
"""Parameters with a per-link relative error (Table I symbol -> unit suffix of its column)."""

DISTRIBUTIONS = ("uniform", "normal")
"""``uniform``: on ``[-spread, spread]``; ``normal``: standard deviation ``spread``,
truncated at 3 standard deviations (A-ROB-1)."""

TRUNCATION = 3.0
"""A normal relative error is truncated at this many standard deviations (A-ROB-1)."""

_JOINTS = (1, 2, 3)
PLANT_COLUMNS = (
    ("plant",)
    + tuple(f"{p}{j}_{u}" for p, u in LINK_PARAMETERS.items() for j in _JOINTS)
    + tuple(f"Fc{j}_Nm" for j in _JOINTS)
)
"""The columns the simulator reads: the plant id, then the true ``m, I, lc, F`` of each link
(after the errors and the payload) and the Coulomb torque of each joint, SI units."""

DRAW_COLUMNS = (
    tuple(f"err_{p}{j}" for p in LINK_PARAMETERS for j in _JOINTS)
    + ("payload_kg", "noise_seed")
)
"""The columns that record the draws: relative errors (dimensionless), the payload and the
seed of the plant's measurement-noise stream."""

_STREAMS = ("m", "I", "lc", "F", "payload", "coulomb", "noise")
"""One independent random stream per item, in this fixed order (A-ROB-8): switching an item
off or changing its distribution leaves the other items' draws unchanged."""


def _fail(key: str, value, rule: str, why: str | None = None):
    raise ConfigError(key, value, rule, why)


def check_robustness(rob: dict) -> dict:
    """Rules of the ``robustness`` section that the schema cannot express; return ``rob``.

    A relative error must stay above -100 % for every draw (uniform: ``spread < 1``;
    normal: ``3 spread < 1``), the ranges must be ordered, the Coulomb smoothing positive.

    >>> check_robustness({"parametric": {"enabled": True, "m": {"distribution": "uniform",
    ...     "spread": 1.5}}})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    replicate.core.errors.ConfigError: config key 'robustness.parametric.m.spread' = 1.5: ...
    """
    par = rob["parametric"]
    for p in LINK_PARAMETERS:
        if p not in par:
            continue
        spec, key = par[p], f"robustness.parametric.{p}"
        if spec["distribution"] not in DISTRIBUTIONS:
            _fail(f"{key}.distribution", spec["distribution"], f"one of {list(DISTRIBUTIONS)}")
        reach = spec["spread"] * (TRUNCATION if spec["distribution"] == "normal" else 1.0)
        if not (spec["spread"] >= 0 and reach < 1.0):
            _fail(f"{key}.spread", spec["spread"], "0 <= spread and the largest error "
                  "(spread, or 3 spread for a normal) below 100 %",
                  f"a draw of -{reach:.0%} would make {p} zero or negative")
    for item, lo_key, hi_key in (("payload", "low_kg", "high_kg"),
                                 ("coulomb", "low_Nm", "high_Nm")):
        if item not in rob:
            continue
        lo, hi = (np.atleast_1d(np.asarray(rob[item][k], dtype=float)) for k in (lo_key, hi_key))
        if np.any(lo < 0):  # a negative payload mass or Coulomb torque
            _fail(f"robustness.{item}.{lo_key}", rob[item][lo_key], f"0 <= {lo_key} (per joint)")
        if lo.shape != hi.shape or np.any(hi < lo):
            _fail(f"robustness.{item}.{hi_key}", rob[item][hi_key],
                  f"0 <= {lo_key} <= {hi_key} (per joint)", f"{lo_key} = {rob[item][lo_key]}")
    if "coulomb" in rob and not rob["coulomb"]["smoothing_deg_s"] > 0:
        _fail("robustness.coulomb.smoothing_deg_s", rob["coulomb"]["smoothing_deg_s"], "> 0")
    return rob


def coulomb_smoothing(rob: dict) -> float:
    """The velocity scale ``v_s`` of the smooth Coulomb model, rad/s (A-ROB-3)."""
    return math.radians(rob["coulomb"]["smoothing_deg_s"])


def _relative_errors(rng, spec: dict, n: int) -> np.ndarray:
    """(n, 3) relative errors of one parameter, prefix-stable in ``n`` (A-ROB-1, A-ROB-8)."""
    u = rng.random((n, 3))
    if spec["distribution"] == "uniform":
        return spec["spread"] * (2.0 * u - 1.0)
    from scipy.special import ndtr, ndtri

    lo = ndtr(-TRUNCATION)  # inverse-CDF draw of a normal truncated at +-3 std
    return spec["spread"] * ndtri(lo + u * (1.0 - 2.0 * lo))


def _uniform(rng, lo, hi, shape) -> np.ndarray:
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    return lo + (hi - lo) * rng.random(shape)


def _draws(rob: dict, n: int, seed: int) -> dict[str, np.ndarray]:
    """Every random quantity of ``n`` plants; a disabled item draws anyway, then is zeroed."""
    children = np.random.default_rng(seed).spawn(len(_STREAMS))  # independent child streams
    streams = dict(zip(_STREAMS, children, strict=True))
    par, pay, cou = rob["parametric"], rob["payload"], rob["coulomb"]
    out = {p: _relative_errors(streams[p], par[p], n) * bool(par["enabled"])
           for p in LINK_PARAMETERS}
    out["payload"] = _uniform(streams["payload"], pay["low_kg"], pay["high_kg"], n) \
        * bool(pay["enabled"])
    out["coulomb"] = _uniform(streams["coulomb"], cou["low_Nm"], cou["high_Nm"], (n, 3)) \
        * bool(cou["enabled"])
    out["noise_seed"] = streams["noise"].integers(0, 2**62, size=n)
    return out


def _true_parameters(arm: model.ArmParameters, err: dict, payload: float, i: int):
    """Plant ``i``: Table I with its relative errors, then the tip payload (A-ROB-1, -2)."""
    scaled = {p: tuple(v * (1.0 + e) for v, e in zip(getattr(arm, p), err[p][i], strict=True))
              for p in LINK_PARAMETERS}
    try:
        base = replace(arm, **scaled)
        return model.perturbed_parameters(base, payload_kg=float(payload))
    except ValueError as exc:
        raise ConfigError("robustness.parametric", {p: err[p][i].tolist() for p in err},
                          "every sampled parameter physical (m, I > 0; lc, F >= 0)",
                          f"plant {i}: {exc}") from exc


def sample_plants(rob: dict, arm: model.ArmParameters, n: int, seed: int):
    """Draw ``n`` plants of the family; return the plant table (pandas DataFrame).

    Parameters
    ----------
    rob : dict
        The validated ``robustness`` config section.
    arm : ArmParameters
        Table I, the nominal model the errors are relative to.
    n : int
        Number of plants (>= 1).
    seed : int
        Seed of the draws. The same seed gives the same table; the first ``k`` plants of
        a table of ``n > k`` plants are the plants of a table of ``k`` (A-ROB-8).

    Returns
    -------
    DataFrame
        :data:`PLANT_COLUMNS` then :data:`DRAW_COLUMNS`, one row per plant, ``plant`` =
        0..n-1.

    Raises
    ------
    ConfigError
        If the section breaks a rule (:func:`check_robustness`) or a sampled plant is not
        physical (a centre of mass beyond its link's end included).
    """
    import pandas as pd

    if not (isinstance(n, int | np.integer) and n >= 1):
        raise ValueError(f"n = {n!r}: the number of plants must be an integer >= 1")
    check_robustness(rob)
    d = _draws(rob, int(n), int(seed))
    cols: dict[str, object] = {"plant": np.arange(n, dtype=np.int64)}
    true = [_true_parameters(arm, d, d["payload"][i], i) for i in range(n)]
    for p, unit in LINK_PARAMETERS.items():
        vals = np.array([getattr(t, p) for t in true])
        for j in range(3):
            cols[f"{p}{j + 1}_{unit}"] = vals[:, j]
    lc = np.array([t.lc for t in true])
    bad = np.argwhere(lc > np.asarray(arm.L))
    if bad.size:
        i, j = bad[0]
        _fail("robustness.parametric.lc.spread", rob["parametric"]["lc"]["spread"],
              "every centre of mass inside its link (lc_j <= L_j)",
              f"plant {i}: lc{j + 1} = {lc[i, j]:.4g} m > L{j + 1} = {arm.L[j]} m")
    for j in range(3):
        cols[f"Fc{j + 1}_Nm"] = d["coulomb"][:, j]
    for p in LINK_PARAMETERS:
        for j in range(3):
            cols[f"err_{p}{j + 1}"] = d[p][:, j]
    cols["payload_kg"] = d["payload"]
    cols["noise_seed"] = d["noise_seed"].astype(np.int64)
    return pd.DataFrame(cols)


@dataclass(frozen=True)
class PlantBatch:
    """N true plants as arrays (SI units), the leading axis the plant.

    Attributes
    ----------
    ids : ndarray of int, shape (N,)
        The plant ids (column ``plant``).
    m, I, L, lc, F : ndarray, shape (N, 3)
        Rigid-body parameters per plant and link (Table I's symbols).
    Fc : ndarray, shape (N, 3)
        Coulomb friction torque per joint, N m (0: none).
    smoothing : float
        Velocity scale ``v_s`` of the smooth Coulomb law ``Fc tanh(dq / v_s)``, rad/s
        (A-ROB-3); without effect where ``Fc = 0``.
    noise_seed : ndarray of int, shape (N,)
        Seed of each plant's measurement-noise stream.
    """

    ids: np.ndarray
    m: np.ndarray
    I: np.ndarray
    L: np.ndarray
    lc: np.ndarray
    F: np.ndarray
    Fc: np.ndarray
    smoothing: float
    noise_seed: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.ids)
        for name in ("m", "I", "L", "lc", "F", "Fc"):
            arr = np.asarray(getattr(self, name), dtype=float)
            if arr.shape != (n, 3) or not np.all(np.isfinite(arr)):
                raise ValueError(f"plant batch: {name} must be a finite ({n}, 3) array, got "
                                 f"shape {arr.shape}")
            object.__setattr__(self, name, arr)
        if np.any(self.m <= 0) or np.any(self.I <= 0) or np.any(self.L <= 0):
            raise ValueError("plant batch: every m, I and L must be > 0")
        if np.any(self.lc < 0) or np.any(self.F < 0) or np.any(self.Fc < 0):
            raise ValueError("plant batch: lc, F and Fc must be >= 0")
        if not (math.isfinite(self.smoothing) and self.smoothing > 0):
            raise ValueError(f"plant batch: smoothing = {self.smoothing!r} must be > 0 rad/s")

    @property
    def size(self) -> int:
        """Number of plants N."""
        return len(self.ids)

    def arm(self, i: int) -> model.ArmParameters:
        """The rigid-body parameters of plant ``i`` (its Coulomb term is not part of them)."""
        return model.ArmParameters(*(tuple(float(v) for v in getattr(self, k)[i])
                                     for k in ("m", "I", "L", "lc", "F")))

    def take(self, idx) -> PlantBatch:
        """The plants at positions ``idx`` (a sub-batch)."""
        idx = np.atleast_1d(np.asarray(idx))
        return replace(self, **{k: getattr(self, k)[idx] for k in
                                ("ids", "m", "I", "L", "lc", "F", "Fc", "noise_seed")})

    @classmethod
    def from_arms(cls, arms, Fc=None, smoothing: float = 1.0) -> PlantBatch:
        """A batch of given rigid-body plants (``Fc`` (N, 3) Coulomb torques, default 0)."""
        arms = list(arms)
        n = len(arms)
        fields = {k: np.array([getattr(a, k) for a in arms], dtype=float)
                  for k in ("m", "I", "L", "lc", "F")}
        Fc = np.zeros((n, 3)) if Fc is None else np.asarray(Fc, dtype=float)
        return cls(ids=np.arange(n), Fc=Fc, smoothing=smoothing,
                   noise_seed=np.arange(n, dtype=np.int64), **fields)

    @classmethod
    def from_table(cls, table, smoothing: float, arm: model.ArmParameters | None = None):
        """The plants of a plant table (:data:`PLANT_COLUMNS`); ``L`` from ``arm`` (Table I).

        A table without ``noise_seed`` gets the plant id as its seed.
        """
        missing = [c for c in PLANT_COLUMNS if c not in table.columns]
        if missing:
            raise ValueError(f"plant table: columns {missing} missing")
        arm = model.nominal_parameters() if arm is None else arm
        n = len(table)
        cols = {p: table[[f"{p}{j}_{u}" for j in _JOINTS]].to_numpy(dtype=float)
                for p, u in LINK_PARAMETERS.items()}
        ids = table["plant"].to_numpy(dtype=np.int64)
        seeds = (table["noise_seed"].to_numpy(dtype=np.int64) if "noise_seed" in table
                 else ids.copy())
        return cls(ids=ids, L=np.tile(np.asarray(arm.L, dtype=float), (n, 1)),
                   Fc=table[[f"Fc{j}_Nm" for j in _JOINTS]].to_numpy(dtype=float),
                   smoothing=float(smoothing), noise_seed=seeds, **cols)
