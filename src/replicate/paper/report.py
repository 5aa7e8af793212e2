"""The comparison report: every number and claim of the paper beside its reproduction.

:func:`reference_numbers` lists every number of the reference tables
(:mod:`replicate.paper.reference`); :func:`reproduce` finds its reproduced value(s) in the
results (a :class:`~replicate.paper.claims.Context`); :func:`compare_numbers` gives each a
verdict; :func:`build_report` writes ``results/comparison.md`` and its headline with the
claims (:mod:`replicate.paper.claims`), the errata, what is not reproduced, and links to the
assumptions register (:mod:`replicate.paper.register`).

Trajectories are identified by their path ``.../<experiment>/<controller>.parquet`` and
gains by ``.../<folder>/<phase>.parquet`` (the documented layout).

Examples
--------
>>> refs = reference_numbers(REFERENCE_DIR)
>>> sorted({r.kind for r in refs})
['DR', 'G', 'QF', 'T1', 'T2', 'T3', 'T4']
>>> rows = compare_numbers([r for r in refs if r.kind == "T4"], Context(), rel_tol=0.1)
>>> {row.verdict for row in rows}
{'not available'}
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from replicate.arm.model import data_dir
from replicate.core.markdown import markdown_table
from replicate.core.vocabulary import gains_path
from replicate.paper.claims import ClaimResult, Context
from replicate.paper.metrics import disturbance_ratio, joint_columns
from replicate.paper.reference import ERRATA_COLUMNS, load_reference, split_ids
from replicate.paper.register import check_assumption_ids

__all__ = ["REFERENCE_DIR", "RefNumber", "Row", "reference_numbers", "reproduce",
           "compare_numbers", "NOT_REPRODUCED", "build_report", "extra_sections",
           "check_explanations", "completed_context", "load_context"]

REFERENCE_DIR = data_dir() / "reference"
"""The reference tables shipped with the package's data (used by the doctests)."""


@dataclass
class RefNumber:
    """One number printed in the paper and how to find its reproduction."""

    id: str
    quantity: str
    unit: str
    paper: float | tuple
    source: str
    kind: str
    key: dict


@dataclass
class Row:
    """One line of the comparison: a reference number against one reproduced value."""

    ref: RefNumber
    label: str
    reproduced: float | tuple | None
    rel_diff: float | None
    verdict: str
    note: str = ""


def _src(row) -> str:
    return f"{row['section']}, {row['location']} (text line {int(row['text_line'])})"


_VEC = ("q1_deg", "q2_deg", "q3_deg", "dq1_deg_s", "dq2_deg_s", "dq3_deg_s")


