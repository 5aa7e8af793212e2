"""Commands of the verdicts study (issue 21): ``verdicts-plants``, ``verdicts-runs``,
``verdicts-evaluate``, ``verdicts-summary`` and ``verdicts-plot``.

This module also composes the studies the grid reuses (a study may not import another,
so the composition lives here, the layer above them):

* :func:`run_set_gains`, :func:`cell_gains` - a run set's and a cell's gains files: the
  readings' own designs (:mod:`replicate.studies.quasi_lpv_readings.readings`,
  :mod:`replicate.studies.markov_readings.readings`), built once per reading;
* :func:`simulate_run_set` - one run set on every plant with the robustness study's batched
  runner (:func:`replicate.studies.robustness.runs.run_batch`: the same scenario, I/O,
  divergence limits and task outcome), with the Markov mode the law used;
* :func:`evaluate_cell` - one combination's plants assembled from its run sets, every claim
  and number evaluated with the robustness study's rows
  (:func:`replicate.studies.robustness.shard.claim_rows`, ``number_rows``): a claim with an
  input run that did not complete is ``not evaluated``, counted apart (A-LOCK-8);
* the fractional axis of the sensitivity variants (A-VER-2; a variant's configuration is the
  sensitivity study's :func:`replicate.studies.sensitivity.registry.apply` of its
  overrides): :func:`variant_run_gains` and :func:`variant_cell_gains` (the variant's
  designs, the files of the sensitivity study's own design rules, given by the workflow's
  ``design_file``), :func:`changed_runs` (the runs a variant changes: its own run sets) and
  :func:`table_flip_variants` (the flip list of the sensitivity table).

"""

from __future__ import annotations

from pathlib import Path

from replicate.commands.common import existing_file, json_arg, key_files, parser, read_arm
from replicate.core import vocabulary as V

__all__ = ["plants", "runs", "evaluate", "summary", "plot", "run_set_gains", "cell_gains",
           "gains_matrices", "simulate_run_set", "evaluate_cell",
           "variant_run_gains", "variant_cell_gains", "changed_runs", "table_flip_variants"]


def _qlpv_gains(cfg: dict, reading: str, phase: str) -> str:
    from replicate.studies.quasi_lpv_readings.readings import gains_file

    return gains_file(cfg["quasi_lpv"], reading, phase)


def _markov_gains(cfg: dict, reading: str) -> str:
    from replicate.studies.markov_readings.readings import gains_file

    return gains_file(cfg["markov"], reading)


def run_set_gains(cfg: dict, rs) -> dict[str, str]:
    """``{phase or 'markov': gains file}`` of a run set: its reading's designs (built once
    per reading, by the readings' own rules), the game-theory designs otherwise."""
    out = {}
    for key, path in V.run_gains(rs.experiment, rs.controller).items():
        if rs.reading_quasi_lpv is not None:
            out[key] = _qlpv_gains(cfg, rs.reading_quasi_lpv, key)
        elif rs.reading_markov is not None:
            out[key] = _markov_gains(cfg, rs.reading_markov)
        else:
            out[key] = path
    return out


def cell_gains(cfg: dict, comb) -> dict[str, str]:
    """``{gains path of the vocabulary: file}`` of a combination (its readings' designs
    under the vocabulary's names, so the gamma claims read the combination's designs)."""
    out = {}
    for path in V.all_gains():
        folder = path.split("/")[-2]
        if folder == V.GAINS_FOLDERS[V.CONTROLLERS[1]]:
            out[path] = _qlpv_gains(cfg, comb.reading_quasi_lpv, Path(path).stem)
        elif folder == V.GAINS_FOLDERS["markovian"]:
            out[path] = _markov_gains(cfg, comb.reading_markov)
        else:
            out[path] = path
    return out


def _designs() -> list[tuple[str, str | None]]:
    return ([(c, p) for c in V.PHASE_GAINS for p in V.PHASES]
            + [(c, None) for c in V.CONTROLLERS if c not in V.PHASE_GAINS])


def variant_run_gains(experiment: str, controller: str, design_file) -> dict[str, str]:
    """``{phase or 'markov': gains file}`` of a run under a variant: ``design_file(controller,
    phase)`` (phase None for the Markov design) is the variant's design (the workflow's
    ``sens_gains``: the sensitivity study's own file where the variant changes the design,
    the default one otherwise)."""
    return {k: design_file(controller, None if k == "markov" else k)
            for k in V.run_gains(experiment, controller)}


def variant_cell_gains(design_file) -> dict[str, str]:
    """``{gains path of the vocabulary: file}`` of a variant's cell (its designs)."""
    return {V.gains_path(c, p): design_file(c, p) for c, p in _designs()}


