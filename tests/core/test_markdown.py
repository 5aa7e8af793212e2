"""Tests of replicate.core.markdown.markdown_table, the one Markdown writer of the tables and
the comparison report."""

from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd
import pytest

from replicate.core.markdown import format_cell, markdown_table


def _cells(line: str) -> list[str]:
    """The cells of one table line, split on unescaped pipes."""
    assert line.startswith("| ") and line.endswith(" |"), line
    return [c.strip() for c in re.split(r"(?<!\\)\|", line[1:-1])]


def test_header_alignment_row_and_cells():
    text = markdown_table(["name", "n", "x"], [["a", 1, 0.5], ["b", 22, 1.25]])
    lines = text.split("\n")
    assert lines == ["| name | n | x |", "|---|---:|---:|", "| a | 1 | 0.5 |",
                     "| b | 22 | 1.25 |"]
    assert not text.endswith("\n")


def test_numeric_columns_are_right_aligned_others_left():
    rows = [[1, np.float64(2.5), np.int64(3), "4", True, None, math.nan],
            [2, 3.5, np.int32(4), "5", False, None, 1.0]]
    cols = ["int", "float", "np_int", "text", "bool", "none", "nan"]
    align = markdown_table(cols, rows).split("\n")[1]
    # numbers (Python or numpy, NaN included) right; strings, booleans and None left
    assert align == "|---:|---:|---:|---|---|---|---:|"
    # one non-number makes the column left-aligned
    assert markdown_table(["m"], [[1.0], ["x"]]).split("\n")[1] == "|---|"
    # no rows: a header and a left-aligned rule only
    assert markdown_table(["a", "b"], []) == "| a | b |\n|---|---|"


def test_formats_apply_per_column():
    rows = [[1, 0.123456, 1234.5678, 2.0], [12, 1.0, 0.5, 3.0]]
    text = markdown_table(["link", "x", "y", "z"], rows,
                          formats={"link": "d", "x": ".3g", "y": ".2f"})
    assert [_cells(line) for line in text.split("\n")[2:]] == [
        ["1", "0.123", "1234.57", "2"], ["12", "1", "0.50", "3"]]
    # an integer with a float format is formatted too; without a format floats use 'g'
    assert _cells(markdown_table(["v"], [[3]], {"v": ".2f"}).split("\n")[2]) == ["3.00"]
    assert _cells(markdown_table(["v"], [[1e-7]]).split("\n")[2]) == ["1e-07"]


def test_none_and_nan_print_as_n_a():
    text = markdown_table(["a", "b", "c"], [[None, math.nan, np.float32("nan")]],
                          formats={"b": ".3f"})
    assert _cells(text.split("\n")[2]) == ["n/a", "n/a", "n/a"]
    assert format_cell(None, ".2f") == "n/a"
    assert format_cell(float("nan"), ".2f") == "n/a"


def test_pipes_and_newlines_are_escaped():
    text = markdown_table(["quantity", "note"],
                          [["peak |tau_d| / |tau|", "first line\nsecond line"]])
    lines = text.split("\n")
    assert len(lines) == 3  # the newline did not break the row
    assert lines[2] == "| peak \\|tau_d\\| / \\|tau\\| | first line second line |"
    assert _cells(lines[2]) == ["peak \\|tau_d\\| / \\|tau\\|", "first line second line"]
    # every row has as many cells as the header
    assert len(_cells(lines[0])) == len(_cells(lines[2])) == 2


def test_format_cell():
    assert format_cell(0.123456, ".3g") == "0.123"
    assert format_cell(np.float64(2.0)) == "2"
    assert format_cell("APA_u", ".3g") == "APA_u"  # strings are kept
    assert format_cell(True, "d") == "True"  # a bool is not an integer here
    assert format_cell(np.int64(7), "03d") == "007"
    assert format_cell((1, 2)) == "(1, 2)"


def test_rows_must_match_the_columns():
    for bad in ([1], [1, 2, 3]):  # too short or too long: a ValueError naming the row
        with pytest.raises(ValueError, match=r"row 1 has \d cells; expected 2"):
            markdown_table(["a", "b"], [[0, 0], bad])


def test_dataframe_rows_as_the_tables_write_them():
    df = pd.DataFrame({"controller": ["markovian", "quasi_lpv"], "energy_Nms": [1.5, 8.1],
                       "paper_energy_Nms": [0.39, math.nan]})
    text = markdown_table(list(df.columns), df.itertuples(index=False),
                          {"energy_Nms": ".4g", "paper_energy_Nms": ".2f"})
    assert text.split("\n") == ["| controller | energy_Nms | paper_energy_Nms |",
                                "|---|---:|---:|",
                                "| markovian | 1.5 | 0.39 |",
                                "| quasi_lpv | 8.1 | n/a |"]
