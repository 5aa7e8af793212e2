"""The L2-gain check in the complete workflow run (shared fixture ``clean_run``)."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from replicate.core import vocabulary as V
from replicate.studies.l2gain.report import COLUMNS


@pytest.mark.slow
def test_table_has_one_row_per_design_with_the_contract_columns(clean_run):
    df = pd.read_csv(clean_run / V.L2GAIN_TABLE[0])
    assert list(df.columns) == list(COLUMNS)
    rows = {(c, p, v) for c, p, v, _ in V.l2gain_designs()}
    assert set(zip(df["controller"], df["phase"], df["variant"], strict=True)) == rows
    assert len(df) == len(rows)
    assert ((df["ratio"] - df["gamma_empirical"] / df["gamma_certified"]).abs() < 1e-6).all()
    assert (df["violated"] == (df["gamma_empirical"] > df["gamma_certified"])).all()
    assert set(df["controller"]) <= set(V.CONTROLLERS)


@pytest.mark.slow
def test_every_design_has_its_record_and_worst_disturbance(clean_run):
    for c, p, v, _ in V.l2gain_designs():
        rec = json.loads((clean_run / V.l2gain_path(c, v, p, "json")).read_text())
        worst = pd.read_parquet(clean_run / V.l2gain_path(c, v, p, "worst"))
        assert "t" in worst.columns and any(col.startswith("w") for col in worst.columns)
        assert rec["gamma_empirical"] > 0
        if rec["violated"]:  # a violated certificate always says why, when it is known
            assert rec["reason"]
        if v != V.L2GAIN_MJLS:
            assert rec["amplitude_range_Nm"][0] < rec["amplitude_range_Nm"][1]
        else:  # deterministic w: a lower bound of the exact norm, itself <= gamma
            assert rec["gamma_empirical"] <= rec["gamma_exact"] * (1 + 1e-6)
            assert rec["gamma_exact"] <= rec["gamma_certified"] * (1 + 1e-6)


@pytest.mark.slow
def test_report_holds_the_section_and_the_figure_exists(clean_run):
    report = (clean_run / V.COMPARISON).read_text()
    assert "L2 gains checked on the nonlinear arm" in report
    assert "Violated certificates:" in report
    for path in V.L2GAIN_FIGURE:
        assert (clean_run / path).stat().st_size > 0
