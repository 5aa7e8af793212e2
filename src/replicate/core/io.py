"""Parquet input and output: tidy gain tables, trajectories, atomic writes (and YAML
reading).

Gains are stored in a *tidy long* table with the columns ``name, k, row, col, value``:
one row per matrix entry, ``k`` indexing a family (grid point, Markov mode) and 0 where
there is a single matrix; a scalar is a 1x1 entry. Every writer goes through
:func:`atomic_write`, so a failing step never leaves a half-written file.

Examples
--------
>>> import numpy as np
>>> df = gains_frame({"K": np.eye(2), "gamma": 1.9})
>>> sorted(df["name"].unique())
['K', 'gamma']
>>> matrices_from_frame(df)["K"].tolist()
[[1.0, 0.0], [0.0, 1.0]]
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = [
    "GAIN_COLUMNS",
    "TRAJECTORY_COLUMNS",
    "atomic_write",
    "gains_frame",
    "write_gains",
    "read_gains",
    "Gains",
    "load_gains",
    "matrices_from_frame",
    "write_trajectory",
    "read_trajectory",
    "write_json",
    "read_yaml",
]

GAIN_COLUMNS = ("name", "k", "row", "col", "value")
TRAJECTORY_COLUMNS = (
    "t", "q1", "q2", "q3", "dq1", "dq2", "dq3", "qd1", "qd2", "qd3",
    "dqd1", "dqd2", "dqd3", "tau1", "tau2", "tau3", "taud1", "taud2", "taud3", "phase",
)


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success.

    On an exception the temporary file is removed and ``path`` is left untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp_path, 0o666 & ~umask)  # mkstemp creates 0600; outputs get the usual mode
        os.replace(tmp_path, path)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def gains_frame(entries: Mapping[str, object]):
    """Build the tidy table from ``{name: array or list of arrays}``.

    A 2-D array is stored at ``k = 0``; a 3-D array or a list of 2-D arrays gives one
    ``k`` per leading index; scalars and 1-D arrays become 1x1 and n x 1 entries.
    """
    import pandas as pd

    rows = {c: [] for c in GAIN_COLUMNS}
    for name, value in entries.items():
        arr = np.asarray(value, dtype=float)
        if arr.ndim == 0:
            arr = arr.reshape(1, 1, 1)
        elif arr.ndim == 1:
            arr = arr.reshape(1, -1, 1)
        elif arr.ndim == 2:
            arr = arr[None]
        elif arr.ndim != 3:
            raise ValueError(f"gain {name!r}: arrays of at most 3 dimensions, got {arr.ndim}")
        kk, rr, cc = np.indices(arr.shape)
        rows["name"].extend([name] * arr.size)
        rows["k"].extend(kk.ravel().tolist())
        rows["row"].extend(rr.ravel().tolist())
        rows["col"].extend(cc.ravel().tolist())
        rows["value"].extend(arr.ravel().tolist())
    df = pd.DataFrame(rows)
    return df.astype({"name": "string", "k": "int64", "row": "int64", "col": "int64",
                      "value": "float64"})


def matrices_from_frame(df) -> dict[str, np.ndarray]:
    """Invert :func:`gains_frame`: 2-D arrays where ``k`` is only 0, else 3-D arrays."""
    out: dict[str, np.ndarray] = {}
    for name, grp in df.groupby("name", sort=True):
        nk, nr, nc = (int(grp[c].max()) + 1 for c in ("k", "row", "col"))
        arr = np.full((nk, nr, nc), np.nan)
        arr[grp["k"].to_numpy(), grp["row"].to_numpy(), grp["col"].to_numpy()] = grp[
            "value"
        ].to_numpy()
        if np.isnan(arr).any():
            raise ValueError(f"gain {name!r}: the table has missing entries")
        out[str(name)] = arr[0] if nk == 1 else arr
    return out


def _write_table(path, table, metadata: Mapping | None) -> None:
    """Write a pyarrow table atomically, ``metadata`` as JSON under ``replicate`` in the footer."""
    import pyarrow.parquet as pq

    if metadata:
        meta = dict(table.schema.metadata or {})
        meta[b"replicate"] = json.dumps(metadata, sort_keys=True, default=float).encode()
        table = table.replace_schema_metadata(meta)
    with atomic_write(path) as tmp:
        pq.write_table(table, tmp)


def write_gains(path, entries: Mapping[str, object], metadata: Mapping | None = None) -> None:
    """Write a tidy gains table atomically; ``metadata`` goes into the parquet footer."""
    import pyarrow as pa

    _write_table(path, pa.Table.from_pandas(gains_frame(entries), preserve_index=False),
                 metadata)


def _read_parquet(path, columns):
    import pyarrow.parquet as pq

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: parquet input not found")
    try:  # ParquetFile, not read_table: it does not import pyarrow.dataset (0.25 s a job)
        table = pq.ParquetFile(path).read()
    except Exception as exc:  # pyarrow raises several types for corrupt files
        raise ValueError(f"{path}: not a readable parquet file ({exc})") from exc
    missing = [c for c in columns if c not in table.column_names]
    if missing:
        raise ValueError(f"{path}: missing columns {missing}; expected {list(columns)}")
    return table


def _read_frame(path, columns):
    """``(DataFrame, footer metadata)`` of a parquet file that must hold ``columns``."""
    table = _read_parquet(path, columns)
    raw = (table.schema.metadata or {}).get(b"replicate")
    return table.to_pandas(), (json.loads(raw) if raw else {})


@dataclass(frozen=True)
class Gains:
    """One gains file as an object: the matrices and what the synthesis stored beside them.

    Every synthesis writes its :class:`~replicate.theory.result.SynthesisResult` as a gains
    file (:func:`write_gains` of ``result.entries`` with ``result.file_metadata()``);
    :func:`load_gains` gives it back as this object, so no caller re-learns the metadata keys.

    Examples
    --------
    >>> g = Gains({"K": np.eye(2)}, {"controller": "game_theory", "phase": "AAA",
    ...                              "gamma": 1.9, "synthesis": {"status": "optimal"}})
    >>> g.controller, g.phase, g.gamma, g.synthesis["status"], g["K"].shape
    ('game_theory', 'AAA', 1.9, 'optimal', (2, 2))
    """

    matrices: Mapping[str, np.ndarray]
    """Name -> array (2-D, or 3-D stacked over ``k``: grid points, Markov modes)."""
    metadata: Mapping = field(default_factory=dict)
    """The footer metadata as written (every key, including the ones below)."""
    path: str | None = None
    """The file it was read from (for messages)."""

    def __getitem__(self, name: str) -> np.ndarray:
        return self.matrices[name]

    def __contains__(self, name: str) -> bool:
        return name in self.matrices

    @property
    def controller(self) -> str | None:
        return self.metadata.get("controller")

    @property
    def phase(self) -> str | None:
        return self.metadata.get("phase")

    @property
    def gamma(self) -> float | None:
        """The certified gamma stored with the design (``None`` if the file has none)."""
        g = self.metadata.get("gamma")
        return None if g is None else float(g)

    @property
    def synthesis(self) -> dict:
        """The solver information (:class:`~replicate.theory.result.SolverInfo` as a dict)."""
        return dict(self.metadata.get("synthesis") or {})


def load_gains(path) -> Gains:
    """Read a gains table as a :class:`Gains` object. Corrupt files raise ValueError."""
    df, meta = _read_frame(path, GAIN_COLUMNS)
    if not np.all(np.isfinite(df["value"].to_numpy())):
        raise ValueError(f"{path}: gains table holds non-finite values")
    return Gains(matrices_from_frame(df), meta, str(path))


def read_gains(path) -> tuple[dict[str, np.ndarray], dict]:
    """Read a gains table: ``(matrices, metadata)`` (:func:`load_gains` as a pair)."""
    g = load_gains(path)
    return dict(g.matrices), dict(g.metadata)


def write_trajectory(path, frame, metadata: Mapping | None = None) -> None:
    """Write a trajectory table (must hold :data:`TRAJECTORY_COLUMNS`) atomically."""
    import pyarrow as pa

    missing = [c for c in TRAJECTORY_COLUMNS if c not in frame.columns]
    if missing:
        raise ValueError(f"trajectory for {path}: missing columns {missing}")
    _write_table(path, pa.Table.from_pandas(frame, preserve_index=False), metadata)


def read_trajectory(path):
    """Read a trajectory: ``(DataFrame, metadata)``; corrupt or short files raise."""
    df, meta = _read_frame(path, TRAJECTORY_COLUMNS)
    if len(df) < 2:
        raise ValueError(f"{path}: trajectory has {len(df)} rows; a run has at least 2")
    return df, meta


def write_json(path, obj) -> None:
    """Write JSON atomically (sorted keys, so reruns are byte-identical)."""
    with atomic_write(path) as tmp:
        tmp.write_text(json.dumps(obj, indent=2, sort_keys=True, default=float) + "\n")


def read_yaml(path):
    """The YAML file at ``path``, read with libyaml's safe loader where PyYAML has it (the
    pure-Python one otherwise; both give the same data): 9x faster on the 72 kB schema, which
    the workflow reads at each parse (issue 24).

    >>> import tempfile
    >>> with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as fh:
    ...     _ = fh.write("a: [1, 2.5, x]")
    >>> read_yaml(fh.name)
    {'a': [1, 2.5, 'x']}
    """
    import yaml

    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    with open(path, encoding="utf-8") as fh:
        return yaml.load(fh, Loader=loader)  # noqa: S506 (a safe loader)
