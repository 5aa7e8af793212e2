"""Pinned regression of what each experiment does: final error, peak torque, energy and
settling time of every run of the workflow, against ``tests/data/pinned_runs.csv``.

The unit tests check each part on its own; this catches a change that moves the results
(the sign of a disturbance, a torque law, a phase switch) while every part still looks
right. The table is updated deliberately, with the reason in the commit, when the physics
changes. Tolerances: the stated reproducibility between machines
(:mod:`replicate.core.reproducibility`, A-REL-8): ``RUNS_RTOL`` relative (plus ``RUNS_ATOL``
absolute) on the continuous numbers, one control sample on the settling time (it is a
sample instant) -- not the digits of one machine.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd
import pytest

from replicate.config import load_config
from replicate.core import io
from replicate.core.reproducibility import RUNS_ATOL, RUNS_RTOL
from replicate.core.vocabulary import RUNS, trajectory_path
from replicate.paper.metrics import pinned_numbers

PINNED = Path(__file__).resolve().parents[1] / "data" / "pinned_runs.csv"
RTOL, ATOL = RUNS_RTOL, RUNS_ATOL
SETTLE_BAND_DEG = 1.0


def key_numbers(df: pd.DataFrame, qf_deg) -> dict:
    """The pinned quantities of one trajectory (:func:`replicate.paper.metrics.pinned_numbers`)."""
    return pinned_numbers(df, qf_deg, SETTLE_BAND_DEG)


def test_pinned_table_covers_every_run():
    pinned = pd.read_csv(PINNED, comment="#")
    assert list(zip(pinned["experiment"], pinned["controller"], strict=True)) == list(RUNS)


@pytest.mark.slow
@pytest.mark.parametrize("run", RUNS, ids=[f"{e}/{c}" for e, c in RUNS])
def test_run_matches_its_pinned_numbers(clean_run, run):
    experiment, controller = run
    cfg = load_config(clean_run)
    pinned = pd.read_csv(PINNED, comment="#").set_index(["experiment", "controller"])
    expected = pinned.loc[run]
    df, meta = io.read_trajectory(clean_run / trajectory_path(experiment, controller))
    got = key_numbers(df, cfg["experiments"][experiment]["qf_deg"])
    Ts = meta["Ts"]
    for name, value in got.items():
        want = float(expected[name])
        if name == "settling_time_s":
            assert math.isfinite(value) and abs(value - want) <= Ts + 1e-9, (name, value, want)
        else:
            assert value == pytest.approx(want, rel=RTOL, abs=ATOL), (name, value, want)
