"""A cell of the verdicts grid against the robustness study, and a two-cell grid through
to the summary (issue 21). Short runs (tests.batch_gains.SHORT) on four plants."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from replicate.arm.model import nominal_parameters
from replicate.arm.plant import sample_plants
from replicate.commands import verdicts as cmd
from replicate.commands.verdicts import (
    evaluate_cell,
    gains_matrices,
    run_set_gains,
    simulate_run_set,
)
from replicate.config import merge
from replicate.core.vocabulary import all_gains
from replicate.paper.claims import load_claims
from replicate.paper.report import REFERENCE_DIR
from replicate.studies.robustness.shard import run_shard
from replicate.studies.robustness.stats import wilson
from replicate.studies.robustness.study import MAIN_STUDY
from replicate.studies.sensitivity import registry as S
from replicate.studies.verdicts import grid as G
from replicate.studies.verdicts.cells import TABLE_COLUMNS, claim_table
from replicate.studies.verdicts.verdict import claim_verdicts
from replicate.studies.verdicts.verdict import wilson as verdict_wilson
from tests.batch_gains import batch_gains, short_config  # noqa: F401 (fixture)

ARM = nominal_parameters()
N = 4
CFG = merge(short_config(), {
    "experiments": {"fully_actuated": {"t_end_s": 2.5}},
    # the short runs end before they settle: a wide band lets most complete (A-LOCK-5)
    "robustness": {"settling_band_deg": 60.0, "study": {"item_studies": {}}},
    # the default readings: their designs are the vocabulary's files (tests.batch_gains)
    "verdicts": {"plants": N, "quasi_lpv_readings": [short_config()["quasi_lpv"]["reading"]],
                 "lock_rules": ["tolerance", "timeout"],
                 "markov_readings": [short_config()["markov"]["reading"]]}})
CFG["robustness"]["study"]["item_studies"] = {}
CLAIMS = load_claims(REFERENCE_DIR)
COMPARE = {k: CFG["compare"][k] for k in ("claim_params", "energy_method")}


def _files(files: dict, cfg: dict, rs) -> dict:
    """The run set's gains under the test's files (the default readings' vocabulary paths)."""
    return {k: files[p] for k, p in run_set_gains(cfg, rs).items()}


@pytest.fixture(scope="module")
def grid(batch_gains):  # noqa: F811
    """Every run set of the two-cell grid on the four plants, and each cell's plant rows."""
    plants = sample_plants(CFG["robustness"], ARM, N, int(CFG["robustness"]["study"]["seed"]))
    boundary = float(CFG["markov"]["area_boundary_deg"])
    sets = {rs.name: simulate_run_set(CFG, rs, _files(batch_gains, CFG, rs), ARM, plants,
                                      boundary_deg=boundary)
            for rs in G.run_sets(CFG)}
    gains = gains_matrices({p: batch_gains[p] for p in all_gains()})
    cells = {}
    for comb in G.combinations(CFG):
        runs = {k: sets[rs.name] for k, rs in G.cell_run_sets(CFG, comb).items()}
        cells[comb.name] = evaluate_cell(comb, runs, gains, CLAIMS, COMPARE,
                                         CFG["experiments"])
    return plants, sets, cells


def test_the_default_cell_equals_the_robustness_study(grid, batch_gains):  # noqa: F811
    plants, sets, cells = grid
    comb = G.default_combination(CFG)
    assert comb.name in cells
    cfg = {**{k: CFG[k] for k in ("experiments", "simulation", "brakes", "plant",
                                  "robustness")}, "compare": COMPARE}
    rob = run_shard(cfg, {MAIN_STUDY: plants}, batch_gains, ARM, CLAIMS, band_plants=0)
    got_c, got_n = cells[comb.name]
    want = rob["claims"]
    assert len(got_c) == len(want) == N * len(CLAIMS)
    for col in ("plant", "claim", "verdict", "problem"):
        assert got_c[col].tolist() == want[col].tolist(), col
    vals = [f"value_{k}" for k in (1, 2, 3)]
    np.testing.assert_allclose(got_c[vals].to_numpy(float), want[vals].to_numpy(float),
                               rtol=1e-12, atol=0, equal_nan=True)
    np.testing.assert_allclose(got_n["value"], rob["numbers"]["value"], rtol=1e-12,
                               equal_nan=True)
    sm = rob["study_metrics"]
    for (e, c), rs in G.cell_run_sets(CFG, comb).items():
        m = sm[(sm["experiment"] == e) & (sm["controller"] == c)]
        assert sets[rs.name][0]["outcome"].tolist() == m["outcome"].tolist()
    assert (got_c["verdict"] != "not evaluated").sum() >= 20  # most claims are evaluated


def _by_hand(holds: int, n: int) -> str:
    """Cell class on at most four plants: the Wilson lower bound exceeds 1/2 only at 4 of 4,
    the upper bound is below 1/2 only at 0 of 4 (checked here)."""
    if n == 0:
        return "not evaluated"
    lo, hi = wilson(holds, n)
    assert verdict_wilson(holds, n) == (lo, hi)  # the study's interval is the robustness one
    assert (lo > 0.5) == (n == 4 and holds == 4) and (hi < 0.5) == (n == 4 and holds == 0)
    return "holds" if (n, holds) == (4, 4) else "fails" if (n, holds) == (4, 0) else "mixed"


def test_a_two_cell_grid_reaches_the_summary_with_the_verdicts_by_hand(grid, tmp_path):
    _, _, cells = grid
    combos = G.combinations(CFG)
    assert [c.lock_rule for c in combos] == ["tolerance", "timeout"]
    files = {}
    for kind, k in (("claims", 0), ("numbers", 1)):
        files[kind] = str(tmp_path / f"{kind}.parquet")
        pd.concat([cells[c.name][k] for c in combos]).to_parquet(files[kind])
    params = {**{k: CFG[k] for k in ("verdicts", "quasi_lpv", "markov", "experiments")},
              "compare": COMPARE, "robustness": {"summary": CFG["robustness"]["summary"]}}
    out = {k: str(tmp_path / f) for k, f in (("table", "table.parquet"),
                                               ("plant-claims", "pc.parquet"),
                                               ("plant-numbers", "pn.parquet"),
                                               ("csv", "summary.csv"), ("md", "summary.md"),
                                               ("section", "section.md"))}
    argv = ["--params", json.dumps(params), "--claims-in", files["claims"], "--numbers-in",
            files["numbers"], "--reference", str(REFERENCE_DIR / "claims.csv")]
    argv += [x for k, v in out.items() for x in (f"--{k}", v)]
    assert cmd.summary(argv) == 0
    table = pd.read_parquet(out["table"])
    assert list(table.columns[:11]) == list(TABLE_COLUMNS[:11])
    assert len(table) == len(CLAIMS) * 2
    summary = pd.read_csv(out["csv"]).set_index("item")
    pc = pd.concat([cells[c.name][0] for c in combos])
    for claim in CLAIMS["id"]:
        cls = {}
        for c in combos:
            g = pc[(pc["claim"] == claim) & (pc["combination"] == c.name)]
            ev = g[g["verdict"] != "not evaluated"]
            cls[c.lock_rule] = _by_hand(int((ev["verdict"] == "supported").sum()), len(ev))
        ev = {k: v for k, v in cls.items() if v != "not evaluated"}
        if not ev:
            want = "not evaluated"
        elif set(ev.values()) == {"holds"}:
            want = "robust: holds"
        elif set(ev.values()) == {"fails"}:
            want = "robust: fails"
        elif "holds" in ev.values() and len(ev) == 2:  # one lock rule holds, the other not
            rule = next(k for k, v in ev.items() if v == "holds")
            want = f"hangs on lock_rule (holds with {rule})"
        else:
            want = "depends on the plant"
        assert summary.loc[claim, "robust_verdict"] == want, (claim, cls)
    text = open(out["section"], encoding="utf-8").read()
    assert text.startswith("## Verdicts over our own choices")
    assert "C-VIB-1" in text and "no flip choice is listed" in text
    cv = claim_verdicts(claim_table(pc, combos))
    assert cv["robust_verdict"].tolist() == summary.loc[CLAIMS["id"], "robust_verdict"].tolist()
    png, pdf = tmp_path / "h.png", tmp_path / "h.pdf"
    style = json.dumps({**CFG["figures"]["style"], "dpi": 40})
    assert cmd.plot(["--table", out["table"], "--summary", out["csv"], "--style", style,
                     "--pdf", str(pdf), "--png", str(png)]) == 0
    assert png.stat().st_size > 0


def test_evaluation_shards_give_the_rows_of_one_job(grid, batch_gains, tmp_path,  # noqa: F811
                                                   monkeypatch):
    """verdicts-evaluate on shards of 2 plants reads only its plants' rows and gives the
    rows of the whole grid on one shard of 4 (A-VER-3)."""
    import shutil

    _, sets, cells = grid
    monkeypatch.chdir(tmp_path)
    for p in all_gains():  # the cells' designs at the vocabulary's paths
        (tmp_path / p).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(batch_gains[p], tmp_path / p)
    runs = []
    for name, (m, t) in sets.items():
        files = [tmp_path / G.runset_path(name, k) for k in ("metrics", "trajectories")]
        files[0].parent.mkdir(parents=True, exist_ok=True)
        m.to_parquet(files[0])
        t.to_parquet(files[1])
        runs.append(f"{name}={files[0]},{files[1]}")
    reading = CFG["verdicts"]["quasi_lpv_readings"][0]
    got = []
    for size in (4, 2):
        ver = {**CFG["verdicts"], "shard_size": size}
        params = json.dumps({**{k: CFG[k] for k in ("quasi_lpv", "markov", "experiments")},
                             "verdicts": ver, "compare": COMPARE})
        parts = []
        for shard in G.shards(ver):
            out = [str(tmp_path / f"{size}_{shard}.{k}.parquet") for k in ("c", "n")]
            assert cmd.evaluate(["--params", params, "--reading", reading, "--shard", shard,
                                 "--runs", *runs, "--gains", *all_gains(), "--reference",
                                 str(REFERENCE_DIR / "claims.csv"), "--claims", out[0],
                                 "--numbers", out[1]]) == 0
            part = pd.read_parquet(out[0])
            assert set(part["plant"]) == set(range(*G.shard_plants(ver, shard)))
            parts.append(part)
        got.append(pd.concat(parts).sort_values(["combination", "plant"], kind="stable")
                   .reset_index(drop=True))
    assert len(G.shards({**CFG["verdicts"], "shard_size": 2})) == 2
    pd.testing.assert_frame_equal(got[0], got[1])
    want = (pd.concat([cells[c.name][0] for c in G.combinations(CFG)])
            .sort_values(["combination", "plant"], kind="stable").reset_index(drop=True))
    pd.testing.assert_frame_equal(got[0][want.columns], want)


def test_a_variant_cell_is_evaluated_under_its_configuration(grid, batch_gains,  # noqa: F811
                                                             tmp_path, monkeypatch):
    """The cell of a claim-parameter variant (it changes no run: it reads the default
    combination's run sets) through verdicts-evaluate --variant and verdicts-summary: its row
    of the table carries the variant, its claims the variant's parameters (A-VER-2)."""
    _, sets, cells = grid
    monkeypatch.chdir(tmp_path)
    overrides = {"compare.claim_params.C-VIA-1.band_deg": 0.25}
    vcfg = S.apply(CFG, overrides)
    base = G.default_combination(CFG)
    comb = G.variant_combinations(CFG, [("claim_VIA1_band__0.25", "claim_VIA1_band")])[0]
    runs = []
    for (e, c), rs in G.cell_run_sets(CFG, comb, ()).items():
        m, t = sets[rs.name]
        files = [tmp_path / f"{e}_{c}.{k}.parquet" for k in ("m", "t")]
        m.to_parquet(files[0])
        t.to_parquet(files[1])
        runs.append(f"{rs.name}={files[0]},{files[1]}")
    cell = {**{k: getattr(comb, k) for k in (*G.AXES, "variant", "choice")}, "changed": []}
    compare = {k: vcfg["compare"][k] for k in ("claim_params", "energy_method")}
    params = {**{k: vcfg[k] for k in ("verdicts", "quasi_lpv", "markov", "experiments")},
              "compare": compare, "cell": cell}
    out = [str(tmp_path / f"v.{k}.parquet") for k in ("c", "n")]
    gains = [f"{p}={batch_gains[p]}" for p in all_gains()]
    assert cmd.evaluate(["--params", json.dumps(params), "--variant", comb.variant,
                         "--shard", "1-of-1", "--runs", *runs, "--gains", *batch_gains.values(),
                         "--cell-gains", *gains, "--reference",
                         str(REFERENCE_DIR / "claims.csv"), "--claims", out[0],
                         "--numbers", out[1]]) == 0
    got = pd.read_parquet(out[0])
    assert set(got["combination"]) == {f"{base.name}+claim_VIA1_band__0.25"}
    want, _ = evaluate_cell(comb, {k: sets[rs.name] for k, rs in G.cell_run_sets(
        CFG, base).items()}, gains_matrices({p: batch_gains[p] for p in all_gains()}), CLAIMS,
        compare, CFG["experiments"])
    pd.testing.assert_frame_equal(got, want)
    default = cells[base.name][0]
    other = ~got["claim"].eq("C-VIA-1").to_numpy()
    assert got["verdict"].to_numpy()[other].tolist() == default["verdict"].to_numpy()[
        other].tolist()  # only C-VIA-1 reads the band
    # the summary: the grid's two cells and the variant's, the variant as its column
    files = {}
    for kind, k in (("claims", 0), ("numbers", 1)):
        files[kind] = str(tmp_path / f"{kind}.parquet")
        pd.concat([cells[c.name][k] for c in G.combinations(CFG)]).to_parquet(files[kind])
    s_params = {**{k: CFG[k] for k in ("verdicts", "quasi_lpv", "markov", "experiments")},
                "compare": COMPARE, "robustness": {"summary": CFG["robustness"]["summary"]},
                "variants": [[comb.variant, comb.choice]]}
    res = {k: str(tmp_path / f"s_{k}") for k in ("table", "plant-claims", "plant-numbers",
                                                 "csv", "md", "section")}
    argv = ["--params", json.dumps(s_params), "--claims-in", files["claims"], out[0],
            "--numbers-in", files["numbers"], out[1],
            "--reference", str(REFERENCE_DIR / "claims.csv")]
    assert cmd.summary(argv + [x for k, v in res.items() for x in (f"--{k}", v)]) == 0
    table = pd.read_parquet(res["table"])
    assert list(table.columns[:11]) == list(TABLE_COLUMNS[:11])
    assert len(table) == len(CLAIMS) * 3
    rows = table[table["variant"] != ""]
    assert set(rows["combination"]) == {comb.name} and set(rows["choice"]) == {
        "claim_VIA1_band"}
    assert (rows[list(G.AXES)] == [getattr(base, a) for a in G.AXES]).all().all()
    assert set(table.loc[table["variant"] == "", "combination"]) == {
        c.name for c in G.combinations(CFG)}
    assert "1 sensitivity variant (claim_VIA1_band__0.25)" in open(res["section"]).read()