def reference_numbers(reference_dir) -> list[RefNumber]:
    """All numbers of the reference tables, each with an id (``T1-m_kg-1``, ``G-...``)."""
    out: list[RefNumber] = []
    units = {"m_kg": "kg", "I_kgm2": "kg m^2", "L_m": "m", "lc_m": "m",
             "F_kgm2_per_s": "kg m^2/s"}
    for _, r in load_reference("table1_parameters.csv", reference_dir).iterrows():
        for c, u in units.items():
            link = int(r["link"])
            out.append(RefNumber(f"T1-{c}-{link}", f"Table I {c.split('_')[0]}_{link}", u,
                                 float(r[c]), _src(r), "T1", {"link": link, "col": c}))
    for _, r in load_reference("gamma.csv", reference_dir).iterrows():
        out.append(RefNumber(r["id"], f"gamma {r['controller']} {r['phase']} ({r['experiment']})",
                             "-", float(r["gamma"]), _src(r), "G",
                             {"controller": r["controller"], "phase": r["phase"]}))
    for _, r in load_reference("table2_gamma.csv", reference_dir).iterrows():
        out.append(RefNumber(f"T2-{r['controller']}-{r['phase']}",
                             f"Table II gamma {r['controller']} {r['phase']}", "-",
                             float(r["gamma"]), _src(r), "T2",
                             {"controller": r["controller"], "phase": r["phase"]}))
    for _, r in load_reference("table3_linearization.csv", reference_dir).iterrows():
        p = int(r["point_AAA"])
        out.append(RefNumber(f"T3-{p}", f"Table III point {p} (modes {p}/"
                             f"{int(r['point_APA_u'])}/{int(r['point_APA_l'])}) q, dq",
                             "deg, deg/s", tuple(float(r[c]) for c in _VEC), _src(r), "T3",
                             {"point": p}))
    for _, r in load_reference("table4_energy.csv", reference_dir).iterrows():
        out.append(RefNumber(f"T4-{r['controller']}", f"Table IV energy {r['controller']} "
                             f"(Fig. {int(r['figure'])})", "N m s", float(r["energy_Nms"]),
                             _src(r), "T4", {"controller": r["controller"],
                                             "experiment": r["experiment"]}))
    for _, r in load_reference("disturbance_ratio.csv", reference_dir).iterrows():
        out.append(RefNumber(r["id"], f"peak |tau_d| / |tau(t_s)| ({r['experiment']})", "-",
                             float(r["ratio"]), _src(r), "DR",
                             {"experiment": r["experiment"], "start_s": float(r["start_s"])}))
    for _, r in load_reference("positions_at_fault.csv", reference_dir).iterrows():
        out.append(RefNumber(r["id"], f"joint positions at t = {r['t_s']:g} s "
                             f"({r['experiments']})", "deg", float(r["q_deg"]), _src(r), "QF",
                             {"experiments": split_ids(r["experiments"]),
                              "t_s": float(r["t_s"])}))
    return out


def _rel(rep, paper) -> float:
    rep = np.atleast_1d(np.asarray(rep, dtype=float))
    paper = np.atleast_1d(np.asarray(paper, dtype=float))
    ok = np.isfinite(paper) & np.isfinite(rep)
    if not ok.any():
        return math.inf
    num = float(np.linalg.norm(rep[ok] - paper[ok]))
    den = float(np.linalg.norm(paper[ok]))
    if den == 0:
        return 0.0 if num <= 1e-9 else math.inf
    return num / den


def _scalar(mats: dict, name: str) -> float | None:
    return float(np.asarray(mats[name]).ravel()[0]) if name in mats else None


def _runs(ctx: Context, experiment: str) -> list[str]:
    return sorted(k for k in ctx.trajectories if k.split("/")[0] == experiment)


def _gains_key(controller: str, phase: str) -> str:
    path = Path(gains_path(controller, None if phase == "all" else phase))
    return f"{path.parent.name}/{path.stem}"


# --- reproduced values, one function per kind of reference number ------------------------
def _table_row(ctx: Context, table: str, **key):
    tab = ctx.tables.get(table)
    if tab is None:
        return None, f"results/tables/{table}.csv not given"
    sel = np.ones(len(tab), dtype=bool)
    for col, val in key.items():
        sel &= (tab[col] == val).to_numpy()
    return tab[sel], ""


def _rep_t1(k, ctx):
    row, note = _table_row(ctx, "table1", link=k["link"])
    if row is None:
        return [("", None, note)]
    return [("data/uarm2_parameters.csv", float(row[k["col"]].iloc[0]) if len(row) else None,
             "")]


def _rep_t2(k, ctx):
    row, note = _table_row(ctx, "table2", controller=k["controller"], phase=k["phase"])
    if row is None:
        return [("", None, note)]
    return [("table2.csv", float(row["gamma"].iloc[0]) if len(row) else None, "")]


def _rep_gamma(k, ctx):
    key = _gains_key(k["controller"], k["phase"])
    g = ctx.gains.get(key)
    if g is None:
        return [("", None, f"gains {key} not given")]
    inf = _scalar(g[0], "gamma_infimum")
    return [(f"gains {key}", _scalar(g[0], "gamma"),
             "" if inf is None else f"infimum {inf:.4g}")]


