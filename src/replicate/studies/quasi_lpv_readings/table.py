"""The quasi-LPV readings side by side, and the rule that chooses the default (A-QLPV-16).

For every reading (:mod:`replicate.studies.quasi_lpv_readings.readings`) this module computes,
from its designs, its runs and its friction run:

* per phase: gamma beside the paper's, the certificate, the fastest closed-loop pole of the
  sampled-data check (``|lambda| Ts``) and the slowest closed-loop pole at rest (the decay
  rate ``min -Re lambda`` of ``A(0) - B2 K(0)``, the creeping mode of issue 23);
* the at-rest bound rule of A-QLPV-17 for the reading's weights and gamma's sensitivity to
  the bound (:mod:`replicate.studies.quasi_lpv_readings.bound`);
* the verdict of every claim of ``claims.csv`` on the reading's runs and designs
  (:func:`replicate.paper.claims.evaluate_claims`), the other controllers' runs as in the
  workflow;
* the VI-A final error on the friction-only plants (median, largest);
* the score of A-QLPV-16 and the reading it chooses.

Examples
--------
>>> import numpy as np
>>> A = np.zeros((1, 2, 2)); A[0, 1, 0] = 1.0  # one joint at rest: [de; e]
>>> K = np.array([[[2.0, 1.0]]]); B2 = np.array([[1.0], [0.0]])
>>> round(slowest_pole(A, K, B2, np.zeros((1, 1, 1))), 6)  # s^2 + 2 s + 1
1.0
>>> score_rule([{"reading": "literal", "eligible": True, "score": 5},
...             {"reading": "degrees", "eligible": True, "score": 5}],
...            ["literal", "position_degrees", "degrees"])
'literal'
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from replicate.core.vocabulary import PHASES

__all__ = ["SECTION_VI", "TIE_ORDER", "slowest_pole", "design_numbers",
           "score_rule", "reading_rows", "write_table"]

SECTION_VI = ("VI-A", "VI-B", "VI-C")
"""The sections whose claims the rule counts (A-QLPV-16)."""

TIE_ORDER = ("literal", "position_degrees", "degrees")
"""Ties broken by the literal text (A-QLPV-16): fewest departures from C1 = I first."""

_PHASES = PHASES


def slowest_pole(A, K, B2, rho) -> float:
    """Decay rate ``min -Re lambda`` of ``A - B2 K`` at the grid point ``rho = 0`` (at rest:
    the stored ``A`` is at zero velocity)."""
    rho = np.asarray(rho).reshape(len(A), -1)
    k = int(np.argmin(np.abs(rho).sum(axis=1)))
    if not np.allclose(rho[k], 0.0):
        raise ValueError(f"no grid point at rho = 0 (nearest {rho[k].tolist()})")
    Kk = np.asarray(K)[k].reshape(np.asarray(B2).shape[1], -1)
    lam = np.linalg.eigvals(np.asarray(A)[k] - np.asarray(B2) @ Kk)
    return float(np.min(-lam.real))


def design_numbers(mats: dict, meta: dict) -> dict:
    """gamma, the certificate, ``|lambda| Ts`` and the slowest pole of one stored design."""
    return {"gamma": float(np.asarray(mats["gamma"]).ravel()[0]),
            "certified": bool(meta["certificate_passed"]),
            "fastest_pole_Ts": float(meta["sampled_data"]["max_pole_modulus_times_Ts"]),
            "slowest_pole_1_s": slowest_pole(mats["A"], mats["K"], mats["B2"], mats["rho"]),
            "k_max": meta["k_max"], "z_weights": meta.get("z_weights",
                                                          {"velocity": 1.0, "position": 1.0})}


def score_rule(rows: list[dict], tie_order=TIE_ORDER) -> str | None:
    """The reading A-QLPV-16 chooses: the eligible one with the highest score, ties by
    ``tie_order`` (readings outside it after, in their order)."""
    ok = [r for r in rows if r["eligible"]]
    if not ok:
        return None
    order = {n: i for i, n in enumerate(tie_order)}
    best = max(r["score"] for r in ok)
    tied = [r["reading"] for r in ok if r["score"] == best]
    return min(tied, key=lambda n: (order.get(n, len(order)), tied.index(n)))


def _friction(path) -> dict:
    import pandas as pd

    f = pd.read_parquet(path)
    return {"median": float(f["final_error_deg"].median()),
            "max": float(f["final_error_deg"].max()), "diverged": int(f["diverged"].sum()),
            "plants": len(f)}


# long: one row of the table, the reading's numbers in the table's column order
def reading_rows(params: dict, files: dict, reference) -> list[dict]:
    """One row per reading (see the module docstring)."""
    from replicate.core import io
    from replicate.paper.claims import Context, evaluate_claims, load_claims
    from replicate.paper.reference import paper_value, reference_folder
    from replicate.studies.quasi_lpv_readings import bound
    from replicate.studies.quasi_lpv_readings.readings import reading_names

    qlpv, comp = params["quasi_lpv"], params["compare"]
    refdir = reference_folder(reference)
    claims = load_claims(refdir)
    others_t = {k: io.read_trajectory(v)[0] for k, v in files["others"].items()
                if not k.startswith("gains:")}
    others_g = {k[len("gains:"):]: io.read_gains(v) for k, v in files["others"].items()
                if k.startswith("gains:")}
    gt_friction = _friction(files["friction"]["game_theory"])
    rows = []
    order = {n: i for i, n in enumerate(TIE_ORDER)}
    for name in sorted(reading_names(qlpv), key=lambda n: order.get(n, len(order))):
        row = {"reading": name, "description": qlpv["readings"][name]["description"],
               "default": name == qlpv["reading"]}
        gains = {}
        for ph in _PHASES:
            mats, meta = io.read_gains(files["gains"][f"{name}/{ph}"])
            gains[f"quasi_lpv/{ph}"] = (mats, meta)
            d = design_numbers(mats, meta)
            row.update({"v": d["z_weights"]["velocity"], "w": d["z_weights"]["position"],
                        "k_max": d["k_max"]})
            row[f"gamma_{ph}"] = d["gamma"]
            row[f"paper_gamma_{ph}"] = paper_value("gamma.csv", refdir, "gamma",
                                                   controller="quasi_lpv", phase=ph)
            row[f"certified_{ph}"] = d["certified"]
            row[f"fastest_pole_Ts_{ph}"] = d["fastest_pole_Ts"]
            row[f"slowest_pole_{ph}_1_s"] = d["slowest_pole_1_s"]
        k_rule, g_rest, r = bound.bound_rule(row["v"], row["w"], params["Ts"])
        sens = bound.sensitivity(row["v"], row["w"], row["k_max"])
        row.update({"rule_k_max": k_rule, "rule_ratio": r,
                    "gamma_at_rest": bound.gamma_at_bound(row["v"], row["w"], row["k_max"]),
                    "gamma_at_rest_bound_-1%": sens["-1%"],
                    "gamma_at_rest_bound_+1%": sens["+1%"]})
        runs = {k.split("/", 1)[1]: io.read_trajectory(v)[0] for k, v in files["runs"].items()
                if k.split("/", 1)[0] == name}
        ctx = Context(trajectories={**others_t, **{f"{e}/quasi_lpv": df
                                                   for e, df in runs.items()}},
                      gains={**others_g, **gains})
        results = evaluate_claims(claims, ctx, comp["claim_params"], comp["energy_method"])
        for res in results:
            row[res.id] = res.verdict
        vi = [res for res in results if res.section in SECTION_VI]
        row["claims_VI_supported"] = sum(res.verdict == "supported" for res in vi)
        row["claims_VI"] = len(vi)
        fr = _friction(files["friction"][name])
        row.update({"friction_plants": fr["plants"], "friction_diverged": fr["diverged"],
                    "friction_median_final_error_deg": fr["median"],
                    "friction_max_final_error_deg": fr["max"],
                    "friction_game_theory_median_final_error_deg": gt_friction["median"]})
        row["friction_reaches"] = bool(fr["median"] <= params["settling_band_deg"])
        row["score"] = row["claims_VI_supported"] + int(row["friction_reaches"])
        row["eligible"] = all(row[f"certified_{ph}"] for ph in _PHASES)
        rows.append(row)
    choice = score_rule(rows)
    for row in rows:
        row["rule_choice"] = row["reading"] == choice
    return rows


def _fmt(x) -> str:
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return "∞" if math.isinf(x) else f"{x:.4g}"
    return str(x)


def markdown(rows: list[dict]) -> str:
    """The table in Markdown: the readings as columns."""
    keys = [k for k in rows[0] if k != "description"]
    head = "| | " + " | ".join(r["reading"] for r in rows) + " |"
    lines = [head, "|---" * (len(rows) + 1) + "|"]
    lines += ["| " + k + " | " + " | ".join(_fmt(r[k]) for r in rows) + " |" for k in keys]
    return "\n".join(lines) + "\n"


def section(rows: list[dict]) -> str:
    """The report section on the readings (A-QLPV-16..18)."""
    choice = next((r["reading"] for r in rows if r["rule_choice"]), None)
    default = next(r["reading"] for r in rows if r["default"])
    out = ["## Quasi-LPV readings: units, weights and bound of the design", "",
           "Each reading is a configuration of the quasi-LPV design that the paper leaves "
           "open (A-QLPV-17): the units of the errors in z₁ = C₁x = [v ė; w e] and the bound "
           "X ≥ I/k_max. The weighted readings' bounds follow the at-rest sampled-data rule "
           "of A-QLPV-17; γ at rest is given for the bound and for the bound ±1 % (its "
           "sensitivity). The slowest pole is the decay rate of the closed loop at rest "
           "(ρ = 0, q̇ = 0). The score is A-QLPV-16's: the Section VI claims supported on "
           "the reading's nominal runs, plus one if the median VI-A final error on the "
           "friction-only plants is within the settling band.", "",
           markdown(rows),
           f"The rule of A-QLPV-16 chooses **{choice}**; the workflow's default reading "
           f"(`quasi_lpv.reading`) is **{default}**"
           + ("." if choice == default else " — the configuration does not follow the rule "
              "yet (see A-QLPV-18)."), ""]
    for r in rows:
        out.append(f"- `{r['reading']}`: {r['description']}")
    return "\n".join(out) + "\n"


def write_table(params: dict, files: dict, reference, csv_path, md_path, section_path):
    """Compute the rows and write the CSV, the Markdown table and the section."""
    import pandas as pd

    from replicate.core import io

    rows = reading_rows(params, files, reference)
    with io.atomic_write(Path(csv_path)) as tmp:
        pd.DataFrame(rows).to_csv(tmp, index=False, float_format="%.6g")
    with io.atomic_write(Path(md_path)) as tmp:
        tmp.write_text(markdown(rows), encoding="utf-8")
    with io.atomic_write(Path(section_path)) as tmp:
        tmp.write_text(section(rows), encoding="utf-8")
    return rows
