"""A shard of the Monte Carlo study: what it simulates and evaluates on every plant.

Oracles: the single-plant simulator and the comparison's own claim and number functions on
its trajectories (the nominal plant with exact I/O must give the paper-figure run's
verdicts and values); separate batches per study (the grouped I/O must not change a plant's
run); a design made unstable on purpose (it must be flagged diverged, not crash).
"""

from __future__ import annotations

import copy
import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from replicate.arm.model import nominal_parameters
from replicate.arm.plant import sample_plants
from replicate.commands import robustness as cmd
from replicate.config import merge
from replicate.core import io
from replicate.core.vocabulary import ROBUSTNESS_KINDS, RUNS, all_gains, run_gains
from replicate.paper.claims import Context, load_claims
from replicate.paper.experiments import run_experiment
from replicate.paper.report import REFERENCE_DIR
from replicate.simulation.hardware import Hardware
from replicate.simulation.outcome import OUTCOME_COLUMNS
from replicate.studies.robustness.grouped_io import GroupedHardware
from replicate.studies.robustness.runs import run_batch
from replicate.studies.robustness.shard import (
    claim_rows,
    gains_key,
    gather,
    markov_modes,
    number_rows,
    number_specs,
    run_shard,
)
from replicate.studies.robustness.study import ITEMS, MAIN_STUDY, item_section, study_sections
from tests.batch_gains import batch_gains, gains_of, short_config  # noqa: F401 (fixture)
from tests.conftest import ROOT

ARM = nominal_parameters()
CFG = merge(short_config(), {"experiments": {"fully_actuated": {"t_end_s": 2.5}}})
"""The short runs of the batch tests; VI-A runs past 2 s, the start of the paper's
disturbance ratio (its reference row, as the report reads it)."""
CLAIMS = load_claims(REFERENCE_DIR)


def _slice(cfg: dict) -> dict:
    """The configuration slice of the shard rule."""
    return {**{k: cfg[k] for k in ("experiments", "simulation", "brakes", "plant",
                                   "robustness")},
            "compare": {k: cfg["compare"][k] for k in ("claim_params", "energy_method")}}


def test_grouped_io_gives_each_plant_its_own_studys_run(batch_gains):  # noqa: F811
    """Two studies with different I/O in one batch (GroupedHardware) equal the two studies
    in separate batches, sample by sample (noise on in one of them: its own seeds)."""
    rob_a = merge(CFG["robustness"], {"noise": {"enabled": True}})
    rob_b = item_section(CFG["robustness"], ["parametric", "coulomb"])  # exact I/O
    ta, tb = sample_plants(rob_a, ARM, 2, 9), sample_plants(rob_b, ARM, 3, 9)
    both = pd.concat([ta, tb], ignore_index=True)
    hw = GroupedHardware([(Hardware.from_config(rob_a), [0, 1]),
                          (Hardware.from_config(rob_b), [2, 3, 4])])
    run = ("fault_brakes", "quasi_lpv")
    gains = gains_of(batch_gains, *run)
    cfg_a, cfg_b = merge(CFG, {"robustness": rob_a}), merge(CFG, {"robustness": rob_b})
    _, res = run_batch(*run, cfg_a, gains, ARM, both, record="full", hardware=hw)
    _, sep_a = run_batch(*run, cfg_a, gains, ARM, ta, record="full")
    _, sep_b = run_batch(*run, cfg_b, gains, ARM, tb, record="full")
    for key in ("q", "tau", "qd"):
        np.testing.assert_array_equal(getattr(res, key)[:, :2], getattr(sep_a, key))
        np.testing.assert_array_equal(getattr(res, key)[:, 2:], getattr(sep_b, key))
    np.testing.assert_array_equal(res.extra["q_meas"][:, 2:], sep_b.extra["q_meas"])
    assert not np.array_equal(res.extra["q_meas"][:, 0], res.q[:, 0])  # quantized + noisy


