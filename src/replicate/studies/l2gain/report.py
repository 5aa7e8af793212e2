"""The L2-gain check as a table and a report section (from the per-design records).

:func:`table` gives ``results/tables/l2_gain.csv`` (exactly the columns :data:`COLUMNS`),
:func:`markdown_table` its Markdown form with the evidence columns, :func:`section` the
report section (``## L2 gains checked on the nonlinear arm``). Every sentence with a
number is built from the records (:mod:`replicate.studies.l2gain.study`).

Examples
--------
>>> rec = {"controller": "game_theory", "phase": "AAA", "variant": "stored",
...        "gamma_certified": 1.9, "gamma_empirical": 1.8, "ratio": 1.8 / 1.9,
...        "violated": False}
>>> table([rec]).columns.tolist() == list(COLUMNS)
True
"""

from __future__ import annotations

import math

from replicate.core.markdown import markdown_table as _md
from replicate.core.vocabulary import (
    CONTROLLERS,
    L2GAIN_FIGURE,
    L2GAIN_MJLS,
    PHASE_GAINS,
    QUASI_LPV_VARIANTS,
    l2gain_designs,
)

__all__ = ["COLUMNS", "table", "markdown_table", "quasi_lpv_variants", "section"]

COLUMNS = ("controller", "phase", "variant", "gamma_certified", "gamma_empirical", "ratio",
           "violated")
"""Columns of ``results/tables/l2_gain.csv`` (a public contract)."""


def _order(rec: dict) -> tuple:
    """The row order of :func:`replicate.core.vocabulary.l2gain_designs` (unknown rows last)."""
    keys = [(c, p, v) for c, p, v, _ in l2gain_designs()]
    key = (rec["controller"], rec["phase"], rec["variant"])
    return (keys.index(key) if key in keys else len(keys), key)


def table(records: list[dict]):
    """One row per design, in the vocabulary's order, with :data:`COLUMNS`."""
    import pandas as pd

    rows = [{k: r[k] for k in COLUMNS} for r in sorted(records, key=_order)]
    return pd.DataFrame(rows, columns=list(COLUMNS))


def _evidence(r: dict) -> list:
    w = r.get("worst", {})
    if r["variant"] == L2GAIN_MJLS:
        return [r.get("gamma_small_signal"), math.nan, "linear",
                f"adapted, {r['horizon_steps']} steps: {r['gamma_adapted_horizon']:.5g}; "
                f"exact (40): {r['gamma_exact']:.5g}", "n/a", r.get("reason") or "-"]
    lo, hi = r["amplitude_range_Nm"]
    env = "n/a"
    if "outside_velocity" in w:
        env = f"{w['outside_velocity']:.0%} vel., {w['outside_box']:.0%} box"
    return [r.get("gamma_small_signal"), r.get("gamma_frozen_rest"), f"{lo:g}-{hi:g}",
            f"{w.get('level_Nm', math.nan):g} N m: peak {w.get('peak_velocity_deg_s', 0):.0f}"
            f" deg/s, {w.get('peak_error_deg', 0):.2f} deg", env, r.get("reason") or "-"]


def markdown_table(records: list[dict]) -> str:
    """The table with the evidence: small-signal and frozen-at-rest gains, the levels
    tried, the worst run and its share outside the certified envelope, the reason."""
    cols = list(COLUMNS) + ["small-signal", "frozen at rest", "levels (N m RMS)",
                            "worst run", "outside envelope", "reason (computed)"]
    rows = [[r[k] for k in COLUMNS] + _evidence(r) for r in sorted(records, key=_order)]
    fmt = {c: ".5g" for c in ("gamma_certified", "gamma_empirical", "small-signal",
                              "frozen at rest")}
    fmt["ratio"] = ".4f"
    return _md(cols, rows, formats=fmt)


def quasi_lpv_variants(records: list[dict]) -> str:
    """Per phase, the certified quasi-LPV design beside the paper's zero-velocity design:
    each one's gamma, empirical gain, ratio and its worst run's share of samples outside
    its own certified envelope ("" when the records hold no phase with both variants).

    >>> r = lambda v, g, e: {"controller": "quasi_lpv", "phase": "AAA", "variant": v,
    ...     "gamma_certified": g, "gamma_empirical": e, "ratio": e / g, "violated": e > g,
    ...     "worst": {"outside_velocity": 0.0 if v == "certified" else 1.0}}
    >>> print(quasi_lpv_variants([r("certified", 1.25, 1.0), r("zero_velocity", 1.03, 1.1)]
    ...                          ).splitlines()[2])
    | AAA | 1.25 | 1 | 0.8000 | 0% | 1.03 | 1.1 | 1.0680 | 100% | no | yes |
    """
    qlpv = CONTROLLERS[1]
    by = {(r["phase"], r["variant"]): r for r in records if r["controller"] == qlpv}
    phases = [p for p in dict.fromkeys(ph for ph, _ in by)
              if all((p, v) in by for v in QUASI_LPV_VARIANTS)]
    if not phases:
        return ""
    cert, zero = QUASI_LPV_VARIANTS[:2]

    def cells(r):
        w = r.get("worst", {})
        env = w.get("outside_envelope", w.get("outside_velocity", math.nan))
        return [r["gamma_certified"], r["gamma_empirical"], r["ratio"],
                "n/a" if math.isnan(env) else f"{env:.0%}"]

    cols = [f"{c} {v}" for v in (cert, zero) for c in
            ("gamma", "empirical", "ratio", "outside envelope (worst run)")]
    rows = [[p, *cells(by[p, cert]), *cells(by[p, zero]),
             "yes" if by[p, cert]["violated"] else "no",
             "yes" if by[p, zero]["violated"] else "no"] for p in phases]
    fmt = {c: ".5g" for c in cols if c.startswith(("gamma", "empirical"))}
    fmt.update({c: ".4f" for c in cols if c.startswith("ratio")})
    return _md(["phase", *cols, f"violated {cert}", f"violated {zero}"], rows, formats=fmt)


