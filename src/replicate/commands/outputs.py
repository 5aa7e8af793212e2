"""Commands of the outputs: ``figure``, ``table1``, ``tables``, ``compare``, ``readme``."""

from __future__ import annotations

from pathlib import Path

from replicate.commands.common import json_arg, parser
from replicate.core.checks import check_slice
from replicate.core.vocabulary import FIGURES, PHASES

__all__ = ["figure", "table1", "tables", "compare", "readme"]


def figure(argv: list[str]) -> int:
    """``figure --fig NN --inputs FILE --style JSON --opts JSON --pdf OUT --png OUT``."""
    from replicate.paper.figures import check_style, make_figure, save_figure

    ap = parser("figure", figure.__doc__)
    ap.add_argument("--fig", required=True, choices=sorted(FIGURES))
    ap.add_argument("--inputs", nargs="+", required=True)
    ap.add_argument("--style", required=True, help="JSON of config['figures']['style']")
    ap.add_argument("--opts", required=True, help="JSON of config['figures']['figNN']")
    ap.add_argument("--pdf", required=True)
    ap.add_argument("--png", required=True)
    args = ap.parse_args(argv)
    style, opts = json_arg(args.style, "--style"), json_arg(args.opts, "--opts")
    fig = make_figure(args.fig, args.inputs, style, opts)
    save_figure(fig, args.pdf, args.png, check_style(style)["dpi"])
    print(f"figure {args.fig} ({FIGURES[args.fig].caption}): wrote {args.pdf}, {args.png}")
    return 0


def table1(argv: list[str]) -> int:
    """``table1 --parameters CSV --csv OUT --md OUT``: Table I from the parameter file."""
    from replicate.paper.tables import table1 as make
    from replicate.paper.tables import write_table

    ap = parser("table1", table1.__doc__)
    ap.add_argument("--parameters", required=True, help="data/uarm2_parameters.csv")
    ap.add_argument("--csv", required=True)
    ap.add_argument("--md", required=True)
    args = ap.parse_args(argv)
    df = make(args.parameters)
    write_table(df, args.csv, args.md, "Table I - Robot parameters",
                notes=[f"From `{args.parameters}`; F_i is the coefficient of the linear "
                       "viscous friction F0(dq) = diag(F_i) dq."],
                formats={"link": "d"})
    print(df.to_string(index=False))
    return 0


_NOTES = {
    2: ["gamma: attenuation level stored in each gains file; paper_gamma: Table II (APA_u = "
        "first phase, APA_l = second phase) and the text of Section VI-A (AAA). "
        "gamma_infimum (if shown): the smallest feasible gamma reported by the synthesis."],
    3: ["Operation points (modes) of the sets AAA, APA_u, APA_l and the joint positions (deg) "
        "and velocities (deg/s) of the linearization."],
    4: ["energy_Nms = sum_j integral |tau_j| dt over the whole run, computed as the left "
        "Riemann sum over the control samples (exact for the zero-order-hold torque; "
        "A-CMP-1)."],
}


def tables(argv: list[str]) -> int:
    """``tables --table N --inputs FILE... [--reference FILE...] --csv OUT --md OUT``.

    Table 2: the six gains files; table 3: the Markov gains file; table 4: the three
    trajectories of Figs. 15, 17, 20. ``--reference`` names the reference tables used
    (all in one folder, e.g. ``data/reference/table4_energy.csv``).
    """
    from replicate.paper import tables as T
    from replicate.paper.reference import reference_folder

    ap = parser("tables", tables.__doc__)
    ap.add_argument("--table", required=True, type=int, choices=[2, 3, 4])
    ap.add_argument("--inputs", nargs="+", required=True)
    ap.add_argument("--reference", nargs="*", default=[],
                    help="the reference tables this table uses (one folder)")
    ap.add_argument("--params", default="{}",
                    help='JSON; table 4: {"energy_method": ...} (config compare.energy_method)')
    ap.add_argument("--csv", required=True)
    ap.add_argument("--md", required=True)
    args = ap.parse_args(argv)
    params = json_arg(args.params, "--params")
    if args.table == 3:
        if len(args.inputs) != 1:
            raise ValueError(f"table 3: one input (the Markov gains file), got {args.inputs}")
        df = T.table3(args.inputs[0])
        T.write_table(df, args.csv, args.md, "Table III - Linearization points",
                      notes=_NOTES[3], formats=dict.fromkeys(PHASES, "d"))
    else:
        refdir = reference_folder(args.reference)
        if args.table == 2:
            df, md = T.table2(args.inputs, refdir)
            T.write_table(df, args.csv, args.md, "Table II - gamma for both methodologies",
                          md_frame=md, notes=_NOTES[2])
        else:
            if "energy_method" not in params:
                raise ValueError("table 4: --params needs 'energy_method' (config "
                                 "compare.energy_method)")
            method = params["energy_method"]
            df, md = T.table4(args.inputs, refdir, method)
            notes = _NOTES[4] if method == "left" else [
                f"energy_Nms = sum_j integral |tau_j| dt over the whole run, computed with the "
                f"{method} rule over the control samples (config compare.energy_method; "
                "A-CMP-1)."]
            T.write_table(df, args.csv, args.md, "Table IV - Energy spent during the "
                          "manipulator motion", md_frame=md, notes=notes,
                          formats={"energy_Nms": ".4g", "paper_energy_Nms": ".2f",
                                   "ratio": ".3g"})
    print(df.to_string(index=False))
    return 0