def changed_runs(cfg: dict, variant_cfg: dict, comb, design_file) -> list[tuple[str, str]]:
    """The runs ``(experiment, controller)`` of the default-axes cell ``comb`` that a
    variant changes: its slice (:func:`~replicate.studies.verdicts.grid.run_set_slice`) or one
    of its designs differs from the default's. Each is one run set of the variant's own."""
    from replicate.studies.verdicts.grid import cell_run_sets, run_set_slice

    out = []
    for (e, c), rs in cell_run_sets(cfg, comb).items():
        a, b = run_set_slice(cfg, rs), run_set_slice(variant_cfg, rs)
        a.pop("run_set")
        b.pop("run_set")
        if a != b or variant_run_gains(e, c, design_file) != run_set_gains(cfg, rs):
            out.append((e, c))
    return out


def table_flip_variants(path: str) -> list[tuple[str, str]]:
    """``(choice, variant)`` of every variant that flips a claim on the nominal plant in the
    sensitivity table at ``path``
    (:func:`~replicate.studies.verdicts.grid.flip_variants`; pyarrow only)."""
    import pyarrow.parquet as pq

    from replicate.studies.verdicts.grid import flip_variants

    cols = ["choice", "variant", "quantity", "value", "default_value"]
    return flip_variants(pq.read_table(existing_file(path, "sensitivity table"),
                                       columns=cols).to_pylist())


def simulate_run_set(cfg: dict, rs, gains: dict[str, str], arm, plants, *,
                     boundary_deg: float, engine: str | None = None):
    """Simulate run set ``rs`` on every plant of ``plants``; return ``(metrics,
    trajectories)``: the batched runner's per-plant metrics (with the task outcome) and the
    long table of every plant's trajectory (``plant`` then the trajectory columns, and
    ``mode`` for a Markovian run)."""
    import pandas as pd

    from replicate.studies.robustness.runs import run_batch
    from replicate.studies.robustness.shard import markov_modes
    from replicate.studies.verdicts.grid import apply_lock_rule

    # a variant's run set runs under the variant's slice as given (its lock rule included)
    run_cfg = cfg if rs.variant else apply_lock_rule(cfg, rs.lock_rule)
    metrics, res = run_batch(rs.experiment, rs.controller, run_cfg, gains, arm, plants,
                             record="full", engine=engine)
    frames = []
    for i, pid in enumerate(plants["plant"].to_numpy()):
        df = res.frame(i)
        if "markov" in gains:
            df["mode"] = markov_modes(res, i, boundary_deg)
        df.insert(0, "plant", int(pid))
        frames.append(df)
    return metrics, pd.concat(frames, ignore_index=True)


def _by_plant(trajectories) -> dict[int, object]:
    return {int(p): g.drop(columns="plant").reset_index(drop=True)
            for p, g in trajectories.groupby("plant", sort=True)}


def evaluate_cell(comb, runs: dict, gains: dict, claims, compare: dict,
                  experiments: dict):
    """Every claim and number on every plant of one combination.

    Parameters
    ----------
    comb : Combination
    runs : dict
        ``{(experiment, controller): (metrics, trajectories)}`` of the cell's run sets.
    gains : dict
        ``{'<folder>/<stem>': (gains, metadata)}`` of the cell's designs.
    claims : DataFrame
        ``claims.csv``.
    compare, experiments : dict
        ``compare`` (``claim_params``, ``energy_method``) and ``experiments`` of the config.

    Returns
    -------
    (DataFrame, DataFrame)
        Rows of :data:`PLANT_CLAIM_COLUMNS` and :data:`PLANT_NUMBER_COLUMNS`.
    """
    import pandas as pd

    from replicate.paper.claims import Context
    from replicate.studies.robustness.shard import claim_rows, number_rows, number_specs
    from replicate.studies.verdicts.cells import PLANT_CLAIM_COLUMNS, PLANT_NUMBER_COLUMNS

    specs = number_specs(experiments)
    split = {k: (m.set_index("plant"), _by_plant(t)) for k, (m, t) in runs.items()}
    plants = sorted(next(iter(split.values()))[0].index)
    c_rows, n_rows = [], []
    for p in plants:
        ctx, failed = Context(gains=gains), {}
        for (e, c), (m, frames) in split.items():
            run = f"{e}/{c}"
            row = m.loc[p]
            if bool(row["diverged"]) or row["outcome"] != "completed":
                failed[run] = "diverged" if bool(row["diverged"]) else row["outcome"]
                continue
            ctx.trajectories[run] = frames[p]
        c_rows += [(comb.name, *r[1:]) for r in claim_rows(claims, ctx, failed, compare,
                                                           comb.name, int(p))]
        n_rows += [(comb.name, *r[1:]) for r in number_rows(
            specs, ctx, failed, compare["energy_method"], comb.name, int(p))]
    return (pd.DataFrame(c_rows, columns=list(PLANT_CLAIM_COLUMNS)),
            pd.DataFrame(n_rows, columns=list(PLANT_NUMBER_COLUMNS)))




