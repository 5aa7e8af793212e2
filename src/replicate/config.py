"""Semantic checks of the configuration, run before any computation starts.

The JSON schema (``config/schema.yaml``, applied by Snakemake's ``validate``) fixes the
structure; :func:`check_config` adds the rules a schema cannot express and raises a
:class:`ConfigError` (a ``ValueError``) that names the key, the value and the rule.

This module is imported by the Snakefile at DAG-build time, so it imports only the
standard library and numpy (YAML and Snakemake's ``validate`` only inside
:func:`load_config`). Defaults live in the schema alone.

Examples
--------
>>> check_box("quasi_lpv.AAA.box_deg", [[-30, 30], [30, -30]])  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
replicate.core.errors.ConfigError: config key 'quasi_lpv.AAA.box_deg[1]' = [30, -30]: ...
"""

from __future__ import annotations

import math
from pathlib import Path

from replicate.core.errors import ConfigError
from replicate.core.vocabulary import OPERATION_POINTS, PARTITION_SIZES, PHASES
from replicate.theory.transition import read_transition

__all__ = [
    "ConfigError",
    "SCHEMA",
    "parse_cache_dir",
    "schema_json",
    "load_config",
    "validate_config",
    "merge",
    "check_config",
    "check_box",
    "check_period",
]

SCHEMA = "config/schema.yaml"
"""The configuration schema, relative to the workflow root: structure, descriptions and
every default (applied by Snakemake's ``validate``, or by :func:`load_config`)."""


def parse_cache_dir(workdir=".") -> Path:
    """Where the workflow keeps what its parse computes, on its inputs' hash: the folder
    that ``REPLICATE_PARSE_CACHE`` names, else ``<workdir>/.snakemake/replicate`` (issue 24;
    the tests share one folder between their copies of the workflow)."""
    import os

    named = os.environ.get("REPLICATE_PARSE_CACHE")
    return Path(named) if named else Path(workdir) / ".snakemake" / "replicate"


def schema_json(root=".", cache_dir=None) -> str:
    """The path of the schema ``<root>/config/schema.yaml`` rendered as JSON, for
    Snakemake's ``validate``: the same schema (descriptions and defaults), which Snakemake
    reads as JSON in milliseconds where it takes 0.4 s to read the 72 kB YAML at each parse
    (issue 24, the no-op rerun). The rendering is kept in ``cache_dir`` (default
    :func:`parse_cache_dir` of the working directory) under the YAML's SHA-256, so an
    edited schema is rendered again; where it cannot be written, the YAML itself.

    >>> import json
    >>> with open(schema_json(cache_dir=__import__("tempfile").mkdtemp())) as fh:
    ...     json.load(fh)["properties"]["seed"]["type"]
    'integer'
    """
    import hashlib
    import json

    from replicate.core.io import atomic_write, read_yaml

    yaml_path = Path(root) / SCHEMA
    digest = hashlib.sha256(yaml_path.read_bytes()).hexdigest()
    out = Path(cache_dir if cache_dir is not None else parse_cache_dir()) / f"schema-{digest}.json"
    if not out.is_file():
        try:
            with atomic_write(out) as tmp:  # a concurrent parse reads none or all of it
                tmp.write_text(json.dumps(read_yaml(yaml_path)), encoding="utf-8")
        except OSError:
            return str(yaml_path.resolve())
    return str(out.resolve())


def _fail(key, value, rule, why: str | None = None):
    raise ConfigError(key, value, rule, why)


def load_config(root=None, overrides: dict | None = None) -> dict:
    """``config/config.yaml`` of the workflow at ``root``, merged with ``overrides`` and
    validated against the schema with its defaults filled, as the workflow sees it.

    For interactive use, tests and benchmarks (the workflow itself gets the same from
    ``configfile:`` and ``validate``). ``root`` defaults to the repository that holds the
    installed package's data.

    >>> cfg = load_config()
    >>> cfg["markov"]["padding"], cfg["simulation"]["Ts"]
    ('hold', 0.005)
    """
    from snakemake.utils import validate

    from replicate.core.io import read_yaml

    if root is None:
        from replicate.arm.model import data_dir

        root = data_dir().parent
    root = Path(root)
    cfg = read_yaml(root / "config" / "config.yaml")
    if overrides:
        cfg = merge(cfg, overrides)
    validate(cfg, schema_json(root, parse_cache_dir(root)))
    return cfg


_VALIDATORS: dict = {}


def default_markov_settings(cfg: dict) -> dict:
    """The ``markov`` settings of the default reading (``markov.reading``, A-MJ-12): the
    base settings with that reading's overrides (``cfg`` needs only its ``markov`` key)."""
    from replicate.studies.markov_readings import readings

    return readings.resolve(cfg["markov"], readings.default_reading(cfg["markov"]))