def _rep_t3(k, ctx):
    row, note = _table_row(ctx, "table3", AAA=k["point"])
    if row is None:
        return [("", None, note)]
    if not len(row):
        return [("", None, f"point {k['point']} not in table3.csv")]
    r = row.iloc[0]
    return [(f"gains {_gains_key('markovian', 'all')} q_lin", tuple(float(r[c]) for c in _VEC),
             "")]


def _rep_t4(k, ctx):
    row, note = _table_row(ctx, "table4", controller=k["controller"])
    if row is None:
        return [("", None, note)]
    return [(f"{k['experiment']}/{k['controller']}",
             float(row["energy_Nms"].iloc[0]) if len(row) else None, "")]


def _rep_dr(k, ctx):
    out = []
    for run in _runs(ctx, k["experiment"]):
        d = disturbance_ratio(ctx.trajectories[run], k["start_s"])
        per = ", ".join("-" if not np.isfinite(x) else f"{x:.3g}" for x in d["per_joint"])
        out.append((run, d["ratio"], f"per joint [{per}]; max peak / max torque "
                    f"{d['ratio_of_maxima']:.3g}"))
    return out or [("", None, f"no trajectory of {k['experiment']}")]


def _rep_qf(k, ctx):
    out = []
    for exp in k["experiments"]:
        for run in _runs(ctx, exp):
            df = ctx.trajectories[run]
            t = df["t"].to_numpy(dtype=float)
            i = min(int(np.searchsorted(t, k["t_s"] - 1e-9)), t.size - 1)
            q = tuple(float(x) for x in np.degrees(joint_columns(df, "q")[i]))
            out.append((run, q, f"q at t = {t[i]:g} s"))
    return out or [("", None, f"no trajectory of {k['experiments']}")]


_REPRODUCE: dict[str, Callable] = {"T1": _rep_t1, "T2": _rep_t2, "G": _rep_gamma,
                                   "T3": _rep_t3, "T4": _rep_t4, "DR": _rep_dr, "QF": _rep_qf}


def reproduce(ref: RefNumber, ctx: Context) -> list[tuple[str, object, str]]:
    """``[(label, reproduced value or None, note), ...]`` for one reference number."""
    if ref.kind not in _REPRODUCE:
        raise ValueError(f"reference kind {ref.kind!r} unknown")
    return _REPRODUCE[ref.kind](ref.key, ctx)


def compare_numbers(refs: Sequence[RefNumber], ctx: Context, rel_tol: float) -> list[Row]:
    """Every reference number against its reproduction(s), with a verdict."""
    rows = []
    for ref in refs:
        for label, rep, note in reproduce(ref, ctx):
            if rep is None or (np.isscalar(rep) and not np.isfinite(rep)):
                rows.append(Row(ref, label, rep, None, "not available", note))
                continue
            paper = ref.paper
            if ref.kind == "QF":  # "approximately 15 deg for all joints"
                rel = float(np.max(np.abs(np.asarray(rep) - paper)) / abs(paper))
            else:
                rel = _rel(rep, paper)
            rows.append(Row(ref, label, rep, rel, "match" if rel <= rel_tol else "differs",
                            note))
    return rows


# --- the report ------------------------------------------------------------------------------
def _fmt(x, digits: int = 4) -> str:
    if x is None:
        return "n/a"
    if isinstance(x, tuple | list | np.ndarray):
        return "(" + ", ".join(_fmt(v, digits) for v in x) + ")"
    x = float(x)
    if math.isnan(x):
        return "n/a"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:.{digits}g}"


NOT_REPRODUCED = [
    ("Fig. 1", "Photograph of the UArm II; a photograph of hardware cannot be reproduced."),
    ("Hardware experiments (Figs. 2-17, 19-21)",
     "Every figure here is a simulation of the rigid-body model (replicate.simulation.simulate), "
     "not a measurement; sensor noise, actuator limits, cogging and unmodelled friction are "
     "absent."),
    ("Motor model V = alpha tau, alpha = 4.4 V/N m (Section VI)",
     "Voltages are not modelled; the simulated motors deliver the commanded torque."),
    ("Servo-To-Go board, MATLAB dlls, DTMJLS toolbox [18]",
     "Implementation details of the authors' setup; the Markovian design is recomputed "
     "by this project's own code."),
    ("Constrained Markovian controllers [7], [12] (Section VII-C)",
     "The paper reports they 'do not work for this system'; not attempted."),
    ("Fault detection system [21]",
     "Assumed ideal, as in the paper: the fault is known at the instant it occurs."),
]


