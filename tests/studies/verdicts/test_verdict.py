"""The robust verdict rule (A-VER-4) and the numbers' ranges (A-VER-6) on synthetic tables."""

from __future__ import annotations

import math

import pandas as pd

from replicate.studies.robustness.stats import wilson as robustness_wilson
from replicate.studies.verdicts.grid import Combination
from replicate.studies.verdicts.verdict import (
    cell_class,
    number_verdicts,
    robust_verdict,
    wilson,
)


def _cells(holds, completed, q=("a", "b"), lock=("t", "u")):
    rows = [{"reading_quasi_lpv": r, "lock_rule": k, "reading_markov": "p"}
            for r in q for k in lock]
    return pd.DataFrame(rows).assign(holds=holds, completed=completed)


def test_the_interval_is_the_robustness_studys():
    for k, n in [(0, 32), (17, 32), (23, 32), (32, 32), (3, 4)]:
        assert wilson(k, n) == robustness_wilson(k, n)
    assert (cell_class(21, 32), cell_class(22, 32)) == ("mixed", "holds")  # the 1/2 bound
    assert (cell_class(11, 32), cell_class(10, 32)) == ("mixed", "fails")


def test_each_verdict_of_the_rule():
    n = [32] * 4
    assert robust_verdict(_cells([30, 31, 32, 29], n)) == "robust: holds"
    assert robust_verdict(_cells([0, 1, 2, 0], n)) == "robust: fails"
    # reading a holds under both lock rules, b under neither (one cell mixed)
    assert robust_verdict(_cells([30, 31, 2, 16], n)) == "hangs on reading_quasi_lpv (holds with a)"
    assert robust_verdict(_cells([30, 1, 31, 0], n)) == "hangs on lock_rule (holds with t)"
    # holds only in one cell: no single axis decides it
    assert robust_verdict(_cells([30, 1, 0, 0], n)) == "depends on the plant"
    assert robust_verdict(_cells([16, 15, 17, 16], n)) == "depends on the plant"
    # a cell with no completed plant counts neither way
    assert robust_verdict(_cells([30, 0, 31, 29], [32, 0, 32, 32])) == "robust: holds"
    assert robust_verdict(_cells([0, 0, 0, 0], [0] * 4)) == "not evaluated"


def test_a_numbers_range_names_the_axis_that_moves_it_most():
    combos = [Combination(r, k, "p") for r in ("a", "b") for k in ("t", "u")]
    vals = {"a+t+p": [1.0, 1.1], "a+u+p": [1.2, 1.3], "b+t+p": [5.0, 5.1],
            "b+u+p": [5.2, math.nan]}
    pn = pd.DataFrame([{"combination": c, "plant": i, "id": "T4-x", "run": "r/x", "value": v}
                       for c, vs in vals.items() for i, v in enumerate(vs)])
    out = number_verdicts(pn, combos, {"T4-x": 3.0}, (0.0, 100.0)).iloc[0]
    assert out["moved_most_by"] == "reading_quasi_lpv"
    assert (out["n"], out["completed"], out["min"], out["max"]) == (8, 7, 1.0, 5.2)
    assert bool(out["paper_inside"])
    out = number_verdicts(pn, combos, {"T4-x": 9.0}, (0.0, 100.0)).iloc[0]
    assert not bool(out["paper_inside"])


def _with_variants(grid, variants):
    """Grid cells (variant "") and variant cells at the default combination (a, t, p)."""
    rows = [{"reading_quasi_lpv": "a", "lock_rule": "t", "reading_markov": "p", "holds": h,
             "completed": 32, "variant": v, "choice": c} for v, c, h in variants]
    return pd.concat([grid.assign(variant="", choice=""), pd.DataFrame(rows)],
                     ignore_index=True)


def test_a_claim_that_flips_under_a_variant_hangs_on_its_choice():
    """Rule 4 (A-VER-4): the variants are values of their choice, beside the default cell."""
    n = [32] * 4
    holds = _cells([30, 31, 32, 29], n)
    assert robust_verdict(_with_variants(holds, [("k__5", "k", 30)])) == "robust: holds"
    assert robust_verdict(_with_variants(holds, [("k__5", "k", 1), ("k__9", "k", 31),
                                                 ("j__1", "j", 30)])) == (
        "hangs on k (holds with default, k__9)")
    fails = _cells([0, 1, 2, 0], n)
    assert robust_verdict(_with_variants(fails, [("k__5", "k", 31)])) == (
        "hangs on k (holds with k__5)")
    # a grid axis and a choice both split: both named
    split = _cells([30, 1, 31, 0], n)
    assert robust_verdict(_with_variants(split, [("k__5", "k", 0)])) == (
        "hangs on lock_rule (holds with t); hangs on k (holds with default)")
    # the grid alone depends on the plant: a choice cannot decide it
    plant = _cells([30, 1, 0, 0], n)
    assert robust_verdict(_with_variants(plant, [("k__5", "k", 0)])) == "depends on the plant"
    # a mixed variant cell does not hold (as in rule 3)
    assert robust_verdict(_with_variants(holds, [("k__5", "k", 16)])) == (
        "hangs on k (holds with default)")


def test_a_numbers_range_names_the_choice_that_moves_it_most():
    combos = [Combination(r, "t", "p") for r in ("a", "b")] + [
        Combination("a", "t", "p", "k__5", "k")]
    vals = {"a+t+p": [1.0, 1.1], "b+t+p": [1.2, 1.3], "a+t+p+k__5": [9.0, 9.1]}
    pn = pd.DataFrame([{"combination": c, "plant": i, "id": "T4-x", "run": "r/x", "value": v}
                       for c, vs in vals.items() for i, v in enumerate(vs)])
    out = number_verdicts(pn, combos, {"T4-x": 3.0}, (0.0, 100.0)).iloc[0]
    assert out["moved_most_by"] == "k"
    assert (out["n"], out["min"], out["max"]) == (6, 1.0, 9.1)
