"""The readings table of the Markov design and its report section (the account of gamma = 10).

:func:`write_readings` assembles one row per reading
(:mod:`replicate.studies.markov_readings.account`) and writes
``results/tables/markov_readings.{csv,md}`` and the Markdown section that the comparison report
appends (:data:`replicate.core.vocabulary.REPORT_SECTIONS`). The section's
statements are computed from the rows; what is a hypothesis is labelled as one.

Examples
--------
>>> _span([1.08, 1.93, 0.97])
'0.97-1.93'
"""

from __future__ import annotations

import json
from pathlib import Path

__all__ = ["TABLE_COLUMNS", "paper_numbers", "reading_rows", "write_readings"]

TABLE_COLUMNS = (
    ("reading", None), ("gamma_min", ".4g"), ("gamma_lmi", ".4g"), ("paper_gamma", "g"),
    ("paper_gamma_feasible", None), ("w_scale_for_paper_gamma", ".3g"),
    ("nearest_constant", None), ("nearest_constant_rel_diff", "+.0%"),
    ("rho_closed_loop", ".4f"), ("rho_pd_only", ".4f"), ("rho_L_condition_iii", ".4f"),
    ("q1_at_fault_deg", ".1f"), ("q2_at_fault_deg", ".1f"), ("q3_at_fault_deg", ".1f"),
    ("paper_q_at_fault_deg", "g"), ("final_error_passive_deg", ".2f"),
    ("max_torque_Nm", ".3f"), ("energy_Nms", ".3f"), ("paper_energy_Nms", "g"),
)
"""Columns of the Markdown table (the CSV holds every column of the rows)."""


def _span(values) -> str:
    return f"{min(values):.3g}-{max(values):.3g}"


def paper_numbers(reference_dir, experiment: str) -> dict:
    """The paper's numbers the readings are compared with (``data/reference``)."""
    from replicate.paper.reference import load_reference, paper_value, split_ids

    qf = load_reference("positions_at_fault.csv", reference_dir)
    row = qf[[experiment in split_ids(x) for x in qf["experiments"]]]
    if len(row) != 1:
        raise ValueError(f"{reference_dir}/positions_at_fault.csv: {len(row)} rows for "
                         f"{experiment}; expected one")
    return {"gamma": paper_value("gamma.csv", reference_dir, "gamma", controller="markovian"),
            "t_fault_s": float(row["t_s"].iloc[0]), "q_fault_deg": float(row["q_deg"].iloc[0]),
            "energy_Nms": paper_value("table4_energy.csv", reference_dir, "energy_Nms",
                                      controller="markovian"),
            "run": f"{experiment}/markovian"}


def _claims(reference_dir, run: str):
    from replicate.paper.claims import load_claims

    claims = load_claims(reference_dir)
    return claims[[run in [s.strip() for s in x.split(";")] for x in claims["inputs"]]]