class _Links:
    """Explanations of differences and links into the assumptions register."""

    def __init__(self, explanations, register: dict[str, str]):
        self.expl = ({r["ref_id"]: r for _, r in explanations.iterrows()}
                     if explanations is not None else {})
        self.register = register
        self.cited: list[str] = []

    def explanation_for(self, ref_id: str):
        """The explanation row of ``ref_id``, exact or by the longest ``prefix*`` match."""
        if ref_id in self.expl:
            return self.expl[ref_id]
        best = None
        for key, r in self.expl.items():
            if key.endswith("*") and ref_id.startswith(key[:-1]):
                if best is None or len(key) > len(best[0]):
                    best = (key, r)
        return best[1] if best else None

    def link(self, aid: str) -> str:
        if aid.endswith("-*"):
            return f"[{aid}](../docs/assumptions.md)"
        if aid in self.register:
            return f"[{aid}](../docs/assumptions.md#{self.register[aid]})"
        return f"{aid} (not yet in the register)"


def _table(header, rows) -> list[str]:
    return markdown_table(header, rows).splitlines()


def _intro(rows, claims, rel_tol, sources) -> list[str]:
    L = ["# Comparison with Siqueira & Terra (2004), Sections VI-VII", ""]
    L += ["Generated by `python -m replicate compare` from the reproduced tables, trajectories "
          "and gains and the reference data transcribed from the paper in `data/reference/`. "
          f"A reproduced number **matches** when its relative difference to the paper's is at "
          f"most {rel_tol:g} (config `compare.rel_tol`); for vectors the relative difference "
          "is ||reproduced - paper|| / ||paper|| (for the positions at the fault: the largest "
          "joint difference over the paper's value). \"Text line\" is the line of the "
          "extracted paper text (`siqueira-terra-2004.md`); the journal's page numbers are "
          "not recoverable from the extraction.", ""]
    if sources:
        L += ["Inputs: " + "; ".join(f"{k}: {len(v.split())} file(s)" for k, v in sources.items()),
              ""]
    n = {v: sum(r.verdict == v for r in rows) for v in ("match", "differs", "not available")}
    c = {v: sum(x.verdict == v for x in claims)
         for v in ("supported", "not supported", "not evaluated")}
    L += [f"**Summary:** {n['match']} numbers match, {n['differs']} differ, "
          f"{n['not available']} not available; {c['supported']} claims supported, "
          f"{c['not supported']} not supported, {c['not evaluated']} not evaluated.", ""]
    return L


def _numbers_section(rows, links: _Links) -> list[str]:
    L = ["## 1. Reference numbers", ""]
    table, unexplained = [], []
    for r in rows:
        e = links.explanation_for(r.ref.id)
        note = r.note
        if e is not None:  # a difference's explanation; a match carries its derivation too
            ids = split_ids(e["assumption_ids"])
            links.cited += ids
            note = "; ".join(x for x in (note, e["explanation"],
                                         " ".join(links.link(a) for a in ids)) if x)
        elif r.verdict == "differs":
            unexplained.append(r.ref.id)
            note = "; ".join(x for x in (note, "**unexplained**: add a row to "
                                         "data/reference/explanations.csv") if x)
        table.append((r.ref.id, r.ref.quantity, r.ref.source, _fmt(r.ref.paper),
                      _fmt(r.reproduced) + (f" [{r.label}]" if r.label else ""),
                      _fmt(r.rel_diff, 3), r.verdict, note))
    L += _table(["id", "quantity", "source", "paper", "reproduced", "rel. diff", "verdict",
                 "explanation / note"], table)
    L += [""]
    if unexplained:
        L += ["Differences without an explanation: " + ", ".join(sorted(set(unexplained))), ""]
    return L


