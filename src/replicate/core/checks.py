"""The one checker of a configuration slice: a mapping with the keys it must and may have.

Every command, design and study receives its configuration as a slice of the validated
configuration (``config/schema.yaml`` fills every default), or as a JSON object on the
command line. :func:`check_slice` is the one place that tells a slice is a mapping, holds
its required keys and no key it does not know; it raises
:class:`~replicate.core.errors.ConfigError` naming the key, the value and the rule.
Standard library only.

Examples
--------
>>> check_slice("figures.style", {"width": 3.5}, required=("width",))
{'width': 3.5}
>>> check_slice("figures.style", [1], required=("width",))
Traceback (most recent call last):
...
replicate.core.errors.ConfigError: config key 'figures.style' = [1]: rule 'must be a mapping'
>>> try:
...     check_slice("quasi_lpv.AAA", {"L": 3, "x": 1}, required=("L", "gamma"),
...                 allowed=("L", "gamma"))
... except ConfigError as exc:
...     print(exc.key, exc.value, exc.rule)
quasi_lpv.AAA ['x'] keys ['L', 'gamma'] only
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from replicate.core.errors import ConfigError

__all__ = ["check_slice"]


def check_slice(key: str, value, required: Iterable[str] = (),
                allowed: Iterable[str] | None = None) -> dict:
    """Check that ``value`` is a mapping with every ``required`` key and no key outside
    ``allowed`` (``None``: any key); return it as a dict.

    Parameters
    ----------
    key : str
        Dotted configuration key of the slice (``quasi_lpv.AAA``), or the command-line
        argument it came from (``compare --params``).
    value : object
        The slice.
    required : iterable of str
        Keys it must hold.
    allowed : iterable of str, optional
        Keys it may hold; ``None`` allows any key.

    Raises
    ------
    ConfigError
        Naming the key, the offending value (the slice, or the list of bad keys) and the rule.
    """
    if not isinstance(value, Mapping):
        raise ConfigError(key, value, "must be a mapping")
    required = list(required)
    missing = [k for k in required if k not in value]
    unknown = [] if allowed is None else sorted(set(value) - set(allowed), key=str)
    if unknown or missing:
        rule = (f"keys {list(allowed)} only" if allowed is not None
                else f"holds the keys {required}")
        raise ConfigError(key, unknown or missing, rule,
                          f"unknown keys {unknown}, missing keys {missing}; the validated "
                          "configuration holds every key, with the defaults of "
                          "config/schema.yaml")
    return dict(value)