def validate_config(cfg: dict, root) -> dict:
    """The schema's structure (without filling defaults) and :func:`check_config`'s rules
    for a complete configuration, e.g. a variant of the validated one; the schema is read
    once per root. ``ConfigError`` names the key and the value."""
    import jsonschema

    from replicate.core.io import read_yaml

    root = Path(root)
    if root not in _VALIDATORS:
        _VALIDATORS[root] = jsonschema.Draft202012Validator(read_yaml(root / SCHEMA))
    error = jsonschema.exceptions.best_match(_VALIDATORS[root].iter_errors(cfg))
    if error is not None:
        key = ".".join(str(p) for p in error.absolute_path) or "(top level)"
        raise ConfigError(key, error.instance, f"the schema: {error.message}")
    return check_config(cfg, root)


def merge(base: dict, override: dict) -> dict:
    """Recursive merge of ``override`` into a copy of ``base`` (as ``--configfile`` does).

    >>> merge({"a": {"b": 1, "c": 2}}, {"a": {"c": 3}})
    {'a': {'b': 1, 'c': 3}}
    """
    out = dict(base)
    for key, val in override.items():
        out[key] = merge(out[key], val) if isinstance(val, dict) and isinstance(
            out.get(key), dict) else val
    return out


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
    for phase in PHASES:
        p = cfg["game_theory"][phase]
        key = f"game_theory.{phase}"
        if not p["R"] < p["gamma"] ** 2:
            _fail(f"{key}.R", p["R"], "R < gamma^2 I",
                  f"gamma = {p['gamma']}, gamma^2 = {p['gamma'] ** 2:.6g}")
        if not p["Q1"] * p["Q2"] - p["Q12"] > 0:
            _fail(f"{key}.Q12", p["Q12"], "K = Q1 Q2 - Q12 > 0",
                  f"Q1 Q2 - Q12 = {p['Q1'] * p['Q2'] - p['Q12']:.6g}")


def _check_quasi_lpv(cfg: dict) -> None:
    from replicate.arm.faults import FAULT_PHASE_PARTITIONS, NEW_FAULT_PHASES

    slices = [(f"quasi_lpv.{ph}", cfg["quasi_lpv"][ph]) for ph in PHASES]
    for ph in NEW_FAULT_PHASES:  # issue 15 (A-GF-7): rho must be a state of x_c (6)
        key, p = f"general_faults.quasi_lpv.{ph}", cfg["general_faults"]["quasi_lpv"][ph]
        q_c = FAULT_PHASE_PARTITIONS[ph][1]
        for name in p["scheduling"]:
            if not (name[-5:-4].isdigit() and int(name[-5:-4]) in q_c):
                _fail(f"{key}.scheduling", p["scheduling"], f"q<j>_err / dq<j>_err with j "
                      f"a controlled joint of {ph}, q_c = {list(q_c)}")
        slices.append((key, p))
    for key, p in slices:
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
    _check_quasi_lpv_readings(cfg)


def _check_quasi_lpv_readings(cfg: dict) -> None:
    """``quasi_lpv.reading`` names a reading; every reading overrides known keys only and
    gives valid designs in every phase (A-QLPV-17)."""
    from replicate.controllers.quasi_lpv_params import parse_params
    from replicate.studies.quasi_lpv_readings import readings as qr

    qlpv = cfg["quasi_lpv"]
    qr.check_readings(qlpv)  # ConfigError naming the key
    for name in qr.reading_names(qlpv):
        for ph in PHASES:
            params = {**qr.phase_settings(qlpv, name, ph), "solver": qlpv["solver"],
                      "seed": cfg["seed"]}
            try:
                parse_params(ph, params)
            except ValueError as exc:
                raise ConfigError(f"quasi_lpv.readings.{name}", qlpv["readings"][name],
                                  f"valid designs in every phase: {exc}") from exc


def _check_markov(cfg: dict, root: Path) -> None:
    mk = cfg["markov"]
    read_transition(root / mk["transition"], key="markov.transition")
    for phase, (n_active, n_controlled) in PARTITION_SIZES.items():
        for g in ("KP", "KD"):
            mat = mk["pd_gains"][phase][g]
            if len(mat) != n_active or any(len(r) != n_controlled for r in mat):
                _fail(f"markov.pd_gains.{phase}.{g}", mat, f"a {n_active}x{n_controlled} matrix")
    _check_markov_readings(mk, root)


