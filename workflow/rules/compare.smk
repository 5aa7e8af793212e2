# The comparison report (replicate.paper.report): every reference number of the paper against
# its reproduction, every claim against its metric, the errata and what is not
# reproduced. `snakemake --cores 2 compare` builds it (with everything upstream).


rule compare:
    input:
        tables=[V.table_paths(n)[0] for n in V.TABLES],
        trajectories=[V.trajectory_path(e, c) for e, c in V.RUNS],
        gains=V.all_gains(),
        reference=reference(*REFERENCE_FILES),
        errata="data/errata.csv",
        assumptions="docs/assumptions.md",
        sections=list(V.REPORT_SECTIONS),
        code=code("compare"),
    output:
        report=report(V.COMPARISON, caption="../report/comparison.rst",
                      category="Comparison with the paper"),
        headline=V.COMPARISON_HEADLINE,
    params:
        cfg=lambda w: json.dumps(config["compare"], sort_keys=True),
        optional=lambda w: optional_sections()[0],
        optional_digest=lambda w: optional_sections()[1],
    log:
        "logs/compare/compare.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate compare --params {params.cfg:q} "
        "--reference {input.reference:q} --tables {input.tables:q} "
        "--trajectories {input.trajectories:q} --gains {input.gains:q} "
        "--errata {input.errata:q} --assumptions {input.assumptions:q} "
        "--sections {input.sections:q} {params.optional} --out {output.report:q} --headline {output.headline:q} > {log:q} 2>&1"
