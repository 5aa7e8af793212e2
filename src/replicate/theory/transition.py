"""The transition matrix of a Markov chain: checking, reading and writing.

Robot-agnostic: the arm's fault chain, the block form (37) and its generalisation, is built
in :mod:`replicate.arm.fault_transition`. One module for checking the matrix, used by the
configuration check (before any job runs) and by the Markov-jump design. Every failure is a
:class:`~replicate.core.errors.ConfigError` naming the key (``markov.transition`` unless told
otherwise), the place and the rule.

The file format is ``data/markov_transition.csv``: a header ``from_mode,1,2,...,N`` and one
row ``i, p_i1, ..., p_iN`` per origin mode (modes numbered from 1). A headerless CSV of
probabilities is accepted too.

Examples
--------
>>> check_transition([[0.9, 0.1], [0.2, 0.8]]).shape
(2, 2)
>>> check_transition([[0.5, 0.5], [0.2, 0.7]])  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
replicate.core.errors.ConfigError: config key 'markov.transition' row 2 = 0.9: rule 'each row ...
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from replicate.core.errors import ConfigError

__all__ = ["check_transition", "read_transition", "write_transition"]

KEY = "markov.transition"


def check_transition(P, n_modes: int | None = None, key: str = KEY,
                     tol: float = 1e-9, source: str | None = None) -> np.ndarray:
    """Check a transition matrix: square (``n_modes`` x ``n_modes`` when given), finite,
    entries in [0, 1], every row summing to 1 within ``tol``; return it as an array.

    ``source`` (the file it was read from) is named in the message of a failure.
    """
    try:
        return _check(P, n_modes, key, tol)
    except ConfigError as exc:
        if source is not None:
            exc.args = (f"{exc.args[0]} [in {source}]",)
        raise


def _check(P, n_modes, key, tol) -> np.ndarray:
    try:
        P = np.asarray(P, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ConfigError(key, "non-numeric entries", "a matrix of numbers", str(exc)) from exc
    if P.ndim != 2 or P.shape[0] != P.shape[1] or P.size == 0:
        raise ConfigError(key, list(P.shape), "a non-empty square matrix")
    if n_modes is not None and P.shape != (n_modes, n_modes):
        raise ConfigError(key, list(P.shape), f"a {n_modes}x{n_modes} matrix (one row and "
                          "column per Markov mode)")
    for i, row in enumerate(P):
        bad = np.flatnonzero(~np.isfinite(row) | (row < -tol) | (row > 1 + tol))
        if bad.size:
            j = int(bad[0])
            raise ConfigError(key, float(row[j]), "entries in [0, 1]",
                              where=f"row {i + 1}, column {j + 1}")
        s = float(row.sum())
        if abs(s - 1.0) > tol:
            shown = f"entries {row.tolist()}" if row.size <= 6 else f"{row.size} entries"
            raise ConfigError(key, round(s, 12), "each row sums to 1", shown,
                              where=f"row {i + 1}")
    return P


def read_transition(path, n_modes: int | None = None, key: str = KEY) -> np.ndarray:
    """Read and check a transition-matrix CSV (the ``from_mode`` format or headerless)."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(key, str(path), "an existing CSV file")
    rows, header = [], None
    with open(path, newline="") as fh:
        for line in csv.reader(fh):
            if not line or line[0].lstrip().startswith("#"):
                continue
            try:
                rows.append([float(v) for v in line])
            except ValueError:
                if rows or header is not None:
                    raise ConfigError(key, str(path), "a CSV of numbers",
                                      f"row {len(rows) + 1}: {line[:4]}") from None
                header = [h.strip() for h in line]
    if header is not None:
        n = len(header) - 1
        if header[0] != "from_mode" or header[1:] != [str(j) for j in range(1, n + 1)]:
            raise ConfigError(key, str(path), "a header 'from_mode,1,2,...,N'",
                              f"got {header[:6]}")
        labels = [r[0] for r in rows]
        if labels != list(range(1, len(rows) + 1)):
            raise ConfigError(key, str(path), "a from_mode column 1..N", f"got {labels[:6]}")
        rows = [r[1:] for r in rows]
    if not rows or len({len(r) for r in rows}) != 1:
        raise ConfigError(key, str(path), "a rectangular CSV of numbers")
    if header is not None and len(rows[0]) != len(header) - 1:
        raise ConfigError(key, str(path), "a header 'from_mode,1,2,...,N'",
                          f"the header names {len(header) - 1} modes, the rows have "
                          f"{len(rows[0])} probabilities")
    return check_transition(rows, n_modes, key, source=str(path))


def write_transition(path, P) -> None:
    """Write a checked matrix in the ``from_mode`` format read by :func:`read_transition`."""
    from replicate.core.io import atomic_write

    P = check_transition(P)
    with atomic_write(path) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["from_mode", *range(1, P.shape[0] + 1)])
        for i, row in enumerate(P):
            w.writerow([i + 1, *(f"{v:.10g}" for v in row)])
