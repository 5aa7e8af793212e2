"""Trustworthy under bad input and solver trouble, at the level of the command line.

Every command of ``python -m replicate`` must, on bad input or solver trouble, exit with
status 1, print ``error: <message>`` naming what is wrong (key, value, rule; or solver
status, gamma and settings) and write no output file. The workflow-level counterparts
(``snakemake -n`` with a bad configuration, ``--keep-going``) are in tests/test_workflow.py.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from replicate import cli
from replicate.arm.model import nominal_parameters
from replicate.arm.partition import PARTITIONS
from replicate.arm.plant import plant_parameters
from replicate.config import ConfigError, check_config, load_config
from replicate.controllers import game_theory as gt
from replicate.core import io
from replicate.core.vocabulary import PHASES

COMPARE_PARAMS = {"rel_tol": 0.1, "energy_method": "left", "claim_params": {}}

ROOT = Path(__file__).resolve().parents[1]
ARM = ROOT / "data" / "uarm2_parameters.csv"  # the --arm of every command that needs Table I


def run_cli(argv, capsys):
    """Run ``python -m replicate ARGV`` in-process; return (status, stdout, stderr)."""
    status = cli.main([str(a) for a in argv])
    out = capsys.readouterr()
    return status, out.out, out.err


def _no_output(folder: Path, name: str) -> None:
    """Neither the output nor a temporary file of an atomic write is left behind."""
    assert not (folder / name).exists()
    assert [p.name for p in folder.iterdir() if p.name.startswith(f".{name}.")] == []


def _sim_params(cfg: dict, experiment: str) -> str:
    # the same slice as workflow/rules/common.smk::simulation_params
    return json.dumps({"experiments": {experiment: cfg["experiments"][experiment]},
                       "simulation": cfg["simulation"], "plant": cfg["plant"],
                       "brakes": cfg["brakes"],
                       "robustness": {k: cfg["robustness"][k]
                                      for k in ("divergence", "settling_band_deg")}},
                      sort_keys=True)


@pytest.fixture(scope="module")
def gt_gains(tmp_path_factory):
    """Game-theory gain files of the shipped configuration, one per phase."""
    cfg = load_config(ROOT)
    folder = tmp_path_factory.mktemp("gt_gains")
    out = {}
    for ph in PHASES:
        p = cfg["game_theory"][ph]
        d = gt.design(p["Q1"], p["Q2"], p["Q12"], p["R"], p["gamma"],
                      PARTITIONS[ph].n_controlled)
        out[ph] = folder / f"{ph}.parquet"
        io.write_gains(out[ph], d.gains())
    return out


# --- python -m replicate simulate ---------------------------------------------------------
def test_simulate_with_truncated_gains_exits_1_without_output(config, gt_gains, tmp_path):
    """A real subprocess: exit status 1, ``error:`` naming the file, no trajectory."""
    bad = tmp_path / "AAA.parquet"
    data = gt_gains["AAA"].read_bytes()
    bad.write_bytes(data[: len(data) // 2])
    out = tmp_path / "traj" / "game_theory.parquet"
    proc = subprocess.run(
        [sys.executable, "-m", "replicate", "simulate", "--experiment", "fully_actuated",
         "--controller", "game_theory", "--gains", f"AAA={bad}",
         "--params", _sim_params(config, "fully_actuated"), "--arm", str(ARM),
         "--out", str(out)],
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 1, proc.stderr
    assert proc.stderr.startswith("error: ")
    assert f"{bad}: not a readable parquet file" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not out.exists() and not out.parent.exists()


def test_simulate_with_wrong_or_missing_gains(config, gt_gains, tmp_path, capsys):
    params = _sim_params(config, "fully_actuated")
    base = ["simulate", "--experiment", "fully_actuated", "--controller", "game_theory",
            "--params", params, "--arm", ARM, "--out", tmp_path / "t.parquet"]
    # file missing
    status, _, err = run_cli([*base, "--gains", f"AAA={tmp_path / 'none.parquet'}"], capsys)
    assert status == 1 and "none.parquet" in err and "not found" in err
    # a readable parquet that is not a game-theory gains table
    other = tmp_path / "other.parquet"
    io.write_gains(other, {"F": np.eye(3)})
    status, _, err = run_cli([*base, "--gains", f"AAA={other}"], capsys)
    assert status == 1 and "lacks 'T0'" in err
    # the gains of another phase (2 controlled joints) for the fully actuated phase
    status, _, err = run_cli([*base, "--gains", f"AAA={gt_gains['APA_u']}"], capsys)
    assert status == 1 and "T0 has shape (4, 4)" in err and "AAA" in err
    # a gains argument without PHASE=
    status, _, err = run_cli([*base, "--gains", str(gt_gains["AAA"])], capsys)
    assert status == 1 and "expected PHASE=FILE" in err
    _no_output(tmp_path, "t.parquet")


@pytest.mark.parametrize(
    ("dotted", "value", "match"),
    [
        ("experiments.fully_actuated.t_end_s", 6.0025,
         r"Ts = 0\.005: the sampling period must divide the experiment duration"),
        ("plant.kind", "rubber", r"'plant\.kind' = 'rubber': rule 'one of nominal, scaled"),
        ("brakes.lag_s", 0.0, r"brakes\.lag = 0\.0: must be > 0"),
    ],
)
def test_simulate_rejects_bad_params_before_simulating(config, gt_gains, tmp_path, capsys,
                                                       dotted, value, match):
    """The command re-checks the semantics of its slice (it may be called by hand)."""
    node = config
    keys = dotted.split(".")
    for k in keys[:-1]:
        node = node[k]
    node[keys[-1]] = value
    status, out, err = run_cli(
        ["simulate", "--experiment", "fully_actuated", "--controller", "game_theory",
         "--gains", f"AAA={gt_gains['AAA']}", "--params", _sim_params(config, "fully_actuated"),
         "--arm", ARM, "--out", tmp_path / "t.parquet"], capsys)
    assert status == 1
    assert re.search(match, err), err
    _no_output(tmp_path, "t.parquet")


def test_plant_kind_is_checked_by_plant_parameters():
    with pytest.raises(ConfigError, match="plant.kind' = 'rubber'"):
        plant_parameters({"kind": "rubber"}, nominal_parameters())


# --- python -m replicate synth-game-theory ---------------------------------------------------
@pytest.mark.parametrize(
    ("weights", "match"),
    [
        ({"Q1": 1.0, "Q2": 2.0, "Q12": 0.0, "R": 3.5, "gamma": 1.8},
         r"R < gamma\^2 I violated: lambda_max\(R\) = 3\.5 >= gamma\^2 = 3\.24 \(gamma = 1\.8\)"),
        ({"Q1": 1.0, "Q2": 2.0, "Q12": 0.0, "R": 3.5, "gamma": float(np.sqrt(3.5))},
         r"R < gamma\^2 I violated"),
        ({"Q1": 1.0, "Q2": 2.0, "Q12": 2.5, "R": 3.5, "gamma": 1.9},
         r"K > 0 violated: eigenvalues of K are \[-0\.5"),
    ],
)
def test_game_theory_design_condition_violated(tmp_path, capsys, weights, match):
    status, out, err = run_cli(["synth-game-theory", "--phase", "AAA", "--params",
                                json.dumps(weights), "--out", tmp_path / "AAA.parquet"], capsys)
    assert status == 1
    assert err.startswith("error: game theory: ")
    assert re.search(match, err), err
    _no_output(tmp_path, "AAA.parquet")


def test_game_theory_missing_weight(tmp_path, capsys):
    status, _, err = run_cli(["synth-game-theory", "--phase", "APA_u", "--params",
                              json.dumps({"Q1": 1.0, "Q2": 2.0, "R": 3.5, "gamma": 1.9}),
                              "--out", tmp_path / "g.parquet"], capsys)
    assert status == 1 and "game_theory.APA_u: keys ['Q12'] missing" in err, err
    _no_output(tmp_path, "g.parquet")


# --- configuration files referenced by the configuration ---------------------------------
@pytest.mark.parametrize(
    ("edit", "match"),
    [
        pytest.param(lambda t: t.replace("0.0153", "-0.0153"), r"I\[1\] = -0\.0153: must be > 0",
                     id="negative_inertia"),
        pytest.param(lambda t: t.replace("0.0100,0.203,0.077", "0.0,0.203,0.077"),
                     r"I\[3\] = 0\.0: must be > 0", id="zero_inertia"),
        pytest.param(lambda t: t.replace("0.28", "abc"),
                     r"F_kgm2_per_s of link 1 = 'abc' is not a number", id="not_a_number"),
        pytest.param(lambda t: t.replace("0.28", "nan"), r"F\[1\] = nan: must be finite",
                     id="nan"),
        pytest.param(lambda t: "\n".join(t.splitlines()[:3]) + "\n",
                     "expected 3 link rows, found 2", id="missing_row"),
        pytest.param(lambda t: t.replace("I_kgm2", "inertia"),
                     "column 'I_kgm2' missing for link 1", id="missing_column"),
    ],
)
def test_bad_table_one_file(config, root, tmp_path, edit, match):
    text = (root / "data" / "uarm2_parameters.csv").read_text()
    (tmp_path / "p.csv").write_text(edit(text))
    config["model"]["parameters"] = str(tmp_path / "p.csv")
    with pytest.raises(ConfigError, match=r"'model\.parameters' = .*p\.csv.*" + match):
        check_config(config, root)


def test_missing_table_one_file(config, root, tmp_path):
    config["model"]["parameters"] = str(tmp_path / "absent.csv")
    with pytest.raises(ConfigError, match=r"'model\.parameters'.*absent\.csv"):
        check_config(config, root)


@pytest.mark.parametrize(
    ("content", "match"),
    [
        ("0.5,0.5\n0.2,0.7\n", r"'markov\.transition' row 2 = 0\.9: rule 'each row sums to 1'"),
        ("0.5,0.5,0.0\n0.2,0.8,0.0\n", r"'markov\.transition' = \[2, 3\]: rule 'a non-empty "
                                        r"square matrix'"),
        ("1.5,-0.5\n0.5,0.5\n", r"row 1, column 1 = 1\.5: rule 'entries in \[0, 1\]'"),
        ("0.5,0.5\n0.5\n", "a rectangular CSV of numbers"),
        ("0.5,0.5\n0.5,x\n", r"a CSV of numbers' \(row 2"),
        ("", "a rectangular CSV of numbers"),
        # the labelled format of data/markov_transition.csv
        ("from_mode,1,2\n1,0.5,0.5\n2,0.3,0.6\n", r"row 2 = 0\.9: rule 'each row sums to 1'"),
        ("from_mode,1,2\n2,0.5,0.5\n1,0.4,0.6\n", r"rule 'a from_mode column 1\.\.N'"),
    ],
)
def test_bad_transition_file_through_check_config(config, tmp_path, root, content, match):
    """check_config reads the file named by markov.transition relative to the root."""
    import shutil

    shutil.copytree(root / "data", tmp_path / "data")
    (tmp_path / "data" / "bad_P.csv").write_text(content)
    config["markov"]["transition"] = "data/bad_P.csv"
    with pytest.raises(ConfigError, match=match):
        check_config(config, tmp_path)


# --- no randomness without the configured seed ------------------------------------------------
UNSEEDED = re.compile(
    r"np\.random\.(?!default_rng\(\s*[^\s)])\w+|random\.(random|randint|choice|shuffle|uniform)\("
    r"|default_rng\(\s*\)"
)


def test_no_unseeded_randomness_in_the_package():
    """Every random draw in src/replicate goes through ``default_rng(<seed>)``."""
    hits = []
    for path in sorted((ROOT / "src" / "replicate").rglob("*.py")):
        for n, line in enumerate(path.read_text().splitlines(), start=1):
            code = line.split("#", 1)[0]
            if UNSEEDED.search(code):
                hits.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    assert hits == []


# --- python -m replicate synth-markov ---------------------------------------------------------
@pytest.mark.parametrize(
    ("extra", "match"),
    [
        ({"riccati_max_iter": 1},
         r"status 'max_iter' after 1 iterations at gamma = gamma_max = 1000; settings "
         r"\{'gamma_tol': 0\.01, 'gamma_max': 1000\.0, 'riccati_tol': 1e-10, 'max_iter': 1\}"),
        ({"gamma_max": 0.5}, r"status '\w+' after \d+ iterations at gamma = gamma_max = 0\.5; "
                             r"settings \{.*'gamma_max': 0\.5"),
    ],
)
def test_markov_solver_trouble_exits_1_without_gains(config, root, tmp_path, capsys, extra,
                                                     match):
    """A Riccati iteration that does not converge / an infeasible gamma cap."""
    params = dict(config["markov"], **extra)
    status, out, err = run_cli(["synth-markov", "--params", json.dumps(params), "--transition",
                                root / config["markov"]["transition"], "--arm", ARM,
                                "--out", tmp_path / "uarm2.parquet"], capsys)
    assert status == 1
    assert err.startswith("error: Markov H-infinity synthesis: ")
    assert re.search(match, err), err
    _no_output(tmp_path, "uarm2.parquet")


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        ({"riccati_max_iter": 0}, r"markov\.riccati_max_iter = 0: must be an integer >= 1"),
        ({"gamma_bisection_tol": 1.5}, r"markov\.gamma_bisection_tol = 1\.5: must be < 1"),
        ({"Ts": -0.02}, r"markov\.Ts = -0\.02: must be a finite number > 0"),
    ],
)
def test_markov_bad_params(config, root, tmp_path, capsys, extra, match):
    params = dict(config["markov"], **extra)
    status, _, err = run_cli(["synth-markov", "--params", json.dumps(params), "--transition",
                              root / config["markov"]["transition"], "--arm", ARM,
                              "--out", tmp_path / "uarm2.parquet"], capsys)
    assert status == 1 and re.search(match, err), err
    _no_output(tmp_path, "uarm2.parquet")


def test_markov_non_stochastic_transition_file(config, root, tmp_path, capsys):
    from replicate.theory.transition import read_transition

    P = read_transition(root / config["markov"]["transition"])
    P[4, 4] += 0.25
    bad = tmp_path / "P.csv"
    lines = ["from_mode," + ",".join(str(j) for j in range(1, 25))]
    lines += [f"{i + 1}," + ",".join(repr(float(v)) for v in row) for i, row in enumerate(P)]
    bad.write_text("\n".join(lines) + "\n")
    status, _, err = run_cli(["synth-markov", "--params", json.dumps(config["markov"]),
                              "--transition", bad, "--arm", ARM,
                              "--out", tmp_path / "uarm2.parquet"], capsys)
    assert status == 1 and str(bad) in err, err
    assert "'markov.transition' row 5 = 1.25: rule 'each row sums to 1'" in err, err
    _no_output(tmp_path, "uarm2.parquet")


# --- python -m replicate compare with bad reference tables -------------------------------------
def _edit_csv(path: Path, fn) -> None:
    import csv

    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    rows = fn(rows)
    with open(path, "w", newline="", encoding="utf-8") as fh:
        csv.writer(fh).writerows(rows)


def _set_cell(col, value, row=1):
    def fn(rows):
        rows[row][rows[0].index(col)] = value
        return rows
    return fn


@pytest.mark.parametrize(
    ("table", "edit", "match"),
    [
        ("claims.csv", "delete", r"claims\.csv: reference table missing"),
        ("table4_energy.csv", _set_cell("energy_Nms", "lots"),
         r"table4_energy\.csv: line 2, column 'energy_Nms' = 'lots' is not a number"),
        ("table2_gamma.csv", _set_cell("gamma", "inf"), r"column 'gamma' = 'inf' is not finite"),
        ("gamma.csv", lambda rows: [[c for c in r if c != "gamma"] for r in rows][:1]
         + [r[:-1] for r in rows[1:]], r"gamma\.csv: missing columns \['gamma'\]"),
        ("table4_energy.csv", lambda rows: rows[:1], r"table4_energy\.csv: the table has no rows"),
        ("table4_energy.csv", lambda rows: [*rows, rows[1]], r"duplicated key \['controller'\]"),
        ("table4_energy.csv", _set_cell("controller", "fuzzy"),
         r"column 'controller' = 'fuzzy': expected one of"),
        ("claims.csv", _set_cell("params", "{not json"), r"column 'params' is not valid JSON"),
        ("claims.csv", _set_cell("metric", "vibes"), r"metric 'vibes' is not implemented"),
        ("table1_parameters.csv", lambda rows: [*rows, rows[1][:3]],
         r"different number of fields than the header"),
    ],
)
def test_compare_with_missing_or_malformed_reference(root, tmp_path, capsys, table, edit,
                                                     match):
    import shutil

    ref = tmp_path / "reference"
    shutil.copytree(root / "data" / "reference", ref)
    if edit == "delete":
        (ref / table).unlink()
    else:
        _edit_csv(ref / table, edit)
    status, _, err = run_cli(["compare", "--params", json.dumps(COMPARE_PARAMS),
                              "--reference", *sorted(ref.glob("*.csv")),
                              "--errata", root / "data" / "errata.csv",
                              "--out", tmp_path / "comparison.md",
                              "--headline", tmp_path / "headline.md"], capsys)
    assert status == 1
    assert err.startswith(f"error: {ref / table}") or str(ref / table) in err, err
    assert re.search(match, err), err
    _no_output(tmp_path, "comparison.md")
    _no_output(tmp_path, "headline.md")


def test_compare_control_case_succeeds(root, tmp_path, capsys):
    """With the shipped reference tables the same call works (so the cases above test
    the edit, not something else)."""
    status, out, err = run_cli(["compare", "--params", json.dumps(COMPARE_PARAMS),
        "--reference", *sorted((root / "data" / "reference").glob("*.csv")),
        "--errata", root / "data" / "errata.csv", "--out", tmp_path / "comparison.md",
        "--headline", tmp_path / "headline.md"], capsys)
    assert status == 0, err
    assert (tmp_path / "comparison.md").is_file()


# --- python -m replicate synth-quasi-lpv -----------------------------------------------------
@pytest.mark.parametrize(
    ("extra", "match"),
    [
        pytest.param({"k_max": 1e-6, "infimum_k_max": 1e-6},
                     r"solver SCHUR_IPM returned status 'primal_infeasible'", id="infeasible"),
        pytest.param({"solver_options": {"SCHUR_IPM": {"max_iter": 2}}},
                     r"solver SCHUR_IPM returned status 'max_iterations' .*'max_iter': 2\}",
                     id="iteration_limit_schur_ipm"),
        pytest.param({"solver": "CLARABEL", "solver_options": {"CLARABEL": {"max_iter": 2}}},
                     r"solver CLARABEL returned status 'user_limit' .*'max_iter': 2\}",
                     id="iteration_limit"),
        pytest.param({"solver": "SCS", "solver_options": {"SCS": {"max_iters": 5}}},
                     r"solver SCS returned status 'optimal_inaccurate' .*'max_iters': 5\}",
                     id="inaccurate"),
    ],
)
def test_quasi_lpv_solver_trouble_exits_1_without_gains(config, tmp_path, capsys, extra,
                                                        match):
    """An LMI solve that is infeasible, hits its iteration limit or is inaccurate. On the
    smallest design, APA_l's (the error path is the same for every phase; cvxpy took 5 s
    to build AAA's literal program for Clarabel)."""
    params = dict(config["quasi_lpv"]["APA_l"], solver=config["quasi_lpv"]["solver"],
                  seed=config["seed"])
    params.update(extra)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # cvxpy's "Solution may be inaccurate" and the like
        status, _, err = run_cli(["synth-quasi-lpv", "--phase", "APA_l", "--params",
                                  json.dumps(params), "--arm", ARM,
                                  "--out", tmp_path / "APA_l.parquet"], capsys)
    assert status == 1
    assert "error: quasi-LPV APA_l" in err
    assert re.search(match, err), err
    assert "settings {" in err
    _no_output(tmp_path, "APA_l.parquet")


def test_quasi_lpv_bad_params(config, tmp_path, capsys):
    full = {**config["quasi_lpv"]["APA_l"], "solver": config["quasi_lpv"]["solver"],
            "seed": config["seed"]}
    cases = [
        (dict(full, solver="MOSEK"), "quasi_lpv.solver = 'MOSEK'"),
        (dict(full, scheduling=["q2_err", "dq3_err"]), "joint 2 is not a controlled joint"),
        # the slice without the keys the rule adds: refused, naming them (no defaults)
        (config["quasi_lpv"]["APA_l"], "missing keys ['solver', 'seed']"),
    ]
    for params, match in cases:
        status, _, err = run_cli(["synth-quasi-lpv", "--phase", "APA_l", "--params",
                                  json.dumps(params), "--arm", ARM,
                                  "--out", tmp_path / "g.parquet"], capsys)
        assert status == 1 and err.startswith("error: ") and match in err, err
    _no_output(tmp_path, "g.parquet")