def test_the_nominal_plant_gives_the_paper_figure_runs_claims_and_numbers(batch_gains):  # noqa: F811,E501
    """Every item off: the study's plant is Table I with exact I/O, so its claims and numbers
    are those of the single-plant runs evaluated by the comparison's own functions."""
    # the short runs end before they settle: a wide band lets them complete (A-LOCK-5), so
    # that their claims are evaluated
    off = merge(item_section(CFG["robustness"], []), {"study": {"item_studies": {}},
                                                      "settling_band_deg": 60.0})
    cfg = merge(CFG, {"robustness": off})
    cfg["robustness"]["study"]["item_studies"] = {}
    assert list(study_sections(cfg["robustness"])) == [MAIN_STUDY]
    table = sample_plants(off, ARM, 1, 5)
    out = run_shard(_slice(cfg), {MAIN_STUDY: table}, batch_gains, ARM, CLAIMS, band_plants=1)
    ctx = Context(gains={gains_key(p): io.read_gains(batch_gains[p]) for p in all_gains()})
    failed = {}  # A-LOCK-8: the single-plant runs that did not complete are counted apart
    for e, c in RUNS:
        frame, meta = run_experiment(e, c, cfg, gains_of(batch_gains, e, c), ARM)
        if meta["outcome"] == "completed":
            ctx.trajectories[f"{e}/{c}"] = frame
        else:
            failed[f"{e}/{c}"] = meta["outcome"]
    m = out["study_metrics"]
    assert {f"{e}/{c}": o for e, c, o in zip(m["experiment"], m["controller"], m["outcome"],
                                             strict=True) if o != "completed"} == failed
    want = pd.DataFrame(claim_rows(CLAIMS, ctx, failed, cfg["compare"], MAIN_STUDY, 0),
                        columns=out["claims"].columns)
    got = out["claims"]
    assert got["verdict"].tolist() == want["verdict"].tolist()
    assert (got["verdict"] != "not evaluated").sum() >= 12  # the short runs evaluate most
    vals = [c for c in got if c.startswith("value_")]
    np.testing.assert_allclose(got[vals].to_numpy(float), want[vals].to_numpy(float),
                               rtol=1e-9, atol=1e-9)
    nums = number_rows(number_specs(cfg["experiments"]), ctx, failed,
                       cfg["compare"]["energy_method"], MAIN_STUDY, 0)
    np.testing.assert_allclose(out["numbers"]["value"], [r[4] for r in nums], rtol=1e-9)
    assert not out["study_metrics"]["diverged"].any()


def test_the_markov_mode_is_the_one_the_law_used(batch_gains):  # noqa: F811
    run = ("markov_fault", "markovian")
    gains = gains_of(batch_gains, *run)
    off = item_section(CFG["robustness"], [])
    cfg = merge(CFG, {"robustness": off})
    _, res = run_batch(*run, cfg, gains, ARM, sample_plants(off, ARM, 1, 1), record="full")
    single = run_experiment(*run, cfg, gains, ARM)[0]
    boundary = io.read_gains(gains["markov"])[1]["area_boundary_deg"]
    np.testing.assert_array_equal(markov_modes(res, 0, boundary), single["mode"])
    assert len(set(single["mode"])) > 2  # the chain moves: the check is not vacuous


def test_the_markov_mode_follows_the_measured_positions(batch_gains):  # noqa: F811
    """A coarse encoder (1 deg per count), exact velocity, no delay: the commanded torque of
    every sample is ``(F - K)[mode] x(q_meas)`` with the mode of :func:`markov_modes`, and
    that mode differs from the one of the true positions at some samples."""
    run = ("markov_fault", "markovian")
    gains = gains_of(batch_gains, *run)
    rob = merge(item_section(CFG["robustness"], ["encoder"]), {"encoder": {"counts_per_rev":
                                                                          360}})
    _, res = run_batch(*run, merge(CFG, {"robustness": rob}), gains, ARM,
                       sample_plants(rob, ARM, 1, 1), record="full")
    mats, meta = io.read_gains(gains["markov"])
    modes = markov_modes(res, 0, meta["area_boundary_deg"]).astype(int)
    qm, q, ex = res.extra["q_meas"][:, 0], res.q[:, 0], res.extra
    x = np.concatenate((qm - res.qd[:, 0], ex["dq"][:, 0] - ex["dqd"][:, 0]), axis=1)
    total = (mats["F"] - mats["K"])[modes - 1]
    tau = np.einsum("kij,kj->ki", total, x)
    np.testing.assert_allclose(ex["tau_cmd"][:, 0, [0, 2]], tau[:, [0, 2]], atol=1e-12)
    assert not np.array_equal(q, qm)
    res.extra["q_meas"] = res.q  # the true positions would give another mode somewhere
    assert (markov_modes(res, 0, meta["area_boundary_deg"]) != modes).any()


# ------------------------------------------------------------------ through the commands
@pytest.fixture(scope="module")
def unstable_study(batch_gains, tmp_path_factory):  # noqa: F811
    """The study's commands (as the rules call them) on 3 plants, with the game-theory AAA
    design's R negated (positive feedback: the fully actuated run diverges)."""
    d = tmp_path_factory.mktemp("unstable")
    files = {}
    for p in all_gains():
        files[p] = str(d / p)
        Path(files[p]).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(batch_gains[p], files[p])
    bad = next(p for p in all_gains() if gains_key(p) == "game_theory/AAA")
    mats, meta = io.read_gains(files[bad])
    io.write_gains(files[bad], {**mats, "R": -mats["R"]}, meta)
    rob = merge(copy.deepcopy(CFG["robustness"]),
                {"study": {"plants": 3, "shard_size": 3, "item_plants": 2}})
    cfg = merge(CFG, {"robustness": rob})
    items = [f"{n}={d / n}.parquet" for n in rob["study"]["item_studies"]]
    arm = str(ROOT / "data" / "uarm2_parameters.csv")
    assert cmd.plants(["--params", json.dumps(rob), "--arm", arm,
                       "--out", str(d / "plants.parquet"), "--items", *items]) == 0
    shard = {k: str(d / f"shard_{k}.parquet") for k in ROBUSTNESS_KINDS}
    argv = ["--params", json.dumps(_slice(cfg)), "--scatteritem", "1-of-1",
            "--plants", str(d / "plants.parquet"), "--items", *items,
            "--gains", *files.values(), "--arm", arm,
            "--reference", str(REFERENCE_DIR / "claims.csv")]
    argv += [a for k, v in shard.items() for a in (f"--{k.replace('_', '-')}", v)]
    assert cmd.shard(argv) == 0
    out = {k: str(d / f"{k}.parquet") for k in ROBUSTNESS_KINDS}
    argv = ["--params", json.dumps(rob), "--metrics", str(d / "metrics.parquet")]
    for k in ROBUSTNESS_KINDS:
        argv += [f"--{k.replace('_', '-')}-in", shard[k], f"--{k.replace('_', '-')}", out[k]]
    assert cmd.gather(argv) == 0
    return {k: pd.read_parquet(v) for k, v in {**out, "metrics": d / "metrics.parquet",
                                                **{f"shard_{k}": shard[k] for k in shard},
                                                "shard": shard["study_metrics"]}.items()}