def gains_matrices(files: dict[str, str]) -> dict:
    """``{'<folder>/<stem>': (gains, metadata)}`` of ``{vocabulary path: file}``: the
    combination's designs under the vocabulary's keys."""
    from replicate.core import io
    from replicate.studies.robustness.shard import gains_key

    return {gains_key(p): io.read_gains(f) for p, f in files.items()}


def _write(path: str, frame) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    from replicate.core import io

    with io.atomic_write(path) as tmp:
        pq.write_table(pa.Table.from_pandas(frame, preserve_index=False), tmp)


def _read(path: str):
    import pyarrow.parquet as pq

    return pq.ParquetFile(existing_file(path, "table")).read().to_pandas()


def _text(path: str, text: str) -> None:
    from replicate.core import io

    with io.atomic_write(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def _read_plants(path: str, first: int, stop: int):
    """The rows of plants ``[first, stop)`` of a run set's table (read by row filter, so a
    shard holds only its plants in memory)."""
    import pyarrow.parquet as pq

    return pq.read_table(existing_file(path, "run set table"),
                         filters=[("plant", ">=", first), ("plant", "<", stop)]).to_pandas()


def plants(argv: list[str]) -> int:
    """``verdicts-plants --params JSON --arm CSV --out PARQUET``: the first
    ``verdicts.plants`` plants of the robustness family (``--params``: ``robustness`` and
    ``verdicts``; the robustness study's seed, so they are its first plants)."""
    from replicate.arm.plant import sample_plants
    from replicate.studies.robustness.study import check_study

    ap = parser("verdicts-plants", plants.__doc__)
    ap.add_argument("--params", required=True)
    ap.add_argument("--arm", required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    cfg, arm = json_arg(args.params, "--params"), read_arm(args.arm)
    rob = check_study(cfg["robustness"], arm)
    table = sample_plants(rob, arm, int(cfg["verdicts"]["plants"]), int(rob["study"]["seed"]))
    _write(args.out, table)
    print(f"verdicts-plants: {len(table)} plants -> {args.out}")
    return 0


def runs(argv: list[str]) -> int:
    """``verdicts-runs --params JSON --gains KEY=FILE... --plants PARQUET --arm CSV
    --metrics OUT --trajectories OUT``: one run set on every plant (``--params``:
    ``run_set`` (experiment, controller and the axes it depends on), ``experiments``,
    ``simulation``, ``brakes``, ``plant``, ``robustness``)."""
    from replicate.core import io
    from replicate.studies.verdicts.grid import RunSet

    ap = parser("verdicts-runs", runs.__doc__)
    ap.add_argument("--params", required=True)
    ap.add_argument("--gains", nargs="+", required=True, metavar="KEY=FILE")
    ap.add_argument("--plants", required=True)
    ap.add_argument("--arm", required=True)
    ap.add_argument("--metrics", required=True)
    ap.add_argument("--trajectories", required=True)
    args = ap.parse_args(argv)
    cfg = json_arg(args.params, "--params")
    rs = RunSet(**cfg.pop("run_set"))
    gains = key_files(args.gains, "--gains", "KEY")
    boundary = (float(io.read_gains(gains["markov"])[1]["area_boundary_deg"])
                if "markov" in gains else 0.0)
    metrics, traj = simulate_run_set(cfg, rs, gains, read_arm(args.arm), _read(args.plants),
                                     boundary_deg=boundary)
    _write(args.metrics, metrics)
    _write(args.trajectories, traj)
    print(f"verdicts-runs {rs.name}: {len(metrics)} plants, outcomes "
          f"{metrics['outcome'].value_counts().to_dict()}")
    return 0


def _cells(cfg: dict, args) -> list[tuple]:
    """``(combination, run sets, {vocabulary path: gains file})`` of the job's cells."""
    from replicate.studies.verdicts.grid import Combination, cell_run_sets, combinations

    if args.variant is None:
        return [(c, cell_run_sets(cfg, c), cell_gains(cfg, c)) for c in combinations(cfg)
                if c.reading_quasi_lpv == args.reading]
    cell = cfg["cell"]
    comb = Combination(**{k: cell[k] for k in ("reading_quasi_lpv", "lock_rule",
                                               "reading_markov", "variant", "choice")})
    if comb.variant != args.variant:
        raise ValueError(f"--variant {args.variant!r}: --params is the cell of "
                         f"{comb.variant!r}")
    changed = {tuple(r.split("/")) for r in cell["changed"]}
    return [(comb, cell_run_sets(cfg, comb, changed),
             key_files(args.cell_gains, "--cell-gains", "PATH"))]


def evaluate(argv: list[str]) -> int:
    """``verdicts-evaluate --params JSON (--reading R | --variant V --cell-gains PATH=FILE...)
    --shard I-of-K --runs RUNSET=METRICS,TRAJECTORIES... --gains FILE... --reference CSV...
    --claims OUT --numbers OUT``: every claim and number on the plants of evaluation shard
    ``I-of-K`` (``verdicts.shard_size`` plants) of the combinations with quasi-LPV reading
    ``R``, or of the cell of sensitivity variant ``V`` (``--params``: ``verdicts``, the
    readings of ``quasi_lpv`` and ``markov``, ``experiments``, ``compare`` -- the variant's
    configuration for ``--variant``, with ``cell``: its axes, variant, choice and the runs it
    changes; ``--cell-gains``: the variant's designs under the vocabulary's paths)."""
    from replicate.paper.claims import load_claims
    from replicate.paper.reference import reference_folder
    from replicate.studies.verdicts.grid import shard_plants

    ap = parser("verdicts-evaluate", evaluate.__doc__)
    ap.add_argument("--params", required=True)
    which = ap.add_mutually_exclusive_group(required=True)
    which.add_argument("--reading")
    which.add_argument("--variant")
    ap.add_argument("--cell-gains", nargs="+", default=None, metavar="PATH=FILE")
    ap.add_argument("--shard", required=True, help="i-of-k (verdicts.shard_size plants)")
    ap.add_argument("--runs", nargs="+", required=True, metavar="RUNSET=METRICS,TRAJECTORIES")
    ap.add_argument("--gains", nargs="+", required=True)
    ap.add_argument("--reference", nargs="+", required=True)
    ap.add_argument("--claims", required=True)
    ap.add_argument("--numbers", required=True)
    args = ap.parse_args(argv)
    import pandas as pd

    cfg = json_arg(args.params, "--params")
    files = {k: v.split(",") for k, v in key_files(args.runs, "--runs", "RUNSET",
                                                    check=False).items()}
    claims = load_claims(reference_folder(args.reference))
    first, stop = shard_plants(cfg["verdicts"], args.shard)
    cache: dict = {}
    c_parts, n_parts = [], []
    if args.variant is not None and not args.cell_gains:
        raise ValueError("--variant needs --cell-gains (the variant's designs)")
    for comb, sets, cell_files in _cells(cfg, args):
        missing = sorted({rs.name for rs in sets.values()} - set(files))
        if missing:
            raise ValueError(f"--runs: no files of the run sets {missing}")
        for rs in sets.values():
            if rs.name not in cache:
                m, t = files[rs.name]
                cache[rs.name] = (_read_plants(m, first, stop), _read_plants(t, first, stop))
        gains = gains_matrices(cell_files)
        c, n = evaluate_cell(comb, {k: cache[rs.name] for k, rs in sets.items()}, gains,
                             claims, cfg["compare"], cfg["experiments"])
        c_parts.append(c)
        n_parts.append(n)
    if not c_parts:
        raise ValueError(f"--reading {args.reading!r}: no combination of the grid has it")
    _write(args.claims, pd.concat(c_parts, ignore_index=True))
    _write(args.numbers, pd.concat(n_parts, ignore_index=True))
    print(f"verdicts-evaluate {args.reading or args.variant} {args.shard}: "
          f"{len(c_parts)} combinations, "
          f"plants {first}..{stop - 1}")
    return 0


def _paper_numbers(refdir) -> dict[str, float]:
    from replicate.paper.reference import load_reference

    out = {f"T4-{r['controller']}": float(r["energy_Nms"])
           for _, r in load_reference("table4_energy.csv", refdir).iterrows()}
    out.update({r["id"]: float(r["ratio"])
                for _, r in load_reference("disturbance_ratio.csv", refdir).iterrows()})
    return out


def _check_cells(pc, combos, n: int) -> None:
    """The plant rows of every combination (grid and variants), each of its ``n`` plants
    once."""
    got = set(pc["combination"])
    if got != {c.name for c in combos}:
        raise ValueError(f"--claims-in: combinations {sorted(got)}; the grid has "
                         f"{sorted(c.name for c in combos)}")
    if pc.duplicated(["combination", "plant", "claim"]).any() or set(
            pc.groupby("combination")["plant"].nunique()) != {n}:
        raise ValueError(f"--claims-in: each combination needs its {n} plants exactly once "
                         "(one file per evaluation shard)")


def summary(argv: list[str]) -> int:
    """``verdicts-summary --params JSON --claims-in FILE... --numbers-in FILE...
    --reference CSV... [--sensitivity PARQUET] [--figure PNG] --table OUT --plant-claims OUT
    --plant-numbers OUT --csv OUT --md OUT --section OUT``: the table, the robust verdicts
    and the report section (``--params``: as ``verdicts-evaluate``, ``robustness.summary``
    and ``variants``: ``[variant, choice]`` of the fractional axis; ``--sensitivity``: the
    sensitivity table when present)."""
    import pandas as pd

    from replicate.paper.claims import load_claims
    from replicate.paper.reference import reference_folder
    from replicate.studies.verdicts import report as R
    from replicate.studies.verdicts.cells import claim_table
    from replicate.studies.verdicts.grid import (
        AXES,
        axis_values,
        combinations,
        variant_combinations,
    )
    from replicate.studies.verdicts.verdict import claim_verdicts, number_verdicts

    ap = parser("verdicts-summary", summary.__doc__)
    ap.add_argument("--params", required=True)
    ap.add_argument("--claims-in", nargs="+", required=True)
    ap.add_argument("--numbers-in", nargs="+", required=True)
    ap.add_argument("--reference", nargs="+", required=True)
    ap.add_argument("--sensitivity", default=None)
    ap.add_argument("--figure", default=None)
    for name in ("table", "plant-claims", "plant-numbers", "csv", "md", "section"):
        ap.add_argument(f"--{name}", required=True)
    args = ap.parse_args(argv)
    cfg = json_arg(args.params, "--params")
    refdir = reference_folder(args.reference)
    combos = combinations(cfg) + variant_combinations(cfg, map(tuple, cfg.get("variants", [])))
    conf = float(cfg["robustness"]["summary"]["confidence"])
    pc = pd.concat([_read(p) for p in args.claims_in], ignore_index=True)
    pn = pd.concat([_read(p) for p in args.numbers_in], ignore_index=True)
    _check_cells(pc, combos, int(cfg["verdicts"]["plants"]))
    table = claim_table(pc, combos, conf)
    cv = claim_verdicts(table, conf)
    nv = number_verdicts(pn, combos, _paper_numbers(refdir),
                         tuple(cfg["robustness"]["summary"]["range_pct"]))
    claims = load_claims(refdir)
    flips = (R.flip_choices(_read(args.sensitivity))
             if args.sensitivity and existing_file(args.sensitivity, "--sensitivity") else None)
    for path, frame in ((args.table, table), (args.plant_claims, pc), (args.plant_numbers, pn)):
        _write(path, frame)
    R.summary(cv, nv).to_csv(args.csv, index=False)
    quotes = dict(zip(claims["id"], claims["quote"], strict=True))
    _text(args.md, R.summary_markdown(cv, nv, quotes))
    axes = {a: axis_values(cfg, a) for a in AXES}
    _text(args.section, R.section(table, cv, nv, claims, plants=int(cfg["verdicts"]["plants"]),
                                  axes=axes, flips=flips, figure=args.figure,
                                  variants=[c.variant for c in combos if c.variant]))
    print(f"verdicts-summary: {len(combos)} combinations, {len(cv)} claims")
    return 0


def plot(argv: list[str]) -> int:
    """``verdicts-plot --table PARQUET --summary CSV --style JSON --pdf OUT --png OUT``: the
    heat map of claim x combination with the robust verdicts."""
    import pandas as pd

    from replicate.paper.figures import save_figure
    from replicate.studies.verdicts.report import plot_heatmap

    ap = parser("verdicts-plot", plot.__doc__)
    for name in ("table", "summary", "style", "pdf", "png"):
        ap.add_argument(f"--{name}", required=True)
    args = ap.parse_args(argv)
    style = json_arg(args.style, "--style")
    s = pd.read_csv(existing_file(args.summary, "--summary"))
    cv = s[s["kind"] == "claim"].rename(columns={"item": "claim"})
    fig = plot_heatmap(_read(args.table), cv, style)
    save_figure(fig, args.pdf, args.png, float(style["dpi"]))
    print(f"verdicts-plot: {args.png}")
    return 0
