"""Tests of replicate.theory.transition: checking, reading and writing a transition matrix.

Every ConfigError message of the checker and the reader
(both file formats) and the write/read round trip.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from replicate.arm.fault_transition import transition_from_blocks  # a stochastic 24x24
from replicate.core.errors import ConfigError
from replicate.theory.transition import check_transition, read_transition, write_transition

KEY = "config key 'markov.transition'"


@pytest.fixture(scope="module")
def blocks():
    return transition_from_blocks()


def _write(path, text):
    path.write_text(text)
    return path


# --- check_transition: every message --------------------------------------------------------
def test_good_matrix_passes_and_is_returned_as_array(blocks):
    out = check_transition(blocks.tolist(), 24)
    assert isinstance(out, np.ndarray) and out.dtype == float
    np.testing.assert_array_equal(out, blocks)
    np.testing.assert_array_equal(check_transition([[1.0]]), [[1.0]])
    # rows summing to 1 within the tolerance (1e-9) pass
    near = blocks.copy()
    near[0, 0] += 1e-10
    check_transition(near, 24)


def test_row_sum_message(blocks):
    with pytest.raises(ConfigError, match=re.escape(
            f"{KEY} row 2 = 0.9: rule 'each row sums to 1' (entries [0.2, 0.7])")):
        check_transition([[0.5, 0.5], [0.2, 0.7]])
    bad = blocks.copy()
    bad[8, 9] += 0.01
    with pytest.raises(ConfigError, match=re.escape(
            f"{KEY} row 9 = 1.01: rule 'each row sums to 1' (24 entries)")):
        check_transition(bad, 24)
    off = blocks.copy()
    off[0, 0] += 1e-8  # beyond the tolerance
    with pytest.raises(ConfigError, match="row 1 = 1.00000001"):
        check_transition(off)


def test_entry_range_message(blocks):
    neg = blocks.copy()
    neg[3, 0], neg[3, 1] = -0.01, 0.19  # the row still sums to 1
    with pytest.raises(ConfigError, match=re.escape(
            f"{KEY} row 4, column 1 = -0.01: rule 'entries in [0, 1]'")):
        check_transition(neg, 24)
    with pytest.raises(ConfigError, match=re.escape("row 1, column 1 = 1.5: rule 'entries in")):
        check_transition([[1.5, -0.5], [0.5, 0.5]])
    with pytest.raises(ConfigError, match=re.escape("row 2, column 2 = nan: rule 'entries in")):
        check_transition([[1.0, 0.0], [0.0, np.nan]])
    with pytest.raises(ConfigError, match=re.escape("row 1, column 2 = inf")):
        check_transition([[0.0, np.inf], [0.0, 1.0]])


def test_shape_messages(blocks):
    with pytest.raises(ConfigError, match=re.escape(
            f"{KEY} = [23, 23]: rule 'a 24x24 matrix (one row and column per Markov mode)'")):
        check_transition(blocks[:23, :23], 24)
    with pytest.raises(ConfigError, match=re.escape(
            f"{KEY} = [24, 23]: rule 'a non-empty square matrix'")):
        check_transition(blocks[:, :23], 24)
    with pytest.raises(ConfigError, match=re.escape(f"{KEY} = [24, 23]: rule 'a non-empty")):
        check_transition(blocks[:, :23])  # no mode count: still square
    for empty, shape in (([], "[0]"), (np.zeros((0, 0)), "[0, 0]"), ([0.5, 0.5], "[2]")):
        with pytest.raises(ConfigError, match=re.escape(f"= {shape}: rule 'a non-empty square")):
            check_transition(empty)
    for bad in ([["a"]], [[1.0, 0.0], [1.0]]):
        with pytest.raises(ConfigError, match=re.escape(
                f"{KEY} = 'non-numeric entries': rule 'a matrix of numbers'")):
            check_transition(bad)


def test_key_is_named_and_error_is_a_value_error():
    with pytest.raises(ConfigError, match=re.escape(
            "config key 'MJLS.P' row 1 = 0.5: rule 'each row sums to 1'")) as err:
        check_transition([[0.5]], key="MJLS.P")
    assert isinstance(err.value, ValueError)
    assert err.value.key == "MJLS.P" and err.value.value == 0.5
    assert err.value.rule == "each row sums to 1"


# --- read_transition: both formats and every message ----------------------------------------
def test_from_mode_format(tmp_path):
    path = _write(tmp_path / "p.csv",
                  "# a comment line\nfrom_mode, 1, 2\n\n1,0.25,0.75\n2, 1.0, 0\n")
    np.testing.assert_array_equal(read_transition(path), [[0.25, 0.75], [1.0, 0.0]])
    np.testing.assert_array_equal(read_transition(str(path), 2), [[0.25, 0.75], [1.0, 0.0]])


def test_headerless_format(tmp_path, blocks):
    path = _write(tmp_path / "p.csv", "0.5,0.5\n0.2,0.8\n")
    np.testing.assert_array_equal(read_transition(path), [[0.5, 0.5], [0.2, 0.8]])
    np.savetxt(tmp_path / "b.csv", blocks, delimiter=",")
    np.testing.assert_allclose(read_transition(tmp_path / "b.csv", 24), blocks, atol=1e-15)


def test_read_names_the_file(tmp_path):
    missing = tmp_path / "missing.csv"
    with pytest.raises(ConfigError, match=re.escape(
            f"{KEY} = '{missing}': rule 'an existing CSV file'")):
        read_transition(missing)
    with pytest.raises(ConfigError, match="an existing CSV file"):
        read_transition(tmp_path)  # a folder is not a file
    cases = {
        "mode,1\n1,1.0\n": "a header 'from_mode,1,2,...,N'",
        "from_mode,2,1\n1,0.5,0.5\n2,0.5,0.5\n": "a header 'from_mode,1,2,...,N'",
        "from_mode,1,2,3\n1,0.5,0.5\n2,0.5,0.5\n": "a header 'from_mode,1,2,...,N'",
        "from_mode,1,2\n2,0.5,0.5\n1,0.4,0.6\n": "a from_mode column 1..N",
        "from_mode,1,2\n1,0.5,0.5\n3,0.4,0.6\n": "a from_mode column 1..N",
        "0.5,0.5\n0.5\n": "a rectangular CSV of numbers",
        "from_mode,1,2\n1,0.5,0.5\n2,0.5\n": "a rectangular CSV of numbers",
        "": "a rectangular CSV of numbers",
        "from_mode,1\n": "a rectangular CSV of numbers",
        "0.5,0.5\n0.5,x\n": "a CSV of numbers",
        "from_mode,1\nfrom_mode,1\n1,1.0\n": "a CSV of numbers",
    }
    for i, (text, rule) in enumerate(cases.items()):
        path = _write(tmp_path / f"bad{i}.csv", text)
        with pytest.raises(ConfigError, match=re.escape(f"{KEY} = '{path}': rule {rule!r}")):
            read_transition(path)
    path = _write(tmp_path / "row.csv", "0.5,0.5\n0.5,x\n")
    with pytest.raises(ConfigError, match=re.escape("(row 2: ['0.5', 'x'])")):
        read_transition(path)


def test_read_checks_the_matrix(tmp_path, blocks):
    path = tmp_path / "p.csv"
    write_transition(path, blocks)
    text = path.read_text().splitlines()
    text[5] = text[5].replace("0.27", "0.3", 1)  # row of mode 5
    path.write_text("\n".join(text) + "\n")
    with pytest.raises(ConfigError, match=re.escape(f"{KEY} row 5 = 1.03: rule 'each row")):
        read_transition(path)
    path = _write(tmp_path / "small.csv", "0.5,0.5\n0.5,0.5\n")
    read_transition(path)
    with pytest.raises(ConfigError, match=re.escape(f"{KEY} = [2, 2]: rule 'a 24x24 matrix")):
        read_transition(path, 24)
    with pytest.raises(ConfigError, match=re.escape("config key 'my.key' = [2, 2]")):
        read_transition(path, 3, key="my.key")
    path = _write(tmp_path / "neg.csv", "from_mode,1,2\n1,1.5,-0.5\n2,0.5,0.5\n")
    with pytest.raises(ConfigError, match=re.escape("row 1, column 1 = 1.5")):
        read_transition(path)


# --- write / read round trip --------------------------------------------------------------
def test_write_read_round_trip(tmp_path, blocks):
    path = tmp_path / "sub" / "p.csv"
    path.parent.mkdir()
    write_transition(path, blocks)
    lines = path.read_text().splitlines()
    assert lines[0] == "from_mode," + ",".join(str(j) for j in range(1, 25))
    assert len(lines) == 25 and lines[1].startswith("1,0.27,0.09,")
    np.testing.assert_array_equal(read_transition(path, 24), blocks)
    rng = np.random.default_rng(0)
    R = rng.uniform(size=(5, 5))
    R /= R.sum(axis=1, keepdims=True)
    write_transition(path, R)  # overwrites
    np.testing.assert_allclose(read_transition(path), R, rtol=1e-9, atol=1e-12)


def test_write_refuses_a_bad_matrix_and_writes_nothing(tmp_path):
    path = tmp_path / "p.csv"
    with pytest.raises(ConfigError, match="row 2 = 0.9"):
        write_transition(path, [[0.5, 0.5], [0.2, 0.7]])
    assert not path.exists()
    write_transition(path, [[1.0]])
    before = path.read_text()
    with pytest.raises(ConfigError, match="a non-empty square matrix"):
        write_transition(path, [[0.5, 0.5]])
    assert path.read_text() == before  # the old file is untouched
