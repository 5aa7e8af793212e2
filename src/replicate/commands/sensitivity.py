"""Commands of the sensitivity study: ``sensitivity-evaluate``, ``sensitivity-gather``,
``sensitivity-plot`` and ``sensitivity-report``."""

from __future__ import annotations

from pathlib import Path

from replicate.commands.common import json_arg, parser

__all__ = ["evaluate", "gather", "plot", "report"]


def evaluate(argv: list[str]) -> int:
    """``sensitivity-evaluate --params JSON --reference CSV... --gains FILE...
    --trajectories FILE... --out PARQUET``: the numbers and claims of one variant.

    ``--params`` is the variant's ``compare`` configuration; the gains and trajectories are
    the variant's own where the varied key reaches them, the default run's elsewhere.
    """
    from replicate.core import io
    from replicate.core.vocabulary import TABLE2_CONTROLLERS, TABLE4_RUNS
    from replicate.paper.claims import Context, load_claims
    from replicate.paper.reference import reference_folder
    from replicate.paper.report import load_context, reference_numbers
    from replicate.paper.tables import table2, table4
    from replicate.studies.sensitivity.study import evaluate as numbers

    ap = parser("sensitivity-evaluate", evaluate.__doc__)
    ap.add_argument("--params", required=True, help="JSON of the variant's config['compare']")
    ap.add_argument("--reference", nargs="+", required=True)
    ap.add_argument("--gains", nargs="+", required=True)
    ap.add_argument("--trajectories", nargs="+", required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    cfg = json_arg(args.params, "--params")
    refdir = reference_folder(args.reference)
    ctx: Context = load_context([], args.trajectories, args.gains)
    phase_gains = [g for g in args.gains if Path(g).parent.name in TABLE2_CONTROLLERS]
    ctx.tables["table2"] = table2(phase_gains, refdir)[0]
    runs4 = {f"{e}/{c}" for c, (e, _) in TABLE4_RUNS.items()}
    t4 = [t for t in args.trajectories if f"{Path(t).parent.name}/{Path(t).stem}" in runs4]
    ctx.tables["table4"] = table4(t4, refdir, cfg["energy_method"])[0]
    df = numbers(ctx, reference_numbers(refdir), load_claims(refdir), cfg)
    import pyarrow as pa
    import pyarrow.parquet as pq

    with io.atomic_write(args.out) as tmp:
        pq.write_table(pa.Table.from_pandas(df, preserve_index=False), tmp)
    print(f"sensitivity-evaluate: {len(df)} numbers and claims -> {args.out}")
    return 0


def gather(argv: list[str]) -> int:
    """``sensitivity-gather --default PARQUET --numbers VARIANT=PARQUET... --out PARQUET``."""
    import pandas as pd
    import pyarrow as pa
    import pyarrow.parquet as pq

    from replicate.core import io
    from replicate.studies.sensitivity.registry import Variant
    from replicate.studies.sensitivity.study import gather as stack

    ap = parser("sensitivity-gather", gather.__doc__)
    ap.add_argument("--default", required=True)
    ap.add_argument("--numbers", nargs="+", required=True, metavar="VARIANT=FILE")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    parts = []
    for item in args.numbers:
        name, sep, path = item.partition("=")
        if not sep or "__" not in name:
            raise ValueError(f"--numbers {item!r}: expected <choice>__<label>=FILE")
        choice, label = name.split("__", 1)
        parts.append((Variant(choice, label, ""), pd.read_parquet(path)))
    table = stack(pd.read_parquet(args.default), parts)
    with io.atomic_write(args.out) as tmp:
        pq.write_table(pa.Table.from_pandas(table, preserve_index=False), tmp)
    print(f"sensitivity-gather: {len(table)} rows, {table['variant'].nunique()} variants")
    return 0


def plot(argv: list[str]) -> int:
    """``sensitivity-plot --table PARQUET --quantities Q... --pdf OUT... --png OUT...
    --style JSON``: one tornado figure per headline number."""
    import pandas as pd

    from replicate.paper.figures import save_figure
    from replicate.studies.sensitivity.plot import plot_tornado

    ap = parser("sensitivity-plot", plot.__doc__)
    ap.add_argument("--table", required=True)
    ap.add_argument("--quantities", nargs="+", required=True)
    ap.add_argument("--pdf", nargs="+", required=True)
    ap.add_argument("--png", nargs="+", required=True)
    ap.add_argument("--style", required=True, help="JSON of config['figures']['style']")
    args = ap.parse_args(argv)
    if not len(args.quantities) == len(args.pdf) == len(args.png):
        raise ValueError("sensitivity-plot: one --pdf and one --png per quantity")
    style = json_arg(args.style, "--style")
    table = pd.read_parquet(args.table)
    for q, pdf, png in zip(args.quantities, args.pdf, args.png, strict=True):
        save_figure(plot_tornado(table, q, style), pdf, png, float(style["dpi"]))
    print(f"sensitivity-plot: {len(args.quantities)} tornado figures")
    return 0


def report(argv: list[str]) -> int:
    """``sensitivity-report --table PARQUET --params JSON --figures FILE... --out MD``."""
    import pandas as pd

    from replicate.core import io
    from replicate.studies.sensitivity.study import report_section

    ap = parser("sensitivity-report", report.__doc__)
    ap.add_argument("--table", required=True)
    ap.add_argument("--params", required=True, help="JSON of config['compare']")
    ap.add_argument("--figures", nargs="*", default=[])
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    cfg = json_arg(args.params, "--params")
    text = report_section(pd.read_parquet(args.table), float(cfg["rel_tol"]), args.figures)
    with io.atomic_write(args.out) as tmp:
        tmp.write_text(text, encoding="utf-8")
    print(f"sensitivity-report: wrote {args.out}")
    return 0
