"""The report section of the Monte Carlo study: what changes with plant error, what does not.

:func:`section` writes ``## Robustness over uncertain plants (Monte Carlo)`` from the
gathered tables (:mod:`replicate.studies.robustness.shard`) and the nominal runs' claims and numbers
(the paper-figure runs: nominal plant, exact I/O). Every sentence with a number is built
from those tables; the conclusions follow the rules of
:func:`replicate.studies.robustness.stats.conclusion` (A-ROB-16).

Examples
--------
>>> fmt_range({"median": 1.23456, "low": 0.5, "high": 2.0, "n_finite": 3, "n": 4,
...            "n_nan": 1, "n_inf": 0})
'1.235 [0.5, 2] (1 not completed of 4)'
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from replicate.core.markdown import markdown_table
from replicate.core.vocabulary import ROBUSTNESS_METRICS, RUNS
from replicate.studies.robustness.stats import claim_fractions, number_ranges, summarize
from replicate.studies.robustness.study import ITEMS, MAIN_STUDY, is_deterministic, study_sections

__all__ = ["TITLE", "fmt_range", "section"]

TITLE = "## Robustness over uncertain plants (Monte Carlo)"


def _g(x, d: int = 4) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if isinstance(x, float) and math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{float(x):.{d}g}"


def fmt_range(s: Mapping) -> str:
    """``median [low, high]`` of a :func:`~replicate.studies.robustness.stats.summarize` result,
    with the values left out when there are any: NaN (the plant diverged) and infinite
    (e.g. a settling time that never comes)."""
    if not s["n_finite"]:
        text = "n/a"
    else:
        text = f"{_g(s['median'])} [{_g(s['low'], 3)}, {_g(s['high'], 3)}]"
    out = [f"{s[k]} {w}" for k, w in (("n_nan", "not completed"), ("n_inf", "inf"))
           if s.get(k)]
    return text + (f" ({', '.join(out)} of {s['n']})" if out else "")


def _frac(r) -> str:
    if not r["evaluated"]:
        return f"0 of {r['plants']} evaluated"
    if r["evaluated"] == 1 and r["plants"] == 1:
        return "holds" if r["holds"] else "fails"
    return f"{r['holds']}/{r['evaluated']} = {r['fraction']:.2f} [{r['low']:.2f}, {r['high']:.2f}]"


def _items_text(rob: dict) -> str:
    on = [i for i in ITEMS if (rob[i]["estimator"] != "exact" if i == "velocity"
                               else bool(rob[i]["enabled"]))]
    return ", ".join(on) if on else "none"


def _intro(rob: dict) -> list[str]:
    st, sm_cfg = rob["study"], rob["summary"]
    secs = study_sections(rob)
    lines = [TITLE, "",
             f"Every run of Sections VI-VII on {st['plants']} plants drawn with seed "
             f"{st['seed']} (`results/robustness/plants.parquet`, A-ROB-1..13, A-ROB-14): the "
             "controllers keep the nominal model (Table I), the simulated arm and its I/O "
             f"differ. Items on in the main study (`{MAIN_STUDY}`): {_items_text(rob)}. The "
             f"item studies run the first {st['item_plants']} of these plants with only their "
             "items on (A-ROB-15):", ""]
    for name, sec in secs.items():
        if name == MAIN_STUDY:
            continue
        det = " - deterministic (no random item on): simulated on one plant" \
            if is_deterministic(sec) else ""
        lines.append(f"- `{name}`: {_items_text(sec)}{det}.")
    lo, hi = sm_cfg["range_pct"]
    lines += ["", f"A claim's fraction is the number of plants where it holds over the plants "
              f"where it could be evaluated, with a {sm_cfg['confidence']:.0%} Wilson "
              f"interval; a plant that did not complete one of the claim's runs (it "
              f"diverged, A-ROB-11, A-LOCK-6, never locked its passive joint or ended off "
              f"target, A-LOCK-5) is not evaluated and counted apart (A-LOCK-8). A number is "
              f"given as its median and {lo:g}-{hi:g} % range over the plants that completed "
              f"the run, with how many did not; a metric's distribution is over the "
              f"completed runs, with the failed fraction beside it. A conclusion is "
              f"*unchanged* when the lower bound of the fraction of plants that keep the "
              f"nominal verdict is at least {sm_cfg['unchanged_fraction']:g}, *reversed* when "
              "its upper bound is below 0.5, and *depends on the plant* otherwise (A-ROB-16).",
              ""]
    return lines


def _divergence(sm, studies) -> tuple[list[str], list[str]]:
    """The divergence table, and the sentences on the runs where plants diverged."""
    rows, said = [], []
    for e, c in RUNS:
        run = sm[(sm["experiment"] == e) & (sm["controller"] == c)]
        cells = []
        for s in studies:
            g = run[run["study"] == s]
            cells.append(f"{int(g['diverged'].sum())}/{len(g)}")
        main = run[(run["study"] == MAIN_STUDY) & run["diverged"]]
        how = ""
        if len(main):
            top = main.groupby(["diverged_reason", "diverged_joint"]).size().idxmax()
            last = main["last_phase"].value_counts()
            how = (f"mostly '{top[0]}' on joint {top[1]}; median time "
                   f"{main['diverged_time_s'].median():.3g} s; last phase entered: "
                   + ", ".join(f"{k} ({v})" for k, v in last.items()))
            said.append(f"{e}/{c}: {len(main)} of {int((run['study'] == MAIN_STUDY).sum())} "
                        f"plants diverged ({how}).")
        outcomes = ""
        if "outcome" in run:
            counts = run.loc[run["study"] == MAIN_STUDY, "outcome"].value_counts()
            outcomes = ", ".join(f"{k} {int(v)}" for k, v in counts.items())
        rows.append([f"{e}/{c}", *cells, how, outcomes])
    table = markdown_table(["run", *[f"diverged ({s})" for s in studies], "how (main study)",
                            f"outcomes ({MAIN_STUDY})"], rows).splitlines()
    return table, said


def _claims(fr, studies, design=frozenset()) -> list[str]:
    rows = []
    for claim, g in fr.groupby("claim", sort=False):
        by = {r["study"]: r for _, r in g.iterrows()}
        m = by[MAIN_STUDY]
        rows.append([claim, m["nominal"], *[_frac(by[s]) for s in studies],
                     m["diverged"], m.get("not_completed", m["diverged"]),
                     "independent of the plant" if claim in design else m["conclusion"]])
    return markdown_table(["claim", "nominal", *[f"holds ({s})" for s in studies],
                           f"not evaluated, diverged ({MAIN_STUDY})",
                           f"not evaluated, a run not completed ({MAIN_STUDY})",
                           f"conclusion ({MAIN_STUDY})"], rows).splitlines()


def _numbers(nr, studies) -> list[str]:
    rows = []
    for (rid, run), g in nr.groupby(["id", "run"], sort=False):
        by = {r["study"]: r for _, r in g.iterrows()}
        m = by[MAIN_STUDY]
        rows.append([rid, run, _g(m["paper"]), _g(m["nominal"]),
                     *[fmt_range(by[s]) for s in studies], "yes" if m["inside"] else "no"])
    return markdown_table(["id", "run", "paper", "nominal", *[f"median [range] ({s})"
                                                            for s in studies],
                           f"paper inside ({MAIN_STUDY})"], rows).splitlines()


def completed(g):
    """The rows of a metrics table whose run completed (A-LOCK-5); every row when the table
    has no ``outcome`` column (tables made before issue 20)."""
    if "outcome" not in g:
        return g[~g["diverged"].astype(bool)]
    return g[g["outcome"] == "completed"]


def _metrics(sm, pct, studies) -> list[str]:
    """Each metric's distribution over the runs that completed, with the number that
    completed and the fraction that failed beside it (A-LOCK-8)."""
    cols = [m for m in ROBUSTNESS_METRICS if m != "diverged"]
    rows = []
    for e, c in RUNS:
        run = sm[(sm["experiment"] == e) & (sm["controller"] == c)]
        for s in studies:
            g = run[run["study"] == s]
            ok = completed(g)
            failed = 1.0 - len(ok) / len(g) if len(g) else math.nan
            rows.append([f"{e}/{c}", s, f"{int(g['diverged'].sum())}/{len(g)}",
                         f"{len(ok)}/{len(g)}", _g(failed, 2),
                         *[fmt_range(summarize(ok[m], pct)) for m in cols]])
    return markdown_table(["run", "study", "diverged", "completed", "failed fraction",
                           *cols], rows).splitlines()


def _changes(fr, nr, said, design=frozenset(), split=()) -> list[str]:
    """The plain statement: which conclusions change with plant error and which don't.

    ``design``: the claims on design quantities only (no run among their inputs: the same on
    every plant), stated apart so that they are not read as evidence of robustness;
    ``split``: the sentences of :func:`_diverged_runs`."""
    main = fr[fr["study"] == MAIN_STUDY]
    L = ["### What changes with plant error, and what does not", ""]
    fixed = main[main["claim"].isin(design)]
    if len(fixed):
        L.append(f"- **Independent of the plant** ({len(fixed)} claims, design quantities "
                 "only, the same on every plant by construction): "
                 + "; ".join(f"{r['claim']} (nominal: {r['nominal']})"
                             for _, r in fixed.iterrows()) + ".")
    main = main[~main["claim"].isin(design)]
    for kind in ("unchanged", "reversed", "depends on the plant", "not evaluated"):
        sel = main[main["conclusion"] == kind]
        if not len(sel):
            continue
        items = "; ".join(f"{r['claim']} (nominal: {r['nominal']}; {_frac(r)})"
                          for _, r in sel.iterrows())
        L.append(f"- **{kind.capitalize()}** ({len(sel)} claims): {items}.")
        if kind != "unchanged":
            L += _attribution(fr, sel)
    L += _numbers_statement(nr[nr["study"] == MAIN_STUDY])
    if said:
        L.append("- **Divergence** (main study): " + " ".join(said))
    if split:
        L.append("- **Claims left unevaluated by a divergence** (main study; which of the "
                 "claim's runs diverged, on the same plants): " + " ".join(split))
    return L + [""]


def _near(x: float, ref: float) -> str:
    """``x`` with enough digits (3 to 8) not to print as ``ref`` when it differs from it.

    >>> _near(0.29996, 0.3), _near(0.396, 0.3)
    ('0.29996', '0.396')
    """
    for d in range(3, 9):
        if x == ref or _g(x, d) != _g(ref, d):
            return _g(x, d)
    return _g(x, 9)


def _numbers_statement(m) -> list[str]:
    """Which of the paper's numbers fall inside the plants' range (over the plants that
    completed the run, A-LOCK-8: how many is said where some did not)."""
    def over(r) -> str:
        text = (f", over the {r['n_finite']} of {r['n']} plants that completed the run"
                if r["n_nan"] else "")
        return text + (f"; infinite on {r['n_inf']} plants" if r["n_inf"] else "")

    ins = [f"{r['id']} [{r['run']}]{over(r)}" for _, r in m.iterrows() if r["inside"]]
    out = [f"{r['id']} [{r['run']}] (paper {_g(r['paper'])}, range {_near(r['low'], r['paper'])}"
           f"-{_near(r['high'], r['paper'])}{over(r)})" for _, r in m.iterrows()
           if not r["inside"]]
    return [f"- **Numbers**: the paper's value is inside the plants' range for "
            f"{len(ins)} of {len(m)}: {'; '.join(ins) or 'none'}; outside for "
            f"{'; '.join(out) or 'none'}."]


def _diverged_runs(sm, fr, claim_inputs: Mapping[str, Sequence[str]]) -> list[str]:
    """For each claim of the main study not evaluated on some plants because a run
    diverged: on how many plants each of its runs diverged alone, and all of them at once
    (for a comparison of controllers this is itself a robustness result)."""
    main = sm[sm["study"] == MAIN_STUDY]
    div = {(e, c): set(g.loc[g["diverged"], "plant"])
           for (e, c), g in main.groupby(["experiment", "controller"])}
    out = []
    for _, r in fr[(fr["study"] == MAIN_STUDY) & (fr["diverged"] > 0)].iterrows():
        runs = [tuple(x.split("/")) for x in claim_inputs.get(r["claim"], ())
                if not x.startswith("gains:")]
        sets = [div.get(run, set()) for run in runs]
        if len(runs) < 2:
            continue
        every = set.intersection(*sets)
        alone = []
        for i, run in enumerate(runs):
            others = set().union(*(t for j, t in enumerate(sets) if j != i))
            alone.append(f"{'/'.join(run)} alone {len(sets[i] - others)}")
        both = "both runs" if len(runs) == 2 else f"all {len(runs)} runs"
        out.append(f"{r['claim']} on {r['diverged']} of {r['plants']} plants: "
                   + ", ".join(alone) + f", {both} {len(every)}.")
    return out


def _attribution(fr, sel) -> list[str]:
    """For each claim of ``sel``, its fraction in every item study (which item moves it)."""
    out = []
    for _, r in sel.iterrows():
        g = fr[(fr["claim"] == r["claim"]) & (fr["study"] != MAIN_STUDY)]
        if len(g):
            out.append(f"  - {r['claim']} per item study: " + "; ".join(
                f"{s['study']} {_frac(s)}" for _, s in g.iterrows()) + ".")
    return out


def section(study_metrics, claims, numbers, nominal_claims: Mapping[str, str],
            nominal_numbers: Mapping, paper: Mapping[str, float], rob: dict,
            figures: Sequence[str] = (),
            claim_inputs: Mapping[str, Sequence[str]] | None = None) -> str:
    """The Markdown section (starts with :data:`TITLE`).

    ``nominal_claims`` maps a claim id to its verdict on the paper-figure runs,
    ``nominal_numbers`` ``(id, run)`` to the value there, ``paper`` a number id to the
    paper's value; ``rob`` is the ``robustness`` section (with ``study`` and ``summary``);
    ``figures`` the PNG files linked at the end (paths relative to ``results/``);
    ``claim_inputs`` a claim id to its inputs (``claims.csv``: runs ``<experiment>/
    <controller>`` and designs ``gains:...``), for the claims on designs only and for which
    run diverged.
    """
    sm_cfg = rob["summary"]
    fr = claim_fractions(claims, dict(nominal_claims), sm_cfg["confidence"],
                         sm_cfg["unchanged_fraction"])
    nr = number_ranges(numbers, dict(paper), dict(nominal_numbers), sm_cfg["range_pct"])
    div_table, said = _divergence(study_metrics, list(study_sections(rob)))
    inputs = dict(claim_inputs or {})
    design = frozenset(c for c, ins in inputs.items()
                       if ins and all(x.startswith("gains:") for x in ins))
    L = _intro(rob)
    L += _changes(fr, nr, said, design, _diverged_runs(study_metrics, fr, inputs))
    studies = list(study_sections(rob))
    L += ["### Claims on every plant", ""] + _claims(fr, studies, design) + [""]
    L += ["### Table IV and the disturbance ratios as distributions", ""]
    L += _numbers(nr, studies)
    L += ["", "### Divergence per run and study", ""] + div_table
    L += ["", "### Metrics per run and study (median [range])", ""]
    L += _metrics(study_metrics, sm_cfg["range_pct"], list(study_sections(rob))) + [""]
    if figures:
        L += ["Figures: " + ", ".join(f"[{f.rsplit('/', 1)[-1]}]({f})" for f in figures), ""]
    return "\n".join(L).rstrip() + "\n"
