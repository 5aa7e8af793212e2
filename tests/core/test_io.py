"""Parquet/JSON input and output: round trips, atomic writes, corrupt and truncated input."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from replicate.core import io


def _trajectory(n: int = 5) -> pd.DataFrame:
    cols = {c: np.linspace(0.0, 1.0, n) * (i + 1) for i, c in enumerate(io.TRAJECTORY_COLUMNS)
            if c != "phase"}
    frame = pd.DataFrame(cols)
    frame["phase"] = pd.Series(["AAA"] * n, dtype="string")
    return frame


def _leftovers(folder):
    """Temporary files an atomic write could leave behind (``.<name>.*.tmp``)."""
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


# --- round trips ------------------------------------------------------------------------
def test_gains_round_trip_keeps_shapes_values_and_metadata(tmp_path):
    rng = np.random.default_rng(7)
    family = rng.normal(size=(4, 2, 3))
    entries = {"K": rng.normal(size=(3, 6)), "X": family, "gamma": 1.9,
               "v": np.array([1.0, -2.0]), "listed": [np.eye(2), 2 * np.eye(2)]}
    meta = {"solver": {"status": "optimal", "solve_time_s": 0.25}, "phase": "AAA"}
    path = tmp_path / "g.parquet"
    io.write_gains(path, entries, metadata=meta)
    got, got_meta = io.read_gains(path)
    assert got_meta == meta
    np.testing.assert_array_equal(got["K"], entries["K"])  # bit-exact (float64 on disk)
    np.testing.assert_array_equal(got["X"], family)
    assert got["gamma"].shape == (1, 1) and got["gamma"][0, 0] == 1.9
    assert got["v"].shape == (2, 1)
    assert got["listed"].shape == (2, 2, 2)
    np.testing.assert_array_equal(got["listed"][1], 2 * np.eye(2))
    assert _leftovers(tmp_path) == []


def test_same_gains_give_byte_identical_files(tmp_path):
    """Determinism of the writer: the same content is the same bytes (no time stamps)."""
    entries = {"K": np.arange(6.0).reshape(2, 3), "gamma": 2.0}
    meta = {"b": 1, "a": [1.0, 2.0]}
    io.write_gains(tmp_path / "a.parquet", entries, metadata=meta)
    io.write_gains(tmp_path / "b.parquet", entries, metadata=dict(reversed(meta.items())))
    assert (tmp_path / "a.parquet").read_bytes() == (tmp_path / "b.parquet").read_bytes()


def test_trajectory_round_trip_and_extra_columns(tmp_path):
    frame = _trajectory()
    frame["mode"] = [1.0, 1.0, 5.0, 5.0, 7.0]
    io.write_trajectory(tmp_path / "t.parquet", frame, metadata={"events": [{"t": 0.0}]})
    got, meta = io.read_trajectory(tmp_path / "t.parquet")
    pd.testing.assert_frame_equal(got, frame)
    assert meta == {"events": [{"t": 0.0}]}


def test_write_json_is_sorted_and_repeatable(tmp_path):
    io.write_json(tmp_path / "a.json", {"b": 1, "a": np.float64(0.5)})
    io.write_json(tmp_path / "b.json", {"a": 0.5, "b": 1})
    text = (tmp_path / "a.json").read_text()
    assert text == (tmp_path / "b.json").read_text()
    assert list(json.loads(text)) == ["a", "b"]


# --- atomic writes ----------------------------------------------------------------------
def test_atomic_write_failure_keeps_old_file_and_leaves_no_temp(tmp_path):
    target = tmp_path / "out.csv"
    target.write_text("old\n")
    with pytest.raises(RuntimeError, match="boom"):
        with io.atomic_write(target) as tmp:
            tmp.write_text("half of the new con")
            raise RuntimeError("boom")
    assert target.read_text() == "old\n"
    assert _leftovers(tmp_path) == []


def test_atomic_write_failure_creates_no_file(tmp_path):
    target = tmp_path / "sub" / "out.parquet"
    with pytest.raises(KeyboardInterrupt):
        with io.atomic_write(target) as tmp:
            tmp.write_bytes(b"PAR1")
            raise KeyboardInterrupt  # an interruption (SIGINT) behaves the same way
    assert not target.exists()
    assert _leftovers(target.parent) == []


def test_failing_gain_writer_writes_nothing(tmp_path):
    path = tmp_path / "g.parquet"
    with pytest.raises(ValueError, match="gain 'bad': arrays of at most 3 dimensions, got 4"):
        io.write_gains(path, {"ok": np.eye(2), "bad": np.zeros((1, 1, 1, 1))})
    assert not path.exists() and _leftovers(tmp_path) == []


def test_trajectory_without_required_columns_is_not_written(tmp_path):
    path = tmp_path / "t.parquet"
    with pytest.raises(ValueError, match=r"missing columns \['tau1'"):
        io.write_trajectory(path, _trajectory().drop(columns=["tau1", "phase"]))
    assert not path.exists() and _leftovers(tmp_path) == []


# --- corrupt, truncated, incomplete input -------------------------------------------------
@pytest.fixture()
def gains_file(tmp_path):
    path = tmp_path / "AAA.parquet"
    io.write_gains(path, {"T0": np.eye(6), "R": 3.5 * np.eye(3)}, metadata={"phase": "AAA"})
    return path


@pytest.mark.parametrize("keep", [0, 4, 0.5, -8])
def test_truncated_gains_file_raises_value_error(gains_file, keep):
    data = gains_file.read_bytes()
    n = int(len(data) * keep) if isinstance(keep, float) else (keep if keep >= 0
                                                                else len(data) + keep)
    gains_file.write_bytes(data[:n])
    with pytest.raises(ValueError, match="not a readable parquet file"):
        io.read_gains(gains_file)


def test_garbage_and_csv_in_place_of_parquet(tmp_path):
    bad = tmp_path / "g.parquet"
    bad.write_text("name,k,row,col,value\nK,0,0,0,1.0\n")
    with pytest.raises(ValueError, match=f"{bad}: not a readable parquet file"):
        io.read_gains(bad)
    with pytest.raises(ValueError, match="not a readable parquet file"):
        io.read_trajectory(bad)


def test_flipped_bytes_inside_gains_file(gains_file):
    """Corruption in the middle (data pages) is detected, not read as other numbers."""
    data = bytearray(gains_file.read_bytes())
    footer_len = int.from_bytes(data[-8:-4], "little")
    start, stop = 4, len(data) - 8 - footer_len  # row-group data between magic and footer
    for i in range(start, stop):
        data[i] ^= 0xFF
    gains_file.write_bytes(bytes(data))
    try:
        got, _ = io.read_gains(gains_file)
    except ValueError as exc:  # the preferred outcome
        assert str(gains_file) in str(exc)
    else:  # if the pages still decode, the result must not pass for the original gains
        assert not (np.array_equal(got.get("T0"), np.eye(6))
                    and np.array_equal(got.get("R"), 3.5 * np.eye(3)))


def test_missing_gains_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="parquet input not found"):
        io.read_gains(tmp_path / "nope.parquet")


def test_parquet_with_wrong_columns(tmp_path):
    path = tmp_path / "g.parquet"
    pq.write_table(pa.table({"name": ["K"], "value": [1.0]}), path)
    with pytest.raises(ValueError, match=r"missing columns \['k', 'row', 'col'\]"):
        io.read_gains(path)


def test_gains_with_hole_or_nan(tmp_path):
    df = io.gains_frame({"K": np.eye(2)})
    path = tmp_path / "hole.parquet"
    pq.write_table(pa.Table.from_pandas(df.iloc[1:], preserve_index=False), path)
    with pytest.raises(ValueError, match="gain 'K': the table has missing entries"):
        io.read_gains(path)
    df.loc[0, "value"] = np.nan
    pq.write_table(pa.Table.from_pandas(df, preserve_index=False), path)
    with pytest.raises(ValueError, match="non-finite values"):
        io.read_gains(path)


def test_truncated_and_short_trajectory(tmp_path):
    path = tmp_path / "t.parquet"
    io.write_trajectory(path, _trajectory(50))
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="not a readable parquet file"):
        io.read_trajectory(path)
    io.write_trajectory(path, _trajectory(1))
    with pytest.raises(ValueError, match="trajectory has 1 rows; a run has at least 2"):
        io.read_trajectory(path)


def test_atomic_write_gives_the_usual_file_mode(tmp_path):
    """mkstemp creates 0600 files; an output must get 0666 & ~umask like open() would."""
    import os

    umask = os.umask(0)
    os.umask(umask)
    io.write_json(tmp_path / "a.json", {"a": 1})
    assert (tmp_path / "a.json").stat().st_mode & 0o777 == 0o666 & ~umask