def _method(records: list[dict]) -> str:
    arm = [r for r in records if r["variant"] != L2GAIN_MJLS and r["controller"] in PHASE_GAINS]
    if not arm:
        return ""
    r = arm[0]
    runs = sum(x["forward_runs"] for x in records)
    cpu = sum(x.get("cpu_s", math.nan) for x in records)
    return (f"Each phase-wise design is simulated for {r['horizon_s']:g} s of disturbance "
            f"plus {r['tail_s']:g} s, sampled at Ts = {r['Ts_s']:g} s, at RMS disturbance "
            f"torques {', '.join(f'{v:g}' for v in r['amplitudes_Nm'])} N m. In all, "
            f"{runs} forward runs in {cpu:.1f} s of CPU time.")


def _span(values, fmt=".4g") -> str:
    lo, hi = min(values), max(values)
    return f"{lo:{fmt}}" if lo == hi else f"{lo:{fmt}}-{hi:{fmt}}"


def _reading(recs: list[dict]) -> list[str]:
    """One line per controller and variant: the gammas, the ratios, the envelope."""
    out = []
    groups: dict[tuple, list[dict]] = {}
    for r in recs:
        groups.setdefault((r["controller"], r["variant"]), []).append(r)
    for (c, v), rs in groups.items():
        n_bad = sum(r["violated"] for r in rs)
        line = (f"- {c} ({v}): certified gamma {_span([r['gamma_certified'] for r in rs])}, "
                f"empirical {_span([r['gamma_empirical'] for r in rs])}, ratio "
                f"{_span([r['ratio'] for r in rs], '.4f')}; {n_bad} of {len(rs)} violated")
        rest = [r["gamma_frozen_rest"] for r in rs if not math.isnan(r.get("gamma_frozen_rest",
                                                                          math.nan))]
        if rest:
            line += f"; the sampled loop linearized at rest: {_span(rest)}"
        env = [r["worst"]["outside_velocity"] for r in rs if "outside_velocity" in r.get(
            "worst", {})]
        if env:
            line += (f"; worst runs outside the certified envelope (velocity): "
                     f"{_span(env, '.0%')} of their samples")
        out.append(line + ".")
    return out


# long: the section is one text; its paragraphs are built from the records in order
def section(records: list[dict]) -> str:
    """The report section: what is measured, the table, each violated certificate with
    its computed reason, the Markovian classes of disturbance, the budget."""
    recs = sorted(records, key=_order)
    bad = [r for r in recs if r["violated"]]
    L = ["## L2 gains checked on the nonlinear arm", "",
         "Every controller of the paper promises ||z||_2 <= gamma ||w||_2 from its own "
         "disturbance w to its own performance output z: game theory eq. (18) with "
         "w = M0 T11 M0^-1 delta and z = [Q^1/2 x~; R^1/2 u]; quasi-LPV Theorem IV.1 with "
         "w through B1 and z = [C1 x; u]; Markovian the MJLS norm (40) with w through "
         "W = B and z = [e; tau] (derivations: A-L2-1..3). Here each loop is simulated by "
         "the project's own sampled-data simulator along its experiment's reference "
         "(A-L2-4), and w is searched by the power iteration on the loop linearized along "
         "each trajectory, at several disturbance levels, with a chirp and a random "
         "disturbance as a floor (A-L2-6). Every empirical gain is the ratio "
         "||z(w) - z(0)|| / ||w|| of an actual run: a lower bound of the loop's L2 gain on "
         "the horizon. An empirical gain above the certified gamma is a counterexample to "
         "the certificate for this loop.", "", markdown_table(recs), "",
         f"Figure: `{L2GAIN_FIGURE[1]}` (empirical vs certified gamma per design).", ""]
    L.append(f"**Violated certificates: {len(bad)} of {len(recs)}.**" + (
        "" if bad else " No run found a gain above its certified gamma."))
    L += [f"- {r['controller']} {r['phase']} ({r['variant']}): empirical "
          f"{r['gamma_empirical']:.6g} > gamma {r['gamma_certified']:.6g} "
          f"(+{100 * (r['ratio'] - 1):.3g} %). Reason: {r.get('reason') or 'not known'}."
          for r in bad]
    side = quasi_lpv_variants(recs)
    if side:
        L += ["", "Quasi-LPV: the certified design (LMI (12) over the joint-velocity box, "
              "A-QLPV-3) beside the paper's zero-velocity design (125 LMIs, A at dq = 0, "
              "A-QLPV-15); the share of the worst run's samples outside each design's own "
              "certified envelope (A-QLPV-14):", "", side]
    L += ["", "Per controller and variant:", "", *_reading(recs)]
    mj = [r for r in recs if r["variant"] == L2GAIN_MJLS]
    for r in mj:
        L += ["", f"The Markovian design on its MJLS (initial mode {r['initial_mode']}, "
              f"{r['horizon_steps']} steps of w): the estimator's disturbances are "
              f"deterministic (chosen before the chain runs), so its {r['gamma_empirical']:.6g}"
              f" is a lower bound of the norm (40), whose disturbances may depend on the "
              f"chain; the exact gain over such adapted disturbances on the same horizon is "
              f"{r['gamma_adapted_horizon']:.6g}, the exact infinite-horizon norm "
              f"{r['gamma_exact']:.6g} (coupled Riccati equations of the closed loop), the "
              f"certified gamma {r['gamma_certified']:.6g} (A-L2-7)."]
    L += ["", _method(recs), ""]
    return "\n".join(L)
