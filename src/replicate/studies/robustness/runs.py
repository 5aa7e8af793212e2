"""One run of Sections VI-VII (experiment x controller) on a table of sampled plants.

The entry point of the Monte Carlo study: :func:`run_batch` takes the validated
configuration, a run, its gains files, Table I and the plant table of
:func:`replicate.arm.plant.sample_plants`, builds the run's scenario exactly as the paper-figure
runs do (:func:`replicate.paper.experiments.build_simulation` with the controllers of
:func:`replicate.paper.experiments.controller_factory`), simulates every plant with the sensors and
actuators of the ``robustness`` section (:func:`replicate.simulation.batch.simulate_batch`) and
returns the per-plant metrics (:func:`replicate.studies.robustness.metrics.plant_metrics`) with the
batched result (trajectories, their percentiles).

Examples
--------
>>> import tempfile
>>> from pathlib import Path
>>> from replicate.core import io
>>> from replicate.config import load_config, merge
>>> from replicate.controllers import game_theory as gt
>>> from replicate.arm.model import nominal_parameters
>>> from replicate.arm.plant import sample_plants
>>> cfg = merge(load_config(), {"experiments": {"fully_actuated": {"t_end_s": 0.5}}})
>>> arm = nominal_parameters()
>>> path = str(Path(tempfile.mkdtemp()) / "AAA.parquet")
>>> io.write_gains(path, gt.synthesize("AAA", cfg["game_theory"]["AAA"]).gains)
>>> plants = sample_plants(cfg["robustness"], arm, n=3, seed=7)
>>> metrics, res = run_batch("fully_actuated", "game_theory", cfg, {"AAA": path}, arm,
...                          plants, engine="numpy")
>>> list(metrics.columns[:4]), len(metrics), res.percentiles("q").shape
(['plant', 'experiment', 'controller', 'diverged'], 3, (3, 101, 3))
"""

from __future__ import annotations

import math

import numpy as np

from replicate.arm.model import ArmParameters
from replicate.arm.plant import PlantBatch, coulomb_smoothing
from replicate.core import io
from replicate.core.vocabulary import RUNS
from replicate.paper.experiments import build_simulation, controller_factory
from replicate.simulation.batch import Divergence, simulate_batch
from replicate.simulation.batch_controllers import batched
from replicate.simulation.hardware import Hardware
from replicate.simulation.outcome import batch_outcomes
from replicate.studies.robustness.metrics import plant_metrics

__all__ = ["run_batch", "run_laws"]


def run_laws(sim, gains: dict[str, str]) -> list:
    """The batched law of each phase of ``sim`` with its gains file's metadata."""
    laws = []
    for ph in sim.phases:
        key = ph.name if ph.name in gains else "markov"
        meta = io.read_gains(gains[key])[1] if ph.controller is not None else None
        laws.append(batched(ph.controller, meta))
    return laws


def run_batch(name: str, controller: str, cfg: dict, gains: dict[str, str],
              arm: ArmParameters, plants, *, record: str = "metrics",
              engine: str | None = None, hardware=None):
    """Simulate run ``name``/``controller`` on every plant of the table ``plants``.

    Parameters
    ----------
    name, controller : str
        A run of :data:`replicate.core.vocabulary.RUNS`.
    cfg : dict
        The validated configuration; its ``robustness`` section gives the sensors and
        actuators, the Coulomb smoothing, the divergence limits and the settling band.
    gains : dict
        The run's gains files (:func:`replicate.core.vocabulary.run_gains`).
    arm : ArmParameters
        Table I: the controllers' nominal model (and the link lengths of the plants).
    plants : DataFrame
        A plant table (:func:`replicate.arm.plant.sample_plants`).
    record : str
        ``metrics`` or ``full`` (:data:`replicate.simulation.batch.RECORD_LEVELS`).
    engine : str, optional
        ``numba`` or ``numpy``.
    hardware : Hardware, optional
        The sensors and actuators, instead of those of the ``robustness`` section (e.g. a
        :class:`replicate.studies.robustness.grouped_io.GroupedHardware`: one I/O model per group
        of plants).

    Returns
    -------
    (DataFrame, BatchResult)
        The metrics, one row per plant (``plant, experiment, controller``, then
        :data:`replicate.core.vocabulary.ROBUSTNESS_METRICS`, the divergence columns and the task
        outcome, :data:`replicate.simulation.outcome.OUTCOME_COLUMNS`), and
        the batched result (``res.q``, ``res.tau``, ``res.percentiles(...)``).
    """
    if (name, controller) not in RUNS:
        raise ValueError(f"experiment {name!r} is not run with controller {controller!r} "
                         f"(runs: {[f'{e}/{c}' for e, c in RUNS]})")
    rob = cfg["robustness"]
    sim = build_simulation(name, cfg, controller_factory(controller, gains, arm), arm)
    batch = PlantBatch.from_table(plants, coulomb_smoothing(rob), arm)
    hw = Hardware.from_config(rob) if hardware is None else hardware
    res = simulate_batch(sim, batch, hw, Divergence.from_config(rob),
                         laws=run_laws(sim, gains), record=record, engine=engine)
    qf = np.radians(cfg["experiments"][name]["qf_deg"])
    metrics = plant_metrics(res, qf, rob["settling_band_deg"])
    for key, val in batch_outcomes(sim, res, qf,  # A-LOCK-5
                                   math.radians(rob["settling_band_deg"])).items():
        metrics[key] = val
    metrics.insert(1, "experiment", name)
    metrics.insert(2, "controller", controller)
    return metrics, res
