"""The paper's numbers and claims as data: the reference tables of ``data/reference/``.

Every number the paper prints that the replication reproduces is transcribed in a CSV
table of ``data/reference`` (each row names the section, the place and the line of the
extracted text it comes from); the paper's qualitative claims are in ``claims.csv`` and the
explanations of differences in ``explanations.csv``. :data:`REFERENCE_FILES` lists every
table with its columns and rules; :func:`load_reference` reads and validates one table and
raises ``ValueError`` naming the file and the problem. The paper's numbers live only in
these tables: code that needs one reads it from here.

Examples
--------
>>> sorted(REFERENCE_FILES)[:3]
['claims.csv', 'disturbance_ratio.csv', 'explanations.csv']
>>> load_reference("table4_energy.csv", "/nonexistent")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
ValueError: /nonexistent/table4_energy.csv: reference table missing (expected columns [...])
"""

from __future__ import annotations

import csv
import json
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from replicate.core.vocabulary import CONTROLLERS, PHASES, TABLE2_CONTROLLERS

__all__ = [
    "REFERENCE_FILES",
    "ERRATA_COLUMNS",
    "PROVENANCE",
    "RefSpec",
    "load_reference",
    "load_errata",
    "check_reference_folder",
    "reference_folder",
    "paper_value",
    "split_ids",
]

PROVENANCE = ("section", "location", "text_line")
ASSUMPTION_ID = re.compile(r"^A-[A-Z][A-Z0-9]*-(\d+|\*)$")


@dataclass(frozen=True)
class RefSpec:
    """Columns of one reference table and the rules its values must follow."""

    columns: tuple[str, ...]
    numeric: tuple[str, ...] = ()
    key: tuple[str, ...] = ()
    choices: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    json_columns: tuple[str, ...] = ()


_PROV = PROVENANCE


REFERENCE_FILES: dict[str, RefSpec] = {
    "table1_parameters.csv": RefSpec(
        ("link", "m_kg", "I_kgm2", "L_m", "lc_m", "F_kgm2_per_s", *_PROV),
        numeric=("link", "m_kg", "I_kgm2", "L_m", "lc_m", "F_kgm2_per_s", "text_line"),
        key=("link",),
    ),
    "table2_gamma.csv": RefSpec(
        ("controller", "phase", "gamma", *_PROV, "quote"),
        numeric=("gamma", "text_line"),
        key=("controller", "phase"),
        choices={"controller": TABLE2_CONTROLLERS, "phase": PHASES[1:]},
    ),
    "gamma.csv": RefSpec(
        ("id", "controller", "experiment", "phase", "gamma", *_PROV, "quote"),
        numeric=("gamma", "text_line"),
        key=("id",),
        choices={"controller": CONTROLLERS, "phase": (*PHASES, "all")},
    ),
    "table3_linearization.csv": RefSpec(
        ("point_AAA", "point_APA_u", "point_APA_l", "q1_deg", "q2_deg", "q3_deg",
         "dq1_deg_s", "dq2_deg_s", "dq3_deg_s", *_PROV),
        numeric=("point_AAA", "point_APA_u", "point_APA_l", "q1_deg", "q2_deg", "q3_deg",
                 "dq1_deg_s", "dq2_deg_s", "dq3_deg_s", "text_line"),
        key=("point_AAA",),
    ),
    "table4_energy.csv": RefSpec(
        ("controller", "experiment", "figure", "energy_Nms", *_PROV, "quote"),
        numeric=("figure", "energy_Nms", "text_line"),
        key=("controller",),
        choices={"controller": CONTROLLERS},
    ),
    "disturbance_ratio.csv": RefSpec(
        ("id", "experiment", "start_s", "ratio", *_PROV, "quote"),
        numeric=("start_s", "ratio", "text_line"),
        key=("id",),
    ),
    "positions_at_fault.csv": RefSpec(
        ("id", "experiments", "t_s", "q_deg", *_PROV, "quote"),
        numeric=("t_s", "q_deg", "text_line"),
        key=("id",),
    ),
    "claims.csv": RefSpec(
        ("id", "section", "text_line", "quote", "metric", "inputs", "params", "rule",
         "assumptions"),
        numeric=("text_line",),
        key=("id",),
        json_columns=("params",),
    ),
    "explanations.csv": RefSpec(("ref_id", "explanation", "assumption_ids"), key=("ref_id",)),
}
"""Every reference table of ``data/reference``, its columns and its validation rules."""


ERRATA_COLUMNS = ("id", "location", "printed", "derived", "consequence", "evidence")


