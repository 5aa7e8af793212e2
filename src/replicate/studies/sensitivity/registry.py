"""The unstated choices that can vary, and their one-at-a-time variants (sensitivity study).

The registry (``docs/choices.yaml``, beside the assumptions register) lists every choice of
``docs/assumptions.md`` that has a numeric or discrete alternative: the configuration key(s)
it sets, its default, its alternatives and the reason for that range (from the paper,
physics or common practice -- never from what would match the paper). Each alternative is
one :class:`Variant`: the shipped configuration with exactly those keys changed.

A key is dotted (``quasi_lpv.AAA.k_max``); ``*`` stands for every key at that level
(``quasi_lpv.*.k_max`` is the bound of the three phases). Keys under
``compare.claim_params.<claim id>`` name a parameter of a claim's metric or verdict in
``data/reference/claims.csv`` (e.g. ``compare.claim_params.C-VIA-1.band_deg``).

Standard library only (and the schema check of Snakemake at DAG-build time): the
workflow calls :func:`variants` and :func:`check_variants` before any job runs.

Examples
--------
>>> cfg = {"a": {"x": {"k": 1}, "y": {"k": 2}}, "b": 3}
>>> expand_key("a.*.k", cfg)
['a.x.k', 'a.y.k']
>>> v = Variant("k", "5", "A-X-1", {"a.x.k": 5, "a.y.k": 5})
>>> diff(cfg, apply(cfg, v.overrides))
{'a.x.k': (1, 5), 'a.y.k': (2, 5)}
>>> v.name
'k__5'
"""

from __future__ import annotations

import copy
import re
from dataclasses import dataclass, field
from pathlib import Path

from replicate.core.errors import ConfigError

__all__ = ["REGISTRY_KEY", "Choice", "Variant", "load_registry", "expand_key", "get", "apply",
           "diff", "variants", "select", "check_variants", "CLAIM_PREFIX", "SENSITIVITY_DIR",
           "DEFAULT_VARIANT", "SENSITIVITY_TABLE", "SENSITIVITY_SECTION", "variant_path",
           "variant_numbers",
           "tornado_figure", "headline_quantities"]

SENSITIVITY_DIR = "results/sensitivity"
"""Folder of the study: each variant's copies of results/ files, the table, the section."""

DEFAULT_VARIANT = "default"
"""The name of the shipped configuration among the variants."""

SENSITIVITY_TABLE = f"{SENSITIVITY_DIR}/table.parquet"
"""One row per variant and reproduced number or claim (choice, variant, quantity, value,
default_value, paper_value)."""

SENSITIVITY_SECTION = f"{SENSITIVITY_DIR}/report.md"
"""The study's report section (appended to the comparison when present)."""


def variant_path(path: str) -> str:
    """Where a variant's own copy of a ``results/`` file goes (wildcard ``{variant}``).

    >>> variant_path("results/gains/markov/uarm2.parquet")
    'results/sensitivity/variants/{variant}/gains/markov/uarm2.parquet'
    """
    if not path.startswith("results/"):
        raise ValueError(f"path = {path!r}: a variant copies files under results/ only")
    return f"{SENSITIVITY_DIR}/variants/{{variant}}/{path.removeprefix('results/')}"


def variant_numbers(variant: str = "{variant}") -> str:
    """A variant's reproduced numbers and claim verdicts (before the gather).

    >>> variant_numbers("default")
    'results/sensitivity/variants/default/numbers.parquet'
    """
    return f"{SENSITIVITY_DIR}/variants/{variant}/numbers.parquet"


def tornado_figure(quantity: str) -> list[str]:
    """The PDF and PNG of a headline number's tornado figure.

    >>> tornado_figure("T4-markovian")
    ['figures/sensitivity/tornado_T4-markovian.pdf', 'figures/sensitivity/tornado_T4-markovian.png']
    """
    slug = re.sub(r"[^A-Za-z0-9_.-]+", "_", quantity).strip("_")
    return [f"figures/sensitivity/tornado_{slug}.{ext}" for ext in ("pdf", "png")]