def test_an_unstable_gain_is_flagged_diverged_by_the_study_not_crashed(unstable_study):
    sm = unstable_study["study_metrics"]
    bad = sm[(sm["experiment"] == "fully_actuated") & (sm["controller"] == "game_theory")]
    assert len(bad) == 3 + 2 + 2 + 1 and bad["diverged"].all()  # every study, every plant
    assert ((bad["diverged_time_s"] > 0) & (bad["diverged_time_s"] <= 2.5)).all()
    assert bad["diverged_joint"].isin([1, 2, 3]).all() and (bad["diverged_reason"] != "").all()
    assert bad["final_error_deg"].isna().all()
    others = sm[(sm["experiment"] != "fully_actuated") | (sm["controller"] != "game_theory")]
    assert others["final_error_deg"].notna().sum() > 0.5 * len(others)
    # the contract table: those rows diverged with NaN metrics, nothing silently NaN
    m = unstable_study["metrics"]
    rows = m[(m["experiment"] == "fully_actuated") & (m["controller"] == "game_theory")]
    assert rows["diverged"].all() and rows["energy_Nms"].isna().all()
    assert m.loc[~m["diverged"], "energy_Nms"].notna().all()
    # every claim on that run is not evaluated on every plant, and says why
    cl = unstable_study["claims"]
    via = cl[cl["claim"].isin(["C-VIA-1", "C-VIA-2"])]
    assert (via["verdict"] == "not evaluated").all()
    named = via["problem"].str.fullmatch(
        r"fully_actuated/(game_theory|quasi_lpv) (diverged|never_locked|off_target)")
    assert named.all() and (via["problem"] == "fully_actuated/game_theory diverged").any()
    num = unstable_study["numbers"]
    dr = num[(num["id"] == "DR-VI-A") & (num["run"] == "fully_actuated/game_theory")]
    assert dr["value"].isna().all()


def test_the_contract_table_has_exactly_its_columns(unstable_study):
    m = unstable_study["metrics"]
    assert list(m.columns) == ["plant", "experiment", "controller", "diverged",
                               "final_error_deg", "rms_error_deg", "settling_time_s",
                               "energy_Nms", "max_torque_Nm", "max_torque_rate_Nm_s",
                               "saturated_s", "outside_box_s", *OUTCOME_COLUMNS]
    assert len(m) == 3 * len(RUNS) and m["plant"].tolist() == sorted(m["plant"])
    assert not set(ITEMS) & set(m.columns)


def test_gather_refuses_a_missing_or_repeated_plant(unstable_study):
    rob = merge(copy.deepcopy(CFG["robustness"]),
                {"study": {"plants": 3, "shard_size": 3, "item_plants": 2}})
    parts = {k: [unstable_study[k]] for k in ROBUSTNESS_KINDS}
    parts["study_metrics"] = [unstable_study["shard"].iloc[1:]]
    with pytest.raises(ValueError, match="study 'all'.*missing"):
        gather(parts, rob)
    parts["study_metrics"] = [unstable_study["shard"]] * 2  # a shard gathered twice
    with pytest.raises(ValueError, match="duplicated: True"):
        gather(parts, rob)
    one = run_gains("fully_actuated", "game_theory")
    assert one  # the run of the broken design is a run of the study


def test_gather_gives_plant_order_whatever_the_shard_order(unstable_study):
    """The shard of plants 0-1 and the shard of plant 2, gathered in reverse order, give
    the tables of the one shard (the order is the plants', not the shards')."""
    rob = merge(copy.deepcopy(CFG["robustness"]),
                {"study": {"plants": 3, "shard_size": 3, "item_plants": 2}})
    parts = {}
    for k in ROBUSTNESS_KINDS:
        raw = unstable_study[f"shard_{k}"]
        parts[k] = [raw[raw["plant"] >= 2], raw[raw["plant"] < 2]]
    out = gather(parts, rob)
    for k in (*ROBUSTNESS_KINDS, "metrics"):
        pd.testing.assert_frame_equal(out[k], unstable_study[k], obj=k)