# long: one row per reading, from its gains, its LMI check and its run
def reading_rows(params: dict, files: dict, reference_dir) -> tuple[list[dict], dict]:
    """The rows of the readings table and the paper's numbers."""
    from replicate.core import io
    from replicate.core.vocabulary import MARKOV_READINGS_EXPERIMENT
    from replicate.paper.claims import Context, evaluate_claims
    from replicate.studies.markov_readings.account import (
        design_numbers,
        run_numbers,
        setup_constants,
    )
    from replicate.studies.markov_readings.readings import reading_names

    mk, comp = params["markov"], params["compare"]
    paper = paper_numbers(reference_dir, MARKOV_READINGS_EXPERIMENT)
    claims = _claims(reference_dir, paper["run"])
    acc = mk["gamma_account"]
    constants = setup_constants(mk["Ts"], acc["motor_constant_V_per_Nm"])
    others = {k: io.read_trajectory(v)[0] for k, v in files["runs"].items()}
    rows = []
    names = list(files["gains"])  # the order of the command line (the config's)
    if sorted(names) != sorted(reading_names(mk)):
        raise ValueError(f"--gains: readings {names}; the configuration has "
                         f"{reading_names(mk)}")
    for name in names:
        for kind in ("gains", "lmi", "trajectories"):
            if name not in files[kind]:
                raise ValueError(f"--{kind}: no file for reading {name!r}")
        mats, meta = io.read_gains(files["gains"][name])
        lmi = json.loads(Path(files["lmi"][name]).read_text())
        if meta["reading"] != name or lmi["reading"] != name:
            raise ValueError(f"reading {name!r}: the gains hold {meta['reading']!r} and the "
                             f"LMI check {lmi['reading']!r}")
        df, _ = io.read_trajectory(files["trajectories"][name])
        ctx = Context(trajectories={**others, paper["run"]: df})
        results = evaluate_claims(claims, ctx, comp["claim_params"], comp["energy_method"])
        meta = {**meta, "gamma": float(mats["gamma"].ravel()[0])}
        row = {"reading": name, "description": mk["readings"][name]["description"],
               "default": name == mk["reading"]}
        for key in ("sign", "pd_discretization", "performance_output", "padding",
                    "disturbance_scale"):
            row[key] = meta[key]
        row["design_inertias"] = meta["arm_parameters"]["I"]
        row["design_friction"] = meta["arm_parameters"]["F"]
        row.update(design_numbers(meta, lmi, constants, acc["match_rtol"]))
        row.update(run_numbers(df, params["experiment"], paper, results))
        rows.append(row)
    return rows, paper


# long: the account of gamma = 10 as statements computed from the rows
def _account(rows: list[dict], paper: dict, match_rtol: float) -> list[str]:
    g = paper["gamma"]
    feas = [r["reading"] for r in rows if r["paper_gamma_feasible"]]
    lmi_dev = max(abs(r["lmi_rel_diff"]) for r in rows)
    scale_dev = max(abs(r["gamma_at_scaled_w"] / g - 1) for r in rows)
    lines = [
        "- **gamma_min of each reading** (coupled Riccati bisection, upper end of the "
        "bracket): " + "; ".join(f"{r['reading']} {r['gamma_min']:.4g}" for r in rows)
        + f". The LMI optimum of every reading agrees within {100 * lmi_dev:.2f} % "
        f"(independent oracle). No reading has an infimum near the paper's {g:g}: the "
        f"largest is {max(r['gamma_min'] for r in rows):.3g}.",
        f"- **gamma = {g:g} is feasible in {len(feas)} of {len(rows)} readings** "
        f"(conditions i)-iii) hold at gamma = {g:g}: "
        f"{', '.join(feas) if feas else 'none'}).",
        f"- **W scale that would make gamma_min = {g:g}**: "
        + "; ".join(f"{r['reading']} x{r['w_scale_for_paper_gamma']:.3g} (nearest constant "
                    f"{r['nearest_constant']} = {r['nearest_constant_value']:.3g}, "
                    f"{r['nearest_constant_rel_diff']:+.0%})" for r in rows)
        + f". Rerunning the bisection with W scaled by these factors gives gamma_min within "
        f"{100 * scale_dev:.2f} % of {g:g} (the proportionality holds). A constant "
        f"'explains' a factor if it lies within {match_rtol:.0%}: "
        + (", ".join(f"{r['reading']} ({r['nearest_constant']})" for r in rows
                     if r["constant_explains"]) or "no reading's factor is explained")
        + " (constants: 1/Ts, 1/sqrt(Ts), the motor constant alpha and simple combinations).",
    ]
    if len(feas) == len(rows) and not any(r["constant_explains"] for r in rows):
        lines.append(
            f"- **What the computations show**: under every reading the paper's {g:g} is "
            f"a feasible level well above the infimum, and no constant of the setup turns "
            f"the infimum into {g:g}. *Hypothesis* (not testable here): {g:g} is a chosen or "
            f"coarse design value handed to the toolbox, like the game-theory 1.9, rather "
            f"than a computed infimum.")
    return lines


