# Verdicts over our own choices (issue 21; replicate.studies.verdicts, A-VER-1..6):
# `snakemake --cores 2 verdicts`, outside the default run. Every claim and reproduced number
# is judged on the first verdicts.plants plants of the robustness family under every
# combination of the quasi-LPV readings, the lock rules and the Markov readings (the full
# factorial). Each distinct run set (one run under the axes it depends on: game theory the
# lock rule, quasi-LPV the reading and the lock rule, the Markovian run its reading and the
# lock rule) is one Monte Carlo job (verdicts_runs) on the readings' own designs (built once
# per reading by quasi_lpv_readings.smk and markov.smk); verdicts_evaluate assembles the
# cells of one quasi-LPV reading from them on one shard of verdicts.shard_size plants;
# verdicts_summary and verdicts_plot write the table, the robust verdicts, the report
# section (appended by the next default run: optional_sections) and the heat map.
# The fractional axis (A-VER-2, verdicts.sensitivity_variants): each sensitivity variant that
# flips a claim (auto: from results/sensitivity/table.parquet when it exists at DAG-build
# time) is one more cell, the default combination with the variant's overrides; its designs
# are the sensitivity study's own outputs (sens_*_gains), its run sets one verdicts_runs job
# per run it changes, and verdicts_evaluate_variant evaluates its cell per shard.
# The helpers (VER_*, ver_*) are in common.smk.


rule verdicts:
    input:
        table=VG.TABLE,
        summary=list(VG.SUMMARY),
        section=VG.SECTION,
        figure=list(VG.FIGURE),
    default_target: False


rule verdicts_plants:
    input:
        arm=ARM,
        code=code("verdicts-plants"),
    output:
        plants=VG.plants_path(),
    params:
        cfg=json.dumps({"robustness": config["robustness"],
                        "verdicts": {"plants": VER["plants"]}}, sort_keys=True),
    log:
        "logs/verdicts/plants.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate verdicts-plants --params {params.cfg:q} --arm {input.arm:q} "
        "--out {output.plants:q} > {log:q} 2>&1"


rule verdicts_runs:
    input:
        unpack(ver_run_set_gains),
        plants=VG.plants_path(),
        arm=ARM,
        code=code("verdicts-runs", *V.CONTROLLER_MODULES.values()),
    output:
        metrics=VG.runset_path("{runset}", "metrics"),
        trajectories=VG.runset_path("{runset}", "trajectories"),
    params:
        cfg=ver_run_set_params,
        gains=lambda w: key_file_args(ver_run_set_gains(w)),
    log:
        "logs/verdicts/runs/{runset}.log",
    wildcard_constraints:
        runset="|".join(re.escape(n) for n in VER_RUN_SETS),
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate verdicts-runs --params {params.cfg:q} --gains {params.gains} "
        "--plants {input.plants:q} --arm {input.arm:q} --metrics {output.metrics:q} "
        "--trajectories {output.trajectories:q} > {log:q} 2>&1"


rule verdicts_evaluate:
    input:
        metrics=lambda w: [VG.runset_path(n, "metrics") for n in ver_reading_runs(w.reading)],
        trajectories=lambda w: [VG.runset_path(n, "trajectories")
                                for n in ver_reading_runs(w.reading)],
        gains=lambda w: ver_reading_gains(w.reading),
        reference=reference("claims.csv"),
        code=code("verdicts-evaluate"),
    output:
        claims=VG.cell_path("{reading}", "{shard}", "claims"),
        numbers=VG.cell_path("{reading}", "{shard}", "numbers"),
    params:
        cfg=VER_GRID,
        runs=lambda w: key_file_args(
            (n, f"{VG.runset_path(n, 'metrics')},{VG.runset_path(n, 'trajectories')}")
            for n in ver_reading_runs(w.reading)),
    log:
        "logs/verdicts/evaluate/{reading}/{shard}.log",
    wildcard_constraints:
        reading=V.wildcard(VER_QLPV),
        shard=V.wildcard(VG.shards(VER)),
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate verdicts-evaluate --params {params.cfg:q} "
        "--reading {wildcards.reading} --shard {wildcards.shard} --runs {params.runs} "
        "--gains {input.gains:q} "
        "--reference {input.reference:q} --claims {output.claims:q} "
        "--numbers {output.numbers:q} > {log:q} 2>&1"