def _check_markov_readings(mk: dict, root: Path) -> None:
    """Each reading of the Markov design (A-MJ-12) resolves and names a valid arm file."""
    from replicate.arm import model
    from replicate.controllers.markov import check_params
    from replicate.studies.markov_readings import readings as markov_readings

    try:
        markov_readings.check_readings(mk)
    except ValueError as exc:
        raise ConfigError("markov.readings", list(mk["readings"]), str(exc)) from exc
    for name in markov_readings.reading_names(mk):
        settings = markov_readings.resolve(mk, name)
        key = f"markov.readings.{name}"
        try:
            check_params(settings)
            model.load_parameters(root / settings["design_parameters"])
        except (ValueError, FileNotFoundError) as exc:
            raise ConfigError(key, mk["readings"][name], f"a valid reading: {exc}") from exc


def check_config(cfg: dict, root: str | Path = ".") -> dict:
    """Check every semantic rule; return ``cfg`` unchanged or raise :class:`ConfigError`.

    Parameters
    ----------
    cfg : dict
        The configuration, already validated against ``config/schema.yaml``.
    root : path
        Folder that relative data paths are resolved against (the workflow root).
    """
    from replicate.arm import model

    root = Path(root)
    try:
        model.load_parameters(root / cfg["model"]["parameters"])
    except (ValueError, FileNotFoundError) as exc:
        raise ConfigError("model.parameters", cfg["model"]["parameters"],
                          f"a valid Table I file: {exc}") from exc
    plant = cfg["plant"]
    if plant["kind"] == "nominal":
        for k in ("mass_scale", "inertia_scale", "friction_scale"):
            if plant[k] != 1.0:
                _fail(f"plant.{k}", plant[k], "1.0 when plant.kind is 'nominal'")
        if plant["payload_kg"] != 0.0:
            _fail("plant.payload_kg", plant["payload_kg"], "0 when plant.kind is 'nominal'")
    _check_experiments(cfg)
    _check_game_theory(cfg)
    _check_quasi_lpv(cfg)
    _check_markov(cfg, root)
    _check_l2gain(cfg)
    _check_robustness(cfg, root)
    _check_verdicts(cfg, root)
    _check_reference(cfg, root)
    return cfg


def _check_verdicts(cfg: dict, root: Path) -> None:
    """The grid of the verdicts study (issue 21): known readings and lock rules, no empty
    axis, plants >= 1, a listed ``sensitivity_variants`` a list of variants of the
    sensitivity study (``sensitivity.choices`` of its registry; names only, no key expanded)
    (replicate.studies.verdicts.grid.check_grid, A-VER-2)."""
    if "verdicts" not in cfg:
        return
    from replicate.studies.verdicts.grid import check_grid

    known = None
    listed = cfg["verdicts"].get("sensitivity_variants", "auto")
    if isinstance(listed, list) and listed and "sensitivity" in cfg:
        from replicate.studies.sensitivity.registry import load_registry

        sens = cfg["sensitivity"]
        chosen = sens["choices"]
        known = [name for c in load_registry(root / sens["registry"])
                 if chosen == "all" or c.id in chosen for name in c.variant_names]
    check_grid(cfg, known)


def _check_robustness(cfg: dict, root: Path) -> None:
    """The plant family and the Monte Carlo study (issue 11): every possible draw physical,
    the item studies well formed (replicate.studies.robustness.study.check_study, A-ROB-1, -14)."""
    if "robustness" not in cfg:
        return
    from replicate.arm import model
    from replicate.studies.robustness import study as robustness

    robustness.check_study(cfg["robustness"],
                           model.load_parameters(root / cfg["model"]["parameters"]))


def _check_l2gain(cfg: dict) -> None:
    """The L2-gain check's levels increase and the MJLS's initial mode exists (issue 12;
    horizons are rounded to whole samples of each design's period, A-L2-6)."""
    if "l2gain" not in cfg:
        return
    lv = cfg["l2gain"]["arm"]["amplitudes_Nm"]
    if list(lv) != sorted(set(lv)):
        _fail("l2gain.arm.amplitudes_Nm", lv, "increasing, no repeats")
    modes = len(PHASES) * OPERATION_POINTS
    mode = cfg["l2gain"]["mjls"]["initial_mode"]
    if not 1 <= mode <= modes:
        _fail("l2gain.mjls.initial_mode", mode, f"a mode 1..{modes}")


def _check_reference(cfg: dict, root: Path) -> None:
    """The reference tables exist and have their columns (values are checked by compare)."""
    from replicate.paper.reference import check_reference_folder

    ref = root / cfg["compare"]["reference_dir"]
    if not ref.is_dir():
        _fail("compare.reference_dir", cfg["compare"]["reference_dir"], "an existing folder")
    try:
        check_reference_folder(ref)
    except ValueError as exc:
        raise ConfigError("compare.reference_dir", cfg["compare"]["reference_dir"],
                          f"a complete reference folder: {exc}") from exc
