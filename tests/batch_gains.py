"""Gains files of the three controllers for the batched-simulator tests, made in seconds.

Game theory: the configured design (closed form). Quasi-LPV: the configured designs (the
default reading's settings, ``quasi_lpv.reading``, A-QLPV-18) on a
coarse grid (L = 2, one X-N step, no certificate refinement, velocity mode ``zero``) - a
real LMI design, not the certified one, which is enough to check that the batched law
equals the single one (the law does not depend on how X_i were found). Markov:
the configured design with a loose bisection tolerance. The designs are kept in the designs
cache (tests/designs.py, keyed by their inputs and sources); the files are written once per
test session (and xdist worker) under pytest's temporary directory.
"""

from __future__ import annotations

import copy

import pytest

from replicate.arm.model import nominal_parameters
from replicate.config import load_config, merge
from replicate.controllers import game_theory as gt
from replicate.controllers import markov as mk
from replicate.core import io
from replicate.core.vocabulary import PHASES, RUNS, gains_path, run_gains
from replicate.studies.quasi_lpv_readings import readings as qr
from replicate.theory.transition import read_transition
from tests.conftest import ROOT
from tests.designs import cached_call, quasi_lpv_synthesis

__all__ = ["batch_gains", "gains_of", "short_config"]


def _write(res, path) -> str:
    io.write_gains(path, res.gains, metadata=res.file_metadata())
    return str(path)


@pytest.fixture(scope="session")
def batch_gains(tmp_path_factory) -> dict[str, str]:
    """``{gains path of the vocabulary: file}`` for every gains file of the 9 runs."""
    cfg, arm = load_config(ROOT), nominal_parameters()
    d = tmp_path_factory.mktemp("batch_gains")
    out = {}
    for ph in PHASES:
        out[gains_path("game_theory", ph)] = _write(
            gt.synthesize(ph, cfg["game_theory"][ph]), d / f"gt_{ph}.parquet")
        p = copy.deepcopy({**qr.phase_settings(cfg["quasi_lpv"], qr.default_reading(
            cfg["quasi_lpv"]), ph), "solver": cfg["quasi_lpv"]["solver"],
                           "seed": cfg["seed"], "L": 2, "xn_iterations": 1})
        p["certificate"] = {"refine": 1, "random_points": 0}
        p["velocity"] = {**p["velocity"], "mode": "zero"}  # the fewest LMIs (A-QLPV-3)
        out[gains_path("quasi_lpv", ph)] = _write(quasi_lpv_synthesis(ph, p, arm),
                                                  d / f"qlpv_{ph}.parquet")
    mcfg = {**cfg["markov"], "gamma_bisection_tol": 0.1, "riccati_tol": 1e-8}
    P = read_transition(ROOT / cfg["markov"]["transition"], mk.N_MODES)
    res = cached_call(mk.synthesize, mcfg, P, arm, modules=("replicate.controllers.markov",))
    out[gains_path("markovian")] = _write(res, d / "markov.parquet")
    return out


def gains_of(files: dict[str, str], experiment: str, controller: str) -> dict[str, str]:
    """The run's ``{phase or 'markov': file}`` (as :func:`replicate.core.vocabulary.run_gains`)."""
    return {k: files[v] for k, v in run_gains(experiment, controller).items()}


SHORT = {
    "fully_actuated": {"t_end_s": 1.5, "disturbance": {"start_s": 0.5}},
    "underactuated": {"t_end_s": 2.5, "disturbance": {"start_s": 0.3}},
    "fault_no_brakes": {"t_end_s": 2.5, "fault_time_s": 0.5, "durations_s": [1.5, 1.5, 1.5]},
    "fault_brakes": {"t_end_s": 2.5, "fault_time_s": 0.5, "brake_time_s": 0.3,
                     "durations_s": [1.5, 1.5, 1.5]},
    "markov_fault": {"t_end_s": 2.5, "fault_time_s": 1.0, "durations_s": [1.5, 1.5, 1.5]},
}
"""Shorter versions of the experiments that still pass through every event (disturbance,
fault, brakes, each phase switch) within the run."""

assert set(SHORT) == {e for e, _ in RUNS}


def short_config() -> dict:
    """The configuration with the shortened experiments of :data:`SHORT`."""
    return merge(load_config(ROOT), {"experiments": SHORT})
