"""Semantic checks of the configuration, run before any computation starts.

The JSON schema (``config/schema.yaml``, applied by Snakemake's ``validate``) fixes the
structure; :func:`check_config` adds the rules a schema cannot express and raises a
:class:`ConfigError` (a ``ValueError``) that names the key, the value and the rule.

This module is imported by the Snakefile at DAG-build time, so it imports only the
standard library and numpy.

Examples
--------
>>> check_box("quasi_lpv.AAA.box_deg", [[-30, 30], [30, -30]])  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
replicate.config.ConfigError: config key 'quasi_lpv.AAA.box_deg[1]' = [30, -30]: ...
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

__all__ = [
    "ConfigError",
    "check_config",
    "check_box",
    "check_transition_matrix",
    "read_transition_matrix",
    "check_period",
]

PHASE_NAMES = ("AAA", "APA_u", "APA_l")


class ConfigError(ValueError):
    """A configuration value breaks a rule: the message names key, value and rule."""

    def __init__(self, key: str, value, rule: str):
        self.key, self.value, self.rule = key, value, rule
        super().__init__(f"config key {key!r} = {value!r}: rule {rule!r}")


def _fail(key, value, rule, why: str | None = None):
    err = ConfigError(key, value, rule)
    if why:
        err.args = (f"{err.args[0]} ({why})",)
    raise err


def check_box(key: str, box) -> None:
    """A parameter box: a non-empty list of ``[lower, upper]`` with lower < upper."""
    if not box:
        _fail(key, box, "at least one [lower, upper] pair", "the box is empty")
    for i, pair in enumerate(box):
        if len(pair) != 2 or not all(math.isfinite(v) for v in pair):
            _fail(f"{key}[{i}]", pair, "a pair of finite numbers")
        if not pair[0] < pair[1]:
            _fail(f"{key}[{i}]", pair, "lower bound < upper bound",
                  "the box is empty or inverted")


def check_period(key: str, Ts: float, t_end: float, t_end_key: str) -> None:
    """``Ts`` must divide the experiment duration ``t_end``."""
    if not (Ts > 0):
        _fail(key, Ts, "Ts > 0")
    n = round(t_end / Ts)
    if n < 1 or abs(n * Ts - t_end) > 1e-9 * max(1.0, t_end):
        _fail(key, Ts, f"the sampling period divides {t_end_key} = {t_end}",
              f"{t_end} / {Ts} = {t_end / Ts:.6g} is not an integer")


def check_transition_matrix(P, key: str = "markov.transition", tol: float = 1e-9) -> np.ndarray:
    """Check a transition matrix: square, entries in [0, 1], every row summing to 1.

    >>> check_transition_matrix([[0.5, 0.5], [0.2, 0.7]])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    replicate.config.ConfigError: config key 'markov.transition' row 2 = 0.9: rule 'each row ...
    """
    P = np.asarray(P, dtype=float)
    if P.ndim != 2 or P.shape[0] != P.shape[1] or P.size == 0:
        _fail(key, list(P.shape), "a non-empty square matrix")
    if not np.all(np.isfinite(P)):
        _fail(key, "non-finite entries", "finite probabilities")
    for i, row in enumerate(P):
        if np.any(row < -tol) or np.any(row > 1 + tol):
            bad = int(np.argmax((row < -tol) | (row > 1 + tol)))
            err = ConfigError(key, float(row[bad]), "entries in [0, 1]")
            err.args = (f"config key {key!r} row {i + 1}, column {bad + 1} = "
                        f"{float(row[bad])!r}: rule 'entries in [0, 1]'",)
            raise err
        s = float(row.sum())
        if abs(s - 1.0) > tol:
            err = ConfigError(key, s, "each row sums to 1")
            shown = row.tolist() if row.size <= 6 else f"{row.size} entries"
            err.args = (f"config key {key!r} row {i + 1} = {round(s, 12)!r}: rule 'each row "
                        f"sums to 1' (entries {shown})",)
            raise err
    return P


def read_transition_matrix(path, key: str = "markov.transition") -> np.ndarray:
    """Read a headerless or headed CSV of probabilities and check it.

    A header ``from_mode,1,2,...,N`` (the format of ``data/markov_transition.csv``, see
    ``replicate.controllers.markov.read_transition``) marks a first column of mode labels
    ``1..N``, which is dropped.
    """
    path = Path(path)
    if not path.is_file():
        _fail(key, str(path), "an existing CSV file")
    rows = []
    labelled = False
    with open(path, newline="") as fh:
        for line in csv.reader(fh):
            if not line or line[0].startswith("#"):
                continue
            try:
                rows.append([float(v) for v in line])
            except ValueError:
                if rows:
                    _fail(key, str(path), "a CSV of numbers", f"row {len(rows) + 1}: {line[:4]}")
                labelled = line[0].strip() == "from_mode"
                continue  # a header line
    if labelled:
        labels = [r[0] for r in rows]
        if labels != list(range(1, len(rows) + 1)):
            _fail(key, str(path), "a from_mode column 1..N", f"got {labels[:6]}")
        rows = [r[1:] for r in rows]
    if not rows or len({len(r) for r in rows}) != 1:
        _fail(key, str(path), "a rectangular CSV of numbers")
    return check_transition_matrix(rows, key)


def _check_experiments(cfg: dict) -> None:
    sim = cfg["simulation"]
    for name, exp in cfg["experiments"].items():
        base = f"experiments.{name}"
        t_end = exp["t_end_s"]
        Ts = exp.get("Ts", sim["Ts"])
        Ts_key = f"{base}.Ts" if "Ts" in exp else "simulation.Ts"
        check_period(Ts_key, Ts, t_end, f"{base}.t_end_s")
        for dkey in ("durations_s", "phase1_durations_s", "phase2_durations_s"):
            if dkey in exp:
                for v in exp[dkey]:
                    if not v > 0:
                        _fail(f"{base}.{dkey}", exp[dkey], "every duration > 0")
        if "fault_time_s" in exp and not exp["fault_time_s"] < t_end:
            _fail(f"{base}.fault_time_s", exp["fault_time_s"], f"fault before t_end_s = {t_end}")
        if "disturbance" in exp and not exp["disturbance"]["start_s"] < t_end:
            _fail(f"{base}.disturbance.start_s", exp["disturbance"]["start_s"],
                  f"disturbance starts before t_end_s = {t_end}")
    Ts_m = cfg["experiments"]["markov_fault"]["Ts"]
    if abs(Ts_m - cfg["markov"]["Ts"]) > 1e-12:
        _fail("experiments.markov_fault.Ts", Ts_m,
              f"equal to the design's sampling period markov.Ts = {cfg['markov']['Ts']}")
    h = sim["Ts"] / sim["substeps"]
    if h > 0.002:
        _fail("simulation.substeps", sim["substeps"],
              "integration step Ts/substeps <= 0.002 s",
              f"Ts/substeps = {h:g} s is too coarse for the brake dynamics")


def _check_game_theory(cfg: dict) -> None:
    for phase in PHASE_NAMES:
        p = cfg["game_theory"][phase]
        key = f"game_theory.{phase}"
        if not p["R"] < p["gamma"] ** 2:
            _fail(f"{key}.R", p["R"], "R < gamma^2 I",
                  f"gamma = {p['gamma']}, gamma^2 = {p['gamma'] ** 2:.6g}")
        if not p["Q1"] * p["Q2"] - p["Q12"] > 0:
            _fail(f"{key}.Q12", p["Q12"], "K = Q1 Q2 - Q12 > 0",
                  f"Q1 Q2 - Q12 = {p['Q1'] * p['Q2'] - p['Q12']:.6g}")


def _check_quasi_lpv(cfg: dict) -> None:
    for phase in PHASE_NAMES:
        p = cfg["quasi_lpv"][phase]
        key = f"quasi_lpv.{phase}"
        m = len(p["scheduling"])
        check_box(f"{key}.box_deg", p["box_deg"])
        if len(p["box_deg"]) != m:
            _fail(f"{key}.box_deg", p["box_deg"], f"one [lower, upper] per scheduling "
                  f"parameter ({m})")
        if len(p["rate_deg_s"]) != m:
            _fail(f"{key}.rate_deg_s", p["rate_deg_s"], f"one rate bound per scheduling "
                  f"parameter ({m})")
        if not (isinstance(p["L"], int) and p["L"] >= 2):
            _fail(f"{key}.L", p["L"], "L >= 2 grid points per dimension")
        for b in p["basis"]:
            if b.startswith(("cos_rho", "sin_rho")) and int(b[-1]) > m:
                _fail(f"{key}.basis", p["basis"], f"basis functions of rho1..rho{m} only")


def _check_markov(cfg: dict, root: Path) -> None:
    mk = cfg["markov"]
    read_transition_matrix(root / mk["transition"], "markov.transition")
    shapes = {"AAA": 3, "APA_u": 2, "APA_l": 2}
    for phase, n in shapes.items():
        for g in ("KP", "KD"):
            mat = mk["pd_gains"][phase][g]
            if len(mat) != n or any(len(r) != n for r in mat):
                _fail(f"markov.pd_gains.{phase}.{g}", mat, f"a {n}x{n} matrix")


def check_config(cfg: dict, root: str | Path = ".") -> dict:
    """Check every semantic rule; return ``cfg`` unchanged or raise :class:`ConfigError`.

    Parameters
    ----------
    cfg : dict
        The configuration, already validated against ``config/schema.yaml``.
    root : path
        Folder that relative data paths are resolved against (the workflow root).
    """
    from replicate import model

    root = Path(root)
    try:
        model.load_parameters(root / cfg["model"]["parameters"])
    except (ValueError, FileNotFoundError) as exc:
        raise ConfigError("model.parameters", cfg["model"]["parameters"],
                          f"a valid Table I file: {exc}") from exc
    plant = cfg["plant"]
    if plant["kind"] == "nominal":
        for k in ("mass_scale", "inertia_scale", "friction_scale"):
            if plant.get(k, 1.0) != 1.0:
                _fail(f"plant.{k}", plant[k], "1.0 when plant.kind is 'nominal'")
        if plant.get("payload_kg", 0.0) != 0.0:
            _fail("plant.payload_kg", plant["payload_kg"], "0 when plant.kind is 'nominal'")
    _check_experiments(cfg)
    _check_game_theory(cfg)
    _check_quasi_lpv(cfg)
    _check_markov(cfg, root)
    _check_reference(cfg, root)
    return cfg


def _check_reference(cfg: dict, root: Path) -> None:
    """The reference tables exist and have their columns (values are checked by compare)."""
    from replicate import compare  # standard library + numpy at import time

    ref = root / cfg["compare"]["reference_dir"]
    if not ref.is_dir():
        _fail("compare.reference_dir", cfg["compare"]["reference_dir"], "an existing folder")
    for name, spec in compare.REFERENCE_FILES.items():
        try:
            compare._read_csv_rows(ref / name, spec.columns)
        except ValueError as exc:
            raise ConfigError("compare.reference_dir", cfg["compare"]["reference_dir"],
                              f"a complete reference folder: {exc}") from exc


def plant_parameters(plant_cfg: dict, base=None):
    """The true plant's parameters from the ``plant`` section."""
    from replicate import model

    kinds = ("nominal", "scaled", "payload")
    if plant_cfg.get("kind") not in kinds:
        _fail("plant.kind", plant_cfg.get("kind"), f"one of {', '.join(kinds)}")
    base = model.nominal_parameters() if base is None else base
    if plant_cfg["kind"] == "nominal":
        return base
    return model.perturbed_parameters(
        base,
        mass_scale=plant_cfg.get("mass_scale", 1.0),
        inertia_scale=plant_cfg.get("inertia_scale", 1.0),
        friction_scale=plant_cfg.get("friction_scale", 1.0),
        payload_kg=plant_cfg.get("payload_kg", 0.0) if plant_cfg["kind"] == "payload" else 0.0,
    )