def _closest(rows, paper) -> list[str]:
    from replicate.studies.markov_readings.account import closest_readings

    c = closest_readings(rows, paper)
    out = [f"- closest to the paper on the {what}: {who}" for what, who in c.items()]
    for cid in sorted({k.rsplit("_verdict", 1)[0] for r in rows for k in r
                       if k.endswith("_verdict")}):
        sup = [r["reading"] for r in rows if r[f"{cid}_verdict"] == "supported"]
        out.append(f"- claim {cid} supported by: {', '.join(sup) if sup else 'no reading'}")
    return out


def _section(rows: list[dict], paper: dict, table_md: str, match_rtol: float) -> str:
    default = next(r["reading"] for r in rows if r["default"])
    lines = [
        "## Markov-jump design: the readings side by side and the paper's gamma = 10",
        "",
        "Each reading is a named set of conventions for what Section VII leaves unstated "
        "(config `markov.readings`, A-MJ-12); the default reading "
        f"(`{default}`) is the workflow's design. Every reading's controller is simulated "
        "in the same VII-C experiment on the same plant (Table I), whatever its design "
        "model. The full table is `results/tables/markov_readings.csv`.",
        "",
        table_md,
        "",
        "### The paper's gamma = 10",
        "",
        *_account(rows, paper, match_rtol),
        "",
        "### VII-C beside the paper",
        "",
        f"The paper: positions about {paper['q_fault_deg']:g} deg at t = "
        f"{paper['t_fault_s']:g} s, the set point reached after the fault, energy "
        f"{paper['energy_Nms']:g} N m s (Table IV); the torque claims are relative to the "
        "other controllers. Which reading comes closer (the default is not changed "
        "because of it):",
        "",
        *_closest(rows, paper),
        "",
        "### Stability radii",
        "",
        "`rho_closed_loop` is r_sigma of the actual closed loop A_i + B_i F_i; "
        "`rho_pd_only` that of the preliminary PD alone (u = 0); `rho_L_condition_iii` is "
        "condition iii)'s operator, built on A_i + B_i F_i + W_i G_i / gamma, the loop "
        "under the worst-case disturbance (the gains' `rho_L`). PD-only loops that are "
        "mean-square unstable: "
        + (", ".join(f"{r['reading']} ({r['rho_pd_only']:.3g})" for r in rows
                     if r["rho_pd_only"] >= 1) or "none") + ".",
        "",
    ]
    return "\n".join(lines)


def write_readings(params: dict, files: dict, reference: list, csv_path, md_path,
                   section_path) -> list[dict]:
    """Write the readings table (CSV, Markdown) and the report section; return the rows."""
    import pandas as pd

    from replicate.core.io import atomic_write
    from replicate.core.markdown import markdown_table
    from replicate.paper.reference import reference_folder

    rows, paper = reading_rows(params, files, reference_folder(reference))
    rates = [c for c in rows[0] if c.endswith("_max_torque_rate")]  # claim C-VIIC-2's metric
    cols = [c for c, _ in TABLE_COLUMNS] + rates
    fmts = {**{c: f for c, f in TABLE_COLUMNS if f}, **dict.fromkeys(rates, ".3g")}
    table_md = markdown_table(cols, [[r[c] for c in cols] for r in rows], formats=fmts)
    frame = pd.DataFrame([{k: (json.dumps(v) if isinstance(v, list | tuple) else v)
                           for k, v in r.items()} for r in rows])
    for path, write in ((csv_path, lambda p: frame.to_csv(p, index=False)),
                        (md_path, lambda p: p.write_text(
                            "# Markov design: the readings side by side\n\n" + table_md + "\n")),
                        (section_path, lambda p: p.write_text(_section(
                            rows, paper, table_md, params["markov"]["gamma_account"]
                            ["match_rtol"])))):
        with atomic_write(path) as tmp:
            write(tmp)
    return rows
