"""Commands of the Monte Carlo study: ``robustness-plants``, ``robustness-shard``,
``robustness-gather``, ``robustness-plot`` and ``robustness-report``."""

from __future__ import annotations

from pathlib import Path

from replicate.commands.common import existing_file, json_arg, key_files, parser, read_arm

__all__ = ["plants", "shard", "gather", "plot", "report"]


def _write(path: str, frame) -> None:
    """A table as parquet, atomically."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from replicate.core import io

    with io.atomic_write(path) as tmp:
        pq.write_table(pa.Table.from_pandas(frame, preserve_index=False), tmp)


def _read(path: str):
    import pyarrow.parquet as pq

    return pq.ParquetFile(existing_file(path, "table")).read().to_pandas()


def _pairs(items, what: str) -> dict[str, str]:
    return key_files(items, what, check=False)  # outputs among them: not checked


def plants(argv: list[str]) -> int:
    """``robustness-plants --params JSON --arm CSV --out PARQUET [--items STUDY=FILE...]``:
    the plants of the main study (``--params``: the ``robustness`` section) and of every
    item study (the same draws, only its items on)."""
    from replicate.arm.plant import sample_plants
    from replicate.studies.robustness.study import (
        MAIN_STUDY,
        check_study,
        study_sections,
        study_size,
    )

    ap = parser("robustness-plants", plants.__doc__)
    ap.add_argument("--params", required=True, help="JSON of config['robustness']")
    ap.add_argument("--arm", required=True, help="Table I (config model.parameters)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--items", nargs="*", default=[], metavar="STUDY=FILE")
    args = ap.parse_args(argv)
    rob, arm = json_arg(args.params, "--params"), read_arm(args.arm)
    check_study(rob, arm)
    st, secs, items = rob["study"], study_sections(rob), _pairs(args.items, "--items")
    if set(items) != set(secs) - {MAIN_STUDY}:
        raise ValueError(f"--items {sorted(items)}: expected one file per item study "
                         f"{sorted(set(secs) - {MAIN_STUDY})}")
    for name, path in {MAIN_STUDY: args.out, **items}.items():
        table = sample_plants(secs[name], arm, study_size(rob, name), int(st["seed"]))
        _write(path, table)
        print(f"robustness-plants: {name}: {len(table)} plants -> {path}")
    return 0


def shard(argv: list[str]) -> int:
    """``robustness-shard --params JSON --scatteritem I-of-K --plants PARQUET
    [--items STUDY=FILE...] --gains FILE... --arm CSV --reference CSV... --study-metrics OUT
    --claims OUT --numbers OUT --band OUT``: every run on the plants of one shard.

    ``--params`` holds ``experiments, simulation, brakes, plant, robustness, compare``.
    """
    from replicate.core.vocabulary import ROBUSTNESS_KINDS, all_gains
    from replicate.paper.claims import load_claims
    from replicate.paper.reference import reference_folder
    from replicate.studies.robustness.shard import gains_key, run_shard
    from replicate.studies.robustness.study import (
        MAIN_STUDY,
        shard_range,
        study_plants,
        study_sections,
        study_size,
    )

    ap = parser("robustness-shard", shard.__doc__)
    ap.add_argument("--params", required=True)
    ap.add_argument("--scatteritem", required=True, help="Snakemake's i-of-k")
    ap.add_argument("--plants", required=True)
    ap.add_argument("--items", nargs="*", default=[], metavar="STUDY=FILE")
    ap.add_argument("--gains", nargs="+", required=True)
    ap.add_argument("--arm", required=True)
    ap.add_argument("--reference", nargs="+", required=True,
                    help="data/reference/claims.csv (and any other table of its folder)")
    for kind in ROBUSTNESS_KINDS:
        ap.add_argument(f"--{kind.replace('_', '-')}", required=True)
    args = ap.parse_args(argv)
    cfg = json_arg(args.params, "--params")
    rob = cfg["robustness"]
    first, stop = shard_range(rob["study"], args.scatteritem)
    files = {MAIN_STUDY: args.plants, **_pairs(args.items, "--items")}
    tables = {}
    for name in study_sections(rob):
        table, n = _read(files[name]), study_size(rob, name)
        if table["plant"].tolist() != list(range(n)):
            raise ValueError(f"{files[name]}: plants 0..{n - 1} of study {name!r} expected")
        a, b = study_plants(rob, name, first, stop)
        tables[name] = table.iloc[a:b].reset_index(drop=True)
    given = {gains_key(p): p for p in args.gains}
    gains = {p: given[gains_key(p)] for p in all_gains() if gains_key(p) in given}
    missing = sorted(set(all_gains()) - set(gains))
    if missing:
        raise ValueError(f"--gains: missing {missing}")
    refdir = reference_folder(args.reference)
    out = run_shard(cfg, tables, gains, read_arm(args.arm), load_claims(refdir),
                    band_plants=int(rob["study"]["band_plants"]))
    for kind in ROBUSTNESS_KINDS:
        _write(getattr(args, kind), out[kind])
    sm = out["study_metrics"]
    print(f"robustness-shard {args.scatteritem}: plants {first}..{stop - 1}; "
          f"{len(sm)} plant runs, {int(sm['diverged'].sum())} diverged")
    return 0


def gather(argv: list[str]) -> int:
    """``robustness-gather --params JSON --study-metrics-in FILE... --claims-in FILE...
    --numbers-in FILE... --band-in FILE... --metrics OUT --study-metrics OUT --claims OUT
    --numbers OUT --band OUT``: every shard into the study's tables (``--params``: the
    ``robustness`` section)."""
    from replicate.core.vocabulary import ROBUSTNESS_KINDS
    from replicate.studies.robustness.shard import gather as stack

    ap = parser("robustness-gather", gather.__doc__)
    ap.add_argument("--params", required=True)
    for kind in ROBUSTNESS_KINDS:
        flag = kind.replace("_", "-")
        ap.add_argument(f"--{flag}-in", nargs="+", required=True, dest=f"{kind}_in")
        ap.add_argument(f"--{flag}", required=True)
    ap.add_argument("--metrics", required=True)
    args = ap.parse_args(argv)
    rob = json_arg(args.params, "--params")
    parts = {k: [_read(p) for p in getattr(args, f"{k}_in")] for k in ROBUSTNESS_KINDS}
    out = stack(parts, rob)
    for kind in ROBUSTNESS_KINDS:
        _write(getattr(args, kind), out[kind])
    _write(args.metrics, out["metrics"])
    m = out["metrics"]
    print(f"robustness-gather: {len(m)} rows ({m['plant'].nunique()} plants), "
          f"{int(m['diverged'].sum())} diverged")
    return 0


def plot(argv: list[str]) -> int:
    """``robustness-plot --study-metrics PARQUET --band PARQUET --nominal FILE... --style
    JSON --params JSON --pdf OUT... --png OUT...``: the metrics figure and the VI-C band
    figure (:data:`replicate.core.vocabulary.ROBUSTNESS_FIGURES` order)."""
    from replicate.core import io
    from replicate.core.vocabulary import ROBUSTNESS_BAND_FIGURE, ROBUSTNESS_FIGURES
    from replicate.paper.figures import save_figure
    from replicate.studies.robustness.plot import plot_band, plot_metrics
    from replicate.studies.robustness.study import study_sections

    ap = parser("robustness-plot", plot.__doc__)
    ap.add_argument("--study-metrics", required=True)
    ap.add_argument("--band", required=True)
    ap.add_argument("--nominal", nargs="+", required=True, help="the VI-C trajectories")
    ap.add_argument("--style", required=True, help="JSON of config['figures']['style']")
    ap.add_argument("--params", required=True, help="JSON of config['robustness']")
    ap.add_argument("--pdf", nargs="+", required=True)
    ap.add_argument("--png", nargs="+", required=True)
    args = ap.parse_args(argv)
    if not len(args.pdf) == len(args.png) == len(ROBUSTNESS_FIGURES):
        raise ValueError(f"robustness-plot: one --pdf and one --png per figure "
                         f"{list(ROBUSTNESS_FIGURES)}")
    style, rob = json_arg(args.style, "--style"), json_arg(args.params, "--params")
    sm = _read(args.study_metrics)
    nominal = {}
    for p in args.nominal:
        df, _ = io.read_trajectory(p)
        nominal[(Path(p).parent.name, Path(p).stem)] = df
    for name, pdf, png in zip(ROBUSTNESS_FIGURES, args.pdf, args.png, strict=True):
        if name == ROBUSTNESS_BAND_FIGURE:
            fig = plot_band(_read(args.band), nominal, style, rob["summary"]["range_pct"])
        else:
            fig = plot_metrics(sm, style, list(study_sections(rob)))
        save_figure(fig, pdf, png, float(style["dpi"]))
    print(f"robustness-plot: {len(ROBUSTNESS_FIGURES)} figures")
    return 0


def _nominal(trajectories, gains):
    """The paper-figure runs and the designs as a :class:`replicate.paper.claims.Context`."""
    from replicate.core import io
    from replicate.paper.claims import Context
    from replicate.studies.robustness.shard import gains_key

    ctx = Context()
    for p in map(Path, trajectories):
        ctx.trajectories[f"{p.parent.name}/{p.stem}"] = io.read_trajectory(p)[0]
    for p in gains:
        ctx.gains[gains_key(p)] = io.read_gains(p)
    return ctx


def _paper(refdir) -> dict[str, float]:
    """The paper's Table IV energies and disturbance ratios by number id (T4-*, DR-*)."""
    from replicate.paper.reference import load_reference

    out = {f"T4-{r['controller']}": float(r["energy_Nms"])
           for _, r in load_reference("table4_energy.csv", refdir).iterrows()}
    out.update({r["id"]: float(r["ratio"])
                for _, r in load_reference("disturbance_ratio.csv", refdir).iterrows()})
    return out


