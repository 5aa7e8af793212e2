"""Helpers shared by the command functions.

Standard library only: the workflow imports :func:`key_file_args` at DAG-build time.

Examples
--------
>>> json_arg('{"a": 1}', "--params")
{'a': 1}
>>> json_arg("[1]", "--params")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
replicate.core.errors.ConfigError: config key '--params' = [1]: rule 'must be a mapping'
"""

from __future__ import annotations

import argparse
import json
import shlex
from pathlib import Path

from replicate.core.checks import check_slice

__all__ = ["parser", "json_arg", "read_arm", "existing_file", "key_files", "key_file_args"]


def parser(command: str, doc: str | None) -> argparse.ArgumentParser:
    """An argument parser named after the command, its help from the docstring."""
    return argparse.ArgumentParser(prog=f"python -m replicate {command}", description=doc)


def json_arg(text: str, name: str) -> dict:
    """Parse a JSON object given on the command line (``ValueError`` otherwise)."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{name}: not valid JSON ({exc})") from None
    return check_slice(name, value)


def existing_file(path: str, what: str) -> Path:
    """``path`` as a Path; ``FileNotFoundError`` naming ``what`` if it does not exist."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{what} {str(p)!r} not found")
    return p


def key_files(items, what: str, key: str = "NAME", *, check: bool = True) -> dict[str, str]:
    """``KEY=FILE`` arguments as ``{key: file}``, in order.

    ``ValueError`` naming ``what`` for an item without ``=`` or without a key;
    ``FileNotFoundError`` naming the key for a file that does not exist (when ``check``).

    >>> key_files(["AAA=a.parquet"], "--gains", "PHASE", check=False)
    {'AAA': 'a.parquet'}
    """
    out = {}
    for item in items or []:
        name, sep, path = item.partition("=")
        if not sep or not name:
            raise ValueError(f"{what} {item!r}: expected {key}=FILE")
        out[name] = str(existing_file(path, f"{what} {name}")) if check else path
    return out


def key_file_args(files) -> str:
    """The ``KEY=FILE`` shell arguments of ``{key: file}`` (or ``(key, file)`` pairs), each
    shell-quoted: what a rule writes for a command that reads them with :func:`key_files`.

    >>> key_file_args({"paper": "a b.parquet", "toolbox": "c.parquet"})
    "'paper=a b.parquet' toolbox=c.parquet"
    >>> key_files(["paper=a b.parquet"], "--gains", check=False)
    {'paper': 'a b.parquet'}
    """
    items = files.items() if hasattr(files, "items") else files
    return " ".join(shlex.quote(f"{k}={v}") for k, v in items)


def read_arm(path: str):
    """Table I from the file the rule passes as ``--arm`` (config ``model.parameters``)."""
    from replicate.arm.model import load_parameters

    return load_parameters(existing_file(path, "arm parameter file (--arm)"))