def compare(argv: list[str]) -> int:
    """``compare --params JSON --reference FILE... --tables ... --trajectories ... --gains ...
    --errata CSV --assumptions MD --out MD --headline MD``: the comparison report."""
    from replicate.core import io
    from replicate.paper.claims import evaluate_claims, load_claims
    from replicate.paper.reference import load_errata, load_reference, reference_folder
    from replicate.paper.register import register_entries, register_texts
    from replicate.paper.report import (
        build_report,
        check_explanations,
        compare_numbers,
        completed_context,
        load_context,
        reference_numbers,
    )

    ap = parser("compare", compare.__doc__)
    ap.add_argument("--params", required=True, help="JSON of config['compare']")
    ap.add_argument("--reference", nargs="+", required=True,
                    help="the reference tables (one folder, e.g. data/reference/*.csv)")
    for name in ("--tables", "--trajectories", "--gains"):
        ap.add_argument(name, nargs="*", default=[])
    ap.add_argument("--errata", required=True)
    ap.add_argument("--assumptions", nargs="*", default=[], help="docs/assumptions.md")
    ap.add_argument("--sections", nargs="*", default=[],
                    help="extra Markdown sections to append (vocabulary.REPORT_SECTIONS)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--headline", required=True)
    args = ap.parse_args(argv)
    params = json_arg(args.params, "--params")
    check_slice("compare --params", params, required=("rel_tol", "energy_method", "claim_params"))
    rel_tol = params["rel_tol"]
    if not isinstance(rel_tol, int | float) or not (0 < rel_tol < 1):
        raise ValueError(f"compare.rel_tol = {rel_tol!r}: must be a number in (0, 1)")
    refdir = reference_folder(args.reference)
    refs = reference_numbers(refdir)
    explanations = load_reference("explanations.csv", refdir)
    check_explanations(explanations, refs, refdir)
    ctx = load_context(args.tables, args.trajectories, args.gains)
    texts, merged = register_texts(args.assumptions)
    rows = compare_numbers(refs, ctx, float(rel_tol))
    claims = evaluate_claims(load_claims(refdir), completed_context(ctx),
                             params["claim_params"], params["energy_method"])
    sources = {"tables": " ".join(args.tables), "trajectories": " ".join(args.trajectories),
               "gains": " ".join(args.gains)}
    sections = [Path(p).read_text(encoding="utf-8") for p in args.sections]
    report, headline = build_report(rows, claims, load_errata(args.errata), explanations,
                                    register_entries(texts), merged, float(rel_tol), sources,
                                    sections, ctx.outcomes)
    with io.atomic_write(args.out) as tmp:
        tmp.write_text(report, encoding="utf-8")
    with io.atomic_write(args.headline) as tmp:
        tmp.write_text(headline, encoding="utf-8")
    n = {v: sum(r.verdict == v for r in rows) for v in ("match", "differs", "not available")}
    print(f"compare: {len(rows)} rows ({n}); {len(claims)} claims; wrote {args.out}")
    return 0


def readme(argv: list[str]) -> int:
    """``readme [--readme README.md]``: splice the generated headline rows (and benchmark
    tables) into README.md."""
    import re

    from replicate.core import io
    from replicate.paper.readme import splice

    ap = parser("readme", readme.__doc__)
    ap.add_argument("--readme", default="README.md")
    ap.add_argument("--headline", default="results/comparison_headline.md")
    ap.add_argument("--benchmarks", default="benchmarks/results.md")
    args = ap.parse_args(argv)
    path = Path(args.readme)
    text = path.read_text()
    headline = Path(args.headline)
    if not headline.is_file():
        raise FileNotFoundError(f"{headline}: run `snakemake --cores 2 compare` first")
    text = splice(text, "headline", headline.read_text())
    bench = Path(args.benchmarks)
    if bench.is_file():  # nest its headings under the README's "## Benchmarks"
        text = splice(text, "benchmarks", re.sub(r"^(#+) ", r"##\1 ", bench.read_text(),
                                                 flags=re.M))
    with io.atomic_write(path) as tmp:
        tmp.write_text(text)
    print(f"updated {path}")
    return 0