def _outcomes(outcomes: Mapping[str, dict]) -> list[str]:
    """The task outcome of each paper-figure run (A-LOCK-5), or nothing if none recorded."""
    if not outcomes:
        return []
    rows = [(run, o["outcome"], _fmt(o["lock_time_s"]), str(o["lock_cycles"]), o["lock_rule"])
            for run, o in sorted(outcomes.items())]
    done = sum(o["outcome"] == "completed" for o in outcomes.values())
    return ["Task outcome of each run (A-LOCK-5; a claim on a run that did not complete is "
            f"not evaluated, A-LOCK-8): {done} of {len(outcomes)} completed.", "",
            *_table(["run", "outcome", "lock time [s]", "locks", "lock rule"], rows), ""]


def _claims_section(claims, links: _Links) -> list[str]:
    L = ["## 2. Claims", "",
         "Each claim of Sections VI-VII is tested by a metric on the reproduced runs "
         "(`replicate.paper.claims.METRICS`, parameters in `data/reference/claims.csv`).", ""]
    ctab = []
    for c in claims:
        links.cited += c.assumptions
        vals = "; ".join(f"{inp}: {_fmt(v)} ({note})" for inp, v, note in c.values)
        if c.problem:
            vals = (vals + "; " if vals else "") + c.problem
        ctab.append((c.id, c.section, f"\"{c.quote}\"", c.metric, vals, c.rule, c.verdict,
                     " ".join(links.link(a) for a in c.assumptions)))
    L += _table(["id", "section", "claim", "metric", "value(s)", "rule", "verdict",
                 "assumptions"], ctab)
    return L + [""]


def _errata_and_gaps(rows, claims, errata) -> list[str]:
    L = ["## 3. Errata of the printed paper", "",
         "Differences between the printed equations and a consistent derivation "
         "(`data/errata.csv`); the code follows the *derived* column.", ""]
    if errata is not None:
        L += _table(list(ERRATA_COLUMNS), errata[list(ERRATA_COLUMNS)].itertuples(index=False))
    L += ["", "## 4. Not reproduced", ""]
    nr = list(NOT_REPRODUCED)
    nr += [(r.ref.id, f"no reproduced value: {r.note or 'input missing'}") for r in rows
           if r.verdict == "not available"]
    nr += [(c.id, f"claim not evaluated: {c.problem}") for c in claims
           if c.verdict == "not evaluated"]
    return L + _table(["item", "reason"], nr) + [""]


def _register_section(links: _Links, merged_register: bool) -> list[str]:
    missing, pending = check_assumption_ids(links.cited, links.register, merged_register)
    L = ["## 5. Assumptions cited", ""]
    if not links.cited:
        return L + ["No assumption entries cited.", ""]
    L += ["Cited: " + ", ".join(links.link(a) for a in dict.fromkeys(links.cited)) + "."]
    if missing:
        L += ["", "**Cited but not defined in the register:** " + ", ".join(missing)]
    if pending:
        L += ["", "Pending (their topic has no entries in the register yet): "
              + ", ".join(pending)]
    return L + [""]


def _headline(rows, claims) -> str:
    H = ["| quantity | paper | reproduced | verdict |", "|---|---|---|---|"]
    for r in rows:
        if r.ref.kind in ("G", "T4", "DR"):
            label = f" [{r.label}]" if r.ref.kind == "DR" else ""
            H.append(f"| {r.ref.quantity.replace('|', chr(92) + '|')}{label} | "
                     f"{_fmt(r.ref.paper)} | {_fmt(r.reproduced)} | {r.verdict} |")
    c = {v: sum(x.verdict == v for x in claims)
         for v in ("supported", "not supported", "not evaluated")}
    H.append(f"| claims of Sections VI-VII | {len(claims)} | {c['supported']} supported, "
             f"{c['not supported']} not supported, {c['not evaluated']} not evaluated | - |")
    return "\n".join(H) + "\n"