def headline_quantities(gamma_ids, table4_controllers, ratio_runs) -> list[str]:
    """The numbers drawn as tornado figures: gamma of each design (ids of
    ``data/reference/gamma.csv``), the Table IV energies (``T4-<controller>``), the
    disturbance ratios (``<id> [<experiment>/<controller>]`` for each run).

    >>> headline_quantities(["G-1"], ["markovian"], [("D-1", "e", "c")])
    ['G-1', 'T4-markovian', 'D-1 [e/c]']
    """
    return ([*gamma_ids] + [f"T4-{c}" for c in table4_controllers]
            + [f"{i} [{e}/{c}]" for i, e, c in ratio_runs])

REGISTRY_KEY = "sensitivity.registry"
CLAIM_PREFIX = "compare.claim_params"
"""Keys below this prefix override a claim's parameters (``claims.csv`` column params)."""
_LABEL = re.compile(r"^[A-Za-z0-9_.+-]+$")


@dataclass(frozen=True)
class Choice:
    """One entry of the registry: an unstated choice, its keys, default and alternatives."""

    id: str
    assumption: str
    keys: tuple[str, ...]
    default: object
    alternatives: tuple
    reason: str
    labels: tuple[str, ...] = ()

    @property
    def variant_names(self) -> list[str]:
        """The :attr:`Variant.name` of each alternative, in order."""
        return [Variant(self.id, label, self.assumption).name for label in self.labels]


@dataclass(frozen=True)
class Variant:
    """One alternative of one choice: the keys it sets and their value."""

    choice: str
    label: str
    assumption: str
    overrides: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        """Folder name of the variant's results (``<choice>__<label>``)."""
        return f"{self.choice}__{self.label}"


def _label(value) -> str:
    text = str(value).replace(" ", "").replace("[", "").replace("]", "").replace(",", "_")
    return text if _LABEL.match(text) else re.sub(r"[^A-Za-z0-9_.+-]", "", text) or "x"


def load_registry(path) -> list[Choice]:
    """Read ``docs/choices.yaml``; ``ConfigError`` naming the entry and field if malformed."""
    from replicate.core.io import read_yaml

    path = Path(path)
    if not path.is_file():
        raise ConfigError(REGISTRY_KEY, str(path), "an existing registry file")
    data = read_yaml(path)
    entries = data.get("choices") if isinstance(data, dict) else None
    if not isinstance(entries, list) or not entries:
        raise ConfigError(REGISTRY_KEY, str(path), "a YAML mapping with a non-empty 'choices' list")
    out, seen = [], set()
    for i, e in enumerate(entries):
        where = f"{path}: choice {i + 1}"
        missing = [k for k in ("id", "assumption", "keys", "default", "alternatives", "reason")
                   if not isinstance(e, dict) or k not in e]
        if missing:
            raise ConfigError(REGISTRY_KEY, str(path), "every choice has id, assumption, keys, "
                              "default, alternatives and reason", f"{where} lacks {missing}")
        if e["id"] in seen or not _LABEL.match(str(e["id"])):
            raise ConfigError(REGISTRY_KEY, e["id"], "a unique id of letters, digits, _.+-",
                              where)
        seen.add(e["id"])
        keys = [e["keys"]] if isinstance(e["keys"], str) else list(e["keys"])
        alts = list(e["alternatives"])
        labels = [str(x) for x in e.get("labels", [_label(a) for a in alts])]
        if not alts or len(labels) != len(alts) or len(set(labels)) != len(labels):
            raise ConfigError(REGISTRY_KEY, e["id"], "one or more alternatives with distinct "
                              "labels", where)
        if e["default"] in alts:
            raise ConfigError(f"{REGISTRY_KEY}[{e['id']}].alternatives", alts,
                              "alternatives differ from the default", where)
        out.append(Choice(str(e["id"]), str(e["assumption"]), tuple(keys), e["default"],
                          tuple(alts), str(e["reason"]).strip(), tuple(labels)))
    return out


def _parts(key: str) -> list[str]:
    """Dotted key -> parts; claim ids (``C-VIA-1``) and ``*`` are single parts."""
    return key.split(".")


def expand_key(pattern: str, cfg: dict) -> list[str]:
    """Every existing key that ``pattern`` names (``*``: every key at that level)."""
    found = [([], cfg)]
    for part in _parts(pattern):
        nxt = []
        for path, node in found:
            if not isinstance(node, dict):
                continue
            names = sorted(node) if part == "*" else [part] if part in node else []
            nxt += [(path + [n], node[n]) for n in names]
        found = nxt
    return [".".join(p) for p, _ in found]


def get(cfg: dict, key: str):
    """The value at a dotted key (``KeyError`` if absent)."""
    node = cfg
    for part in _parts(key):
        node = node[part]
    return node