def report(argv: list[str]) -> int:
    """``robustness-report --params JSON --study-metrics PARQUET --claims PARQUET --numbers
    PARQUET --trajectories FILE... --gains FILE... --reference CSV... [--figures FILE...]
    --out MD``: the report section (``--params``: ``robustness``, ``compare`` and the
    disturbance experiments; the trajectories and gains are the paper-figure runs', for the
    nominal verdicts and values; the figures are linked, not read)."""
    from replicate.core import io
    from replicate.paper.claims import load_claims
    from replicate.paper.reference import reference_folder
    from replicate.studies.robustness.report import section
    from replicate.studies.robustness.shard import claim_rows, number_rows, number_specs

    ap = parser("robustness-report", report.__doc__)
    ap.add_argument("--params", required=True)
    for name in ("study-metrics", "claims", "numbers", "out"):
        ap.add_argument(f"--{name}", required=True)
    ap.add_argument("--trajectories", nargs="+", required=True)
    ap.add_argument("--gains", nargs="+", required=True)
    ap.add_argument("--reference", nargs="+", required=True)
    ap.add_argument("--figures", nargs="*", default=[])
    args = ap.parse_args(argv)
    cfg = json_arg(args.params, "--params")
    refdir = reference_folder(args.reference)
    ctx = _nominal(args.trajectories, args.gains)
    claims = load_claims(refdir)
    nc = {r[2]: r[3] for r in claim_rows(claims, ctx, [], cfg["compare"], "nominal", -1)}
    inputs = {r["id"]: [x.strip() for x in r["inputs"].split(";") if x.strip()]
              for _, r in claims.iterrows()}
    specs = number_specs(cfg["experiments"])
    nn = {(r[2], r[3]): r[4] for r in number_rows(specs, ctx, [], cfg["compare"]
                                                  ["energy_method"], "nominal", -1)}
    paper = _paper(refdir)
    missing = sorted({s[0] for s in specs} - set(paper))
    if missing:
        raise ValueError(f"--reference: no paper value for {missing}")
    figs = [f if Path(f).is_absolute() else f"../{f}" for f in args.figures]  # from results/
    text = section(_read(args.study_metrics), _read(args.claims), _read(args.numbers), nc, nn,
                   paper, cfg["robustness"], figs, inputs)
    with io.atomic_write(args.out) as tmp:
        tmp.write_text(text, encoding="utf-8")
    print(f"robustness-report: wrote {args.out}")
    return 0
