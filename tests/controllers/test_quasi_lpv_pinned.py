"""Pinned quasi-LPV gains: the stored (certified) design of each phase, made as the workflow
makes it, against ``tests/data/pinned_gains.csv`` at the stated reproducibility between
machines (``GAINS_RTOL``, A-REL-8).

The designs end in a unique selection (A-QLPV-19), so K(rho) must not depend on the BLAS
kernel: CI runs this test (marker ``solver``) a second time under
``OPENBLAS_CORETYPE=Prescott``, where the design before issue 24 moved by 2.2 %.
Regenerate the table deliberately (the reason in the commit) with::

    python tests/controllers/test_quasi_lpv_pinned.py --write
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from replicate.arm.model import nominal_parameters
from replicate.config import load_config
from replicate.controllers import quasi_lpv
from replicate.core.reproducibility import GAINS_RTOL
from replicate.core.vocabulary import PHASES
from replicate.studies.quasi_lpv_readings import readings as QR
from replicate.theory import lmi
from tests.designs import quasi_lpv_design

ROOT = Path(__file__).resolve().parents[2]
PINNED = ROOT / "tests" / "data" / "pinned_gains.csv"
HEADER = ("# K(rho) = B2' X(rho)^-1 + C2 of the stored quasi-LPV designs (default reading) at\n"
          "# the centre and the upper corner of the rho box, and gamma; written by\n"
          "# tests/controllers/test_quasi_lpv_pinned.py --write. Tolerance: GAINS_RTOL of\n"
          "# replicate.core.reproducibility relative to the largest |K| of the phase.\n")


def default_params(phase: str) -> dict:
    """The default reading's settings of ``phase``, as the workflow designs them."""
    cfg = load_config(ROOT)
    qlpv = cfg["quasi_lpv"]
    return {**QR.phase_settings(qlpv, QR.default_reading(qlpv), phase),
            "solver": qlpv["solver"], "seed": cfg["seed"]}


def pinned_rows(phase: str, design=quasi_lpv.design) -> list[dict]:
    """gamma and the entries of K at two points of the box, for ``phase`` (``design``: the
    design function, or the tests' cache of it with the same signature)."""
    d = design(phase, default_params(phase), nominal_parameters(), with_infimum=False)
    rows = [{"phase": phase, "point": "gamma", "i": 0, "j": 0, "value": d.result.gamma}]
    box = d.spec.box
    for name, rho in (("centre", box.mean(axis=1)), ("corner", box[:, 1])):
        X, _ = lmi.x_of(d.model.at(rho[None]), d.result.Xc)
        K = d.model.gain(X)[0]
        rows += [{"phase": phase, "point": name, "i": i, "j": j, "value": float(K[i, j])}
                 for i in range(K.shape[0]) for j in range(K.shape[1])]
    return rows


@pytest.mark.solver
@pytest.mark.slow
@pytest.mark.parametrize("phase", PHASES)
def test_stored_design_matches_its_pinned_gains(phase):
    want = pd.read_csv(PINNED, comment="#")
    want = want[want["phase"] == phase].reset_index(drop=True)
    # the design is made once per session for every test that checks it (tests/designs.py;
    # tests/studies/quasi_lpv_readings/test_table.py checks the same designs' poles)
    got = pd.DataFrame(pinned_rows(phase, quasi_lpv_design))
    assert list(got["point"]) == list(want["point"])
    gamma = got["point"] == "gamma"
    assert got.loc[gamma, "value"].item() == pytest.approx(want.loc[gamma, "value"].item(),
                                                           rel=GAINS_RTOL)
    scale = np.abs(want.loc[~gamma, "value"]).max()
    diff = np.abs(got.loc[~gamma, "value"].to_numpy() - want.loc[~gamma, "value"].to_numpy())
    assert diff.max() <= GAINS_RTOL * scale, (phase, diff.max() / scale)


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        raise SystemExit("usage: python tests/controllers/test_quasi_lpv_pinned.py --write")
    table = pd.DataFrame([r for p in PHASES for r in pinned_rows(p)])
    PINNED.write_text(HEADER + table.to_csv(index=False, float_format="%.12g"))
    print(f"wrote {PINNED} ({len(table)} rows)")