N_OWN_SECTIONS = 5
"""Sections 1-5 are the report's own; extra sections are numbered from 6."""


def extra_sections(texts: Sequence[str]) -> list[str]:
    """Number the extra sections (each text starts with ``## Title``) after the report's.

    >>> extra_sections(["## Robustness\\nbody\\n"])
    ['## 6. Robustness', 'body', '']
    """
    L: list[str] = []
    for i, text in enumerate(texts):
        head, _, body = text.strip("\n").partition("\n")
        if not head.startswith("## ") or head.startswith("### "):
            raise ValueError(f"extra report section {i + 1} must start with '## Title', got "
                             f"{head[:60]!r}")
        L += [f"## {N_OWN_SECTIONS + 1 + i}. {head[3:].strip()}", *body.split("\n"), ""]
    return L


def build_report(rows: Sequence[Row], claims: Sequence[ClaimResult], errata,
                 explanations, register: dict[str, str], merged_register: bool,
                 rel_tol: float, sources: Mapping[str, str],
                 sections: Sequence[str] = (),
                 outcomes: Mapping[str, dict] | None = None) -> tuple[str, str]:
    """Return ``(comparison.md, comparison_headline.md)`` texts; ``sections`` are the
    Markdown texts of :data:`replicate.core.vocabulary.REPORT_SECTIONS`, appended in order;
    ``outcomes`` the runs' task outcomes (:attr:`Context.outcomes`), listed after the
    claims."""
    links = _Links(explanations, register)
    L = _intro(rows, claims, rel_tol, sources)
    L += _numbers_section(rows, links)
    L += _claims_section(claims, links)
    L += _outcomes(outcomes or {})
    L += _errata_and_gaps(rows, claims, errata)
    L += _register_section(links, merged_register)
    L += extra_sections(sections)
    return "\n".join(L).rstrip() + "\n", _headline(rows, claims)


def check_explanations(explanations, refs: Sequence[RefNumber], reference_dir) -> None:
    """Every ``ref_id`` of ``explanations.csv`` names a reference number (or a prefix*)."""
    known = {r.id for r in refs}
    for key in explanations["ref_id"]:
        if not (key in known or (key.endswith("*") and any(k.startswith(key[:-1])
                                                           for k in known))):
            raise ValueError(f"{Path(reference_dir) / 'explanations.csv'}: ref_id {key!r} "
                             "matches no reference number")


def completed_context(ctx: Context) -> Context:
    """``ctx`` without the trajectories of runs whose recorded outcome is not ``completed``:
    a claim on such a run is then ``not evaluated`` (its input is not available), counted
    apart and never evaluated on a failed run (A-LOCK-8)."""
    keep = {k: v for k, v in ctx.trajectories.items()
            if ctx.outcomes.get(k, {}).get("outcome", "completed") == "completed"}
    return Context(tables=ctx.tables, trajectories=keep, gains=ctx.gains,
                   outcomes=ctx.outcomes)


def load_context(tables, trajectories, gains) -> Context:
    """Read the reproduced tables, trajectories and gains into a :class:`Context`."""
    import pandas as pd

    from replicate.core import io

    ctx = Context()
    for p in map(Path, tables or []):
        if p.suffix != ".csv" or not (p.stem.startswith("table") and p.stem[5:].isdigit()):
            raise ValueError(f"--tables {p}: expected results/tables/tableN.csv (N = 1..4)")
        ctx.tables[p.stem] = pd.read_csv(p)
    for p in map(Path, trajectories or []):
        df, meta = io.read_trajectory(p)
        ctx.trajectories[f"{p.parent.name}/{p.stem}"] = df
        if "outcome" in meta:
            ctx.outcomes[f"{p.parent.name}/{p.stem}"] = {
                k: meta.get(k) for k in ("outcome", "lock_time_s", "lock_cycles", "lock_rule")}
    for p in map(Path, gains or []):
        ctx.gains[f"{p.parent.name}/{p.stem}"] = io.read_gains(p)
    return ctx