def _read_csv_rows(path: Path, columns: Sequence[str]) -> list[dict[str, str]]:
    if not path.is_file():
        raise ValueError(f"{path}: reference table missing (expected columns {list(columns)})")
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            header = reader.fieldnames or []
            rows = list(reader)
    except (csv.Error, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: not a readable CSV file ({exc})") from exc
    missing = [c for c in columns if c not in header]
    if missing:
        raise ValueError(f"{path}: missing columns {missing}; expected {list(columns)}")
    if not rows:
        raise ValueError(f"{path}: the table has no rows")
    for i, row in enumerate(rows, start=2):
        if None in row or any(v is None for v in row.values()):
            raise ValueError(f"{path}: line {i} has a different number of fields than the header")
    return rows


def load_reference(name: str, reference_dir: str | Path = "data/reference"):
    """Load and validate the reference table ``name`` (a key of :data:`REFERENCE_FILES`).

    Returns
    -------
    pandas.DataFrame
        Numeric columns as floats, JSON columns parsed, everything else as strings.

    Raises
    ------
    ValueError
        Naming the file and the problem: file missing, column missing, empty table, a
        value that is not a finite number, a duplicated key, a value outside its set,
        a malformed JSON cell.

    Examples
    --------
    >>> load_reference("table4_energy.csv", "/nonexistent")
    Traceback (most recent call last):
    ...
    ValueError: /nonexistent/table4_energy.csv: reference table missing (expected columns [...])
    """
    import pandas as pd

    if name not in REFERENCE_FILES:
        raise ValueError(f"reference table {name!r}: unknown; expected one of "
                         f"{sorted(REFERENCE_FILES)}")
    spec = REFERENCE_FILES[name]
    path = Path(reference_dir) / name
    rows = _read_csv_rows(path, spec.columns)
    df = pd.DataFrame({c: [_cell(spec, c, (row[c] or "").strip(), f"{path}: line {i}")
                           for i, row in enumerate(rows, start=2)] for c in spec.columns})
    if "text_line" in df and (df["text_line"] < 1).any():
        raise ValueError(f"{path}: column 'text_line' must hold line numbers >= 1")
    if spec.key:
        dup = df.duplicated(list(spec.key), keep=False)
        if dup.any():
            keys = df.loc[dup, list(spec.key)].drop_duplicates().to_dict("records")
            raise ValueError(f"{path}: duplicated key {list(spec.key)}: {keys}")
    if name == "claims.csv":
        _check_ids(df["assumptions"], path)
    if name == "explanations.csv":
        _check_ids(df["assumption_ids"], path)
    return df


def _cell(spec: RefSpec, column: str, raw: str, where: str):
    """One cell of a reference table: a finite number, parsed JSON or a string of its set."""
    if column in spec.numeric:
        try:
            val = float(raw)
        except ValueError:
            raise ValueError(f"{where}, column {column!r} = {raw!r} is not a number") from None
        if not math.isfinite(val):
            raise ValueError(f"{where}, column {column!r} = {raw!r} is not finite")
        return val
    if column in spec.json_columns:
        try:
            return json.loads(raw) if raw else {}
        except json.JSONDecodeError as exc:
            raise ValueError(f"{where}, column {column!r} is not valid JSON ({exc})") from None
    if column in spec.choices and raw not in spec.choices[column]:
        raise ValueError(f"{where}, column {column!r} = {raw!r}: expected one of "
                         f"{list(spec.choices[column])}")
    return raw


def split_ids(cell: str) -> list[str]:
    return [s.strip() for s in str(cell).replace(",", ";").split(";") if s.strip()]


def _check_ids(column: Iterable[str], path: Path) -> None:
    for cell in column:
        for aid in split_ids(cell):
            if not ASSUMPTION_ID.match(aid):
                raise ValueError(f"{path}: assumption id {aid!r} is malformed; expected "
                                 f"A-TOPIC-n (e.g. A-GT-1) or A-TOPIC-* ")


def load_errata(path: str | Path = "data/errata.csv"):
    """Load ``data/errata.csv`` (columns :data:`ERRATA_COLUMNS`); ValueError if malformed."""
    import pandas as pd

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: errata table missing (expected columns {list(ERRATA_COLUMNS)})")
    rows = _read_csv_rows(path, ERRATA_COLUMNS)
    df = pd.DataFrame([{c: (r[c] or "").strip() for c in ERRATA_COLUMNS} for r in rows])
    if (df["id"] == "").any() or df["id"].duplicated().any():
        raise ValueError(f"{path}: every erratum needs a unique, non-empty id")
    return df



def check_reference_folder(reference_dir) -> None:
    """Every reference table exists in ``reference_dir`` with its columns and some rows.

    Values are checked when a table is loaded (:func:`load_reference`); this cheap check
    runs before any job (``replicate.config.check_config``).
    """
    ref = Path(reference_dir)
    if not ref.is_dir():
        raise ValueError(f"{ref}: not a folder")
    for name, spec in REFERENCE_FILES.items():
        _read_csv_rows(ref / name, spec.columns)


def reference_folder(files) -> Path:
    """The one folder holding the reference tables ``files`` (ValueError otherwise)."""
    folders = {Path(f).parent for f in files}
    if len(folders) != 1:
        raise ValueError(f"--reference {list(map(str, files))}: the reference tables must be "
                         f"in one folder")
    return folders.pop()


def paper_value(name: str, reference_dir, column: str, **key) -> float:
    """One number of a reference table, selected by its key columns.

    >>> paper_value("disturbance_ratio.csv", "data/reference", "ratio",
    ...             experiment="underactuated")
    0.3
    """
    df = load_reference(name, reference_dir)
    sel = df
    for k, v in key.items():
        sel = sel[sel[k] == v]
    if len(sel) != 1:
        raise ValueError(f"{Path(reference_dir) / name}: {len(sel)} rows with {key}; "
                         f"expected exactly one")
    return float(sel[column].iloc[0])