rule verdicts_evaluate_variant:
    input:
        metrics=lambda w: [VG.runset_path(n, "metrics") for n in ver_variant_runs(w.variant)],
        trajectories=lambda w: [VG.runset_path(n, "trajectories")
                                for n in ver_variant_runs(w.variant)],
        gains=lambda w: sorted(set(ver_variant_gains(w.variant).values())),
        reference=reference("claims.csv"),
        code=code("verdicts-evaluate"),
    output:
        claims=VG.variant_cell_path("{variant}", "{shard}", "claims"),
        numbers=VG.variant_cell_path("{variant}", "{shard}", "numbers"),
    params:
        cfg=lambda w: ver_variant_params(w.variant),
        runs=lambda w: key_file_args(
            (n, f"{VG.runset_path(n, 'metrics')},{VG.runset_path(n, 'trajectories')}")
            for n in ver_variant_runs(w.variant)),
        cell_gains=lambda w: key_file_args(ver_variant_gains(w.variant).items()),
    log:
        "logs/verdicts/evaluate/variants/{variant}/{shard}.log",
    wildcard_constraints:
        variant="|".join(re.escape(v) for v in VER_VARIANTS) or "(?!)",
        shard=V.wildcard(VG.shards(VER)),
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate verdicts-evaluate --params {params.cfg:q} "
        "--variant {wildcards.variant} --shard {wildcards.shard} --runs {params.runs} "
        "--gains {input.gains:q} --cell-gains {params.cell_gains} "
        "--reference {input.reference:q} --claims {output.claims:q} "
        "--numbers {output.numbers:q} > {log:q} 2>&1"


rule verdicts_summary:
    input:
        claims=[VG.cell_path(r, k, "claims") for r in VER_QLPV for k in VG.shards(VER)]
        + [VG.variant_cell_path(v, k, "claims") for v in VER_VARIANTS for k in VG.shards(VER)],
        numbers=[VG.cell_path(r, k, "numbers") for r in VER_QLPV for k in VG.shards(VER)]
        + [VG.variant_cell_path(v, k, "numbers") for v in VER_VARIANTS
           for k in VG.shards(VER)],
        reference=reference("claims.csv", "table4_energy.csv", "disturbance_ratio.csv"),
        code=code("verdicts-summary"),
    output:
        table=VG.TABLE,
        plant_claims=VG.PLANT_CLAIMS,
        plant_numbers=VG.PLANT_NUMBERS,
        csv=VG.SUMMARY[0],
        md=VG.SUMMARY[1],
        section=VG.SECTION,
    params:
        cfg=json.dumps({**json.loads(VER_GRID),
                        "robustness": {"summary": config["robustness"]["summary"]},
                        "variants": [[v, c.choice] for v, c in VER_VARIANTS.items()]},
                       sort_keys=True),
        # read when present (the sensitivity study is its own target), never made here
        sensitivity=lambda w: (f"--sensitivity {shlex.quote(SENS_TABLE)}"
                               if os.path.isfile(SENS_TABLE) else ""),
        figure=VG.FIGURE[1],  # linked from the section, drawn by verdicts_plot
    log:
        "logs/verdicts/summary.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate verdicts-summary --params {params.cfg:q} "
        "--claims-in {input.claims:q} --numbers-in {input.numbers:q} "
        "--reference {input.reference:q} {params.sensitivity} --figure ../{params.figure} "
        "--table {output.table:q} --plant-claims {output.plant_claims:q} "
        "--plant-numbers {output.plant_numbers:q} --csv {output.csv:q} --md {output.md:q} "
        "--section {output.section:q} > {log:q} 2>&1"


rule verdicts_plot:
    input:
        table=VG.TABLE,
        summary=VG.SUMMARY[0],
        code=code("verdicts-plot"),
    output:
        pdf=VG.FIGURE[0],
        png=report(VG.FIGURE[1], caption="../report/verdicts.rst",
                   category="Verdicts over our own choices"),
    params:
        style=lambda w: json.dumps(config["figures"]["style"], sort_keys=True),
    log:
        "logs/verdicts/plot.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate verdicts-plot --table {input.table:q} "
        "--summary {input.summary:q} --style {params.style:q} --pdf {output.pdf:q} "
        "--png {output.png:q} > {log:q} 2>&1"
