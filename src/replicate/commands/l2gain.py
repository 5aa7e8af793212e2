"""Commands of the L2-gain check: ``l2gain-design``, ``l2gain-mjls``, ``l2gain-table``,
``l2gain-figure`` (estimation and plotting are separate commands and rules)."""

from __future__ import annotations

from replicate.commands.common import existing_file, json_arg, parser, read_arm
from replicate.core.checks import check_slice
from replicate.core.vocabulary import CONTROLLERS

__all__ = ["l2gain_design", "l2gain_mjls", "l2gain_table", "l2gain_figure"]


def _write(record: dict, worst, json_path: str, worst_path: str) -> None:
    from replicate.core import io

    with io.atomic_write(worst_path) as tmp:
        worst.to_parquet(tmp, index=False)
    io.write_json(json_path, record)


def _summary(r: dict) -> str:
    return (f"{r['controller']} {r['phase']} ({r['variant']}): empirical "
            f"{r['gamma_empirical']:.6g}, certified {r['gamma_certified']:.6g}, ratio "
            f"{r['ratio']:.5f}{' VIOLATED' if r['violated'] else ''}; "
            f"{r['forward_runs']} forward runs, {r['time_s']:.2f} s wall, "
            f"{r['cpu_s']:.2f} s CPU" + (f"; reason: {r['reason']}" if r.get("reason") else ""))


def l2gain_design(argv: list[str]) -> int:
    """``l2gain-design --controller C --phase P --variant V --gains FILE --arm CSV
    --params JSON --json OUT --worst OUT``: one design's empirical L2 gain on the arm.

    ``--params`` holds ``l2gain`` (its ``estimator`` and ``arm`` sections), ``experiments``
    (the design's experiment), ``simulation``, ``plant``, ``brakes`` and ``seed``.
    """
    from replicate.studies.l2gain.study import check_params, load_design, measure_design

    ap = parser("l2gain-design", l2gain_design.__doc__)
    ap.add_argument("--controller", required=True, choices=list(CONTROLLERS))
    ap.add_argument("--phase", required=True)
    ap.add_argument("--variant", required=True)
    ap.add_argument("--gains", required=True, help="the design's gains file")
    ap.add_argument("--arm", required=True, help="Table I (config model.parameters)")
    ap.add_argument("--params", required=True)
    ap.add_argument("--json", required=True)
    ap.add_argument("--worst", required=True)
    args = ap.parse_args(argv)
    cfg = check_slice("--params", json_arg(args.params, "--params"),
                      required=("l2gain", "experiments", "simulation", "plant", "brakes", "seed"))
    p = check_params(cfg["l2gain"])
    arm = read_arm(args.arm)
    design = load_design(args.controller, args.phase, args.variant,
                         str(existing_file(args.gains, "gains file (--gains)")), arm)
    record, worst = measure_design(design, cfg, arm, p, int(cfg["seed"]))
    _write(record, worst, args.json, args.worst)
    print(_summary(record))
    return 0


def l2gain_mjls(argv: list[str]) -> int:
    """``l2gain-mjls --gains FILE --params JSON --json OUT --worst OUT``: the Markovian
    design on its 24-mode MJLS (``--params``: ``l2gain`` with ``estimator`` and ``mjls``,
    and ``seed``)."""
    from replicate.studies.l2gain.markov import measure_mjls
    from replicate.studies.l2gain.study import check_params

    ap = parser("l2gain-mjls", l2gain_mjls.__doc__)
    ap.add_argument("--gains", required=True, help="results/gains/markov/uarm2.parquet")
    ap.add_argument("--params", required=True)
    ap.add_argument("--json", required=True)
    ap.add_argument("--worst", required=True)
    args = ap.parse_args(argv)
    cfg = check_slice("--params", json_arg(args.params, "--params"), required=("l2gain", "seed"))
    p = check_params(cfg["l2gain"])
    if "mjls" not in p:
        raise ValueError("--params: l2gain.mjls missing")
    record, worst = measure_mjls(str(existing_file(args.gains, "gains file (--gains)")), p,
                                 int(cfg["seed"]))
    _write(record, worst, args.json, args.worst)
    print(_summary(record))
    return 0


def l2gain_table(argv: list[str]) -> int:
    """``l2gain-table --inputs JSON... --csv OUT --md OUT --section OUT``: the table of
    empirical vs certified gamma and the report section."""
    import json

    from replicate.core import io
    from replicate.studies.l2gain.report import markdown_table, section, table

    ap = parser("l2gain-table", l2gain_table.__doc__)
    ap.add_argument("--inputs", nargs="+", required=True)
    ap.add_argument("--csv", required=True)
    ap.add_argument("--md", required=True)
    ap.add_argument("--section", required=True)
    args = ap.parse_args(argv)
    records = []
    for path in args.inputs:
        try:
            records.append(json.loads(existing_file(path, "L2-gain record").read_text()))
        except json.JSONDecodeError as exc:
            raise ValueError(f"{path}: not a JSON record ({exc})") from None
    df = table(records)
    text = section(records)
    with io.atomic_write(args.csv) as tmp:
        df.to_csv(tmp, index=False, float_format="%.8g")
    with io.atomic_write(args.md) as tmp:
        tmp.write_text("# Empirical vs certified L2 gain\n\n" + markdown_table(records) + "\n")
    with io.atomic_write(args.section) as tmp:
        tmp.write_text(text)
    print(df.to_string(index=False))
    return 0


def l2gain_figure(argv: list[str]) -> int:
    """``l2gain-figure --table CSV --style JSON --pdf OUT --png OUT``: empirical vs
    certified gamma per design (from the table only)."""
    import pandas as pd

    from replicate.paper.figures import check_style, save_figure
    from replicate.studies.l2gain.plot import plot_l2_gain

    ap = parser("l2gain-figure", l2gain_figure.__doc__)
    ap.add_argument("--table", required=True)
    ap.add_argument("--style", required=True, help="JSON of config['figures']['style']")
    ap.add_argument("--pdf", required=True)
    ap.add_argument("--png", required=True)
    args = ap.parse_args(argv)
    style = check_style(json_arg(args.style, "--style"))
    df = pd.read_csv(existing_file(args.table, "L2-gain table (--table)"))
    fig = plot_l2_gain(df, style)
    save_figure(fig, args.pdf, args.png, style["dpi"])
    print(f"l2-gain figure: wrote {args.pdf}, {args.png} ({len(df)} designs)")
    return 0