def apply(cfg: dict, overrides: dict) -> dict:
    """A deep copy of ``cfg`` with each dotted key of ``overrides`` set (parents created)."""
    out = copy.deepcopy(cfg)
    for key, value in overrides.items():
        node = out
        parts = _parts(key)
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = copy.deepcopy(value)
    return out


def diff(a, b, prefix: str = "") -> dict:
    """``{dotted key: (value in a, value in b)}`` of every leaf that differs."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = {}
        for k in sorted(set(a) | set(b), key=str):
            key = f"{prefix}.{k}" if prefix else str(k)
            if k not in a and isinstance(b[k], dict):
                out.update(diff({}, b[k], key))
            elif k not in b and isinstance(a[k], dict):
                out.update(diff(a[k], {}, key))
            elif k not in a or k not in b:
                out[key] = (a.get(k), b.get(k))
            else:
                out.update(diff(a[k], b[k], key))
        return out
    return {} if a == b else {prefix: (a, b)}


def _claim_keys(key: str, claims: dict) -> list[str]:
    """Check a ``compare.claim_params.<id>.<param>[.<sub>]`` key against claims.csv."""
    parts = _parts(key)[len(_parts(CLAIM_PREFIX)):]
    if len(parts) < 2 or parts[0] not in claims:
        raise ConfigError(key, None, f"a claim id of data/reference/claims.csv then a parameter "
                          f"(claims: {sorted(claims)})")
    node = claims[parts[0]]
    for part in parts[1:]:
        if not isinstance(node, dict) or part not in node:
            raise ConfigError(key, None, f"a parameter of claim {parts[0]} "
                              f"(params: {claims[parts[0]]})")
        node = node[part]
    return [key]


def variants(registry: list[Choice], cfg: dict, claims: dict | None = None) -> list[Variant]:
    """Every variant of the registry, with its keys expanded against ``cfg``.

    ``claims`` maps claim ids to their parameters (``claims.csv``) for the claim keys.
    Raises :class:`ConfigError` for a key that names nothing in the configuration.
    """
    out = []
    for c in registry:
        keys: list[str] = []
        for pattern in c.keys:
            if pattern.startswith(CLAIM_PREFIX + "."):
                keys += _claim_keys(pattern, claims or {})
                continue
            found = expand_key(pattern, cfg)
            if not found:
                raise ConfigError(pattern, None, f"an existing configuration key (choice "
                                  f"{c.id!r} of the sensitivity registry)")
            keys += found
        for key in keys:
            current = (get(claims or {}, key[len(CLAIM_PREFIX) + 1:])
                       if key.startswith(CLAIM_PREFIX + ".") else get(cfg, key))
            if current != c.default:
                raise ConfigError(key, current, f"equal to the default {c.default!r} that the "
                                  f"sensitivity registry states for choice {c.id!r}")
        for label, value in zip(c.labels, c.alternatives, strict=True):
            out.append(Variant(c.id, label, c.assumption, {k: value for k in keys}))
    return out


def select(variant_list: list[Variant], choices) -> list[Variant]:
    """The variants of ``choices`` (config ``sensitivity.choices``: ``"all"`` or ids)."""
    if choices == "all":
        return list(variant_list)
    known = {v.choice for v in variant_list}
    unknown = [c for c in choices if c not in known]
    if unknown:
        raise ConfigError("sensitivity.choices", unknown, f"ids of the registry "
                          f"({sorted(known)})")
    return [v for v in variant_list if v.choice in set(choices)]


def check_variants(variant_list: list[Variant], cfg: dict, validate) -> None:
    """Validate every variant's configuration before any job runs.

    ``validate(cfg_variant)`` applies the schema and the semantic rules (the workflow passes
    Snakemake's ``validate`` plus :func:`replicate.config.check_config`); an error is
    re-raised as a :class:`ConfigError` that names the variant, the key and the value.
    """
    for v in variant_list:
        try:
            validate(apply(cfg, {k: val for k, val in v.overrides.items()
                                 if not k.startswith(CLAIM_PREFIX + ".")}))
        except Exception as exc:  # the schema raises its own error type
            key = next(iter(v.overrides))
            raise ConfigError(key, v.overrides[key], f"a valid configuration (sensitivity "
                              f"variant {v.name!r}): {str(exc).splitlines()[0]}") from exc
