"""The one Markdown table writer of the package (GitHub pipe tables).

Used by the tables (``results/tables/*.md``) and the comparison report. Columns whose
cells are all numbers are right-aligned; a cell is formatted with its column's format
spec (``formats``), ``None`` and NaN print as ``n/a``, strings are kept; ``|`` is escaped
and a line break becomes a space, so a cell never breaks the table.

Examples
--------
>>> print(markdown_table(["a", "b"], [[1, 2.5]]))
| a | b |
|---:|---:|
| 1 | 2.5 |
>>> print(markdown_table(["x"], [["p|q"]]))
| x |
|---|
| p\\|q |
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

__all__ = ["markdown_table", "format_cell"]


def format_cell(v, spec: str | None = None) -> str:
    """One cell: ``None``/NaN -> ``n/a``; floats with ``spec`` (default ``g``); else str.

    >>> format_cell(0.123456, ".3g"), format_cell(float("nan")), format_cell("APA_u")
    ('0.123', 'n/a', 'APA_u')
    """
    if v is None:
        return "n/a"
    if isinstance(v, float | np.floating):
        if math.isnan(v):
            return "n/a"
        return format(v, spec) if spec else f"{v:g}"
    if spec and isinstance(v, int | np.integer) and not isinstance(v, bool):
        return format(v, spec)
    return str(v)


def _escape(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def markdown_table(columns: Sequence[str], rows: Iterable[Sequence],
                   formats: dict | None = None) -> str:
    """A GitHub Markdown pipe table of ``rows`` under ``columns``."""
    formats = formats or {}
    rows = [list(r) for r in rows]
    for i, r in enumerate(rows):
        if len(r) != len(columns):
            raise ValueError(f"markdown_table: row {i} has {len(r)} cells; expected "
                             f"{len(columns)} ({list(columns)})")

    def numeric(j):
        return all(isinstance(r[j], int | float | np.integer | np.floating)
                   and not isinstance(r[j], bool) for r in rows)

    align = ["---:" if rows and numeric(j) else "---" for j in range(len(columns))]
    lines = ["| " + " | ".join(columns) + " |", "|" + "|".join(align) + "|"]
    for r in rows:
        cells = [_escape(format_cell(v, formats.get(c))) for c, v in zip(columns, r,
                                                                         strict=True)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
