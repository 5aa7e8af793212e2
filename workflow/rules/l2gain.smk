# The L2-gain check (issue 12; replicate.studies.l2gain.study): every design's empirical L2 gain,
# measured on the simulated arm (and the Markov design's on its 24-mode MJLS), beside the
# gamma it certifies. The estimation rules (l2gain_design, l2gain_mjls) take the gains file
# and Table I as inputs and write one record each; l2gain_table gathers the records into
# results/tables/l2_gain.{csv,md} and the report section; l2gain_figure plots the table.

# (helpers l2gain_row, l2gain_design_params and L2_* in workflow/rules/common.smk)


rule l2gain_design:
    input:
        gains=lambda w: l2gain_row(w)[3],
        arm=ARM,
        code=l2gain_design_code,
    output:
        record=V.l2gain_path("{controller}", "{variant}", "{phase}", "json"),
        worst=V.l2gain_path("{controller}", "{variant}", "{phase}", "worst"),
    params:
        cfg=l2gain_design_params,
    log:
        "logs/l2gain/{controller}/{variant}/{phase}.log",
    wildcard_constraints:
        controller=V.wildcard(V.CONTROLLERS),
        variant=V.wildcard(sorted({r[2] for r in L2_ARM_ROWS})),
        phase=V.wildcard(sorted({r[1] for r in L2_ARM_ROWS})),
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate l2gain-design --controller {wildcards.controller} "
        "--phase {wildcards.phase} --variant {wildcards.variant} --gains {input.gains:q} "
        "--arm {input.arm:q} --params {params.cfg:q} --json {output.record:q} "
        "--worst {output.worst:q} > {log:q} 2>&1"


rule l2gain_mjls:
    input:
        gains=L2_MJLS_ROW[3],
        code=code("l2gain-mjls"),
    output:
        record=L2_MJLS_FILES["json"],
        worst=L2_MJLS_FILES["worst"],
    params:
        cfg=json.dumps({"l2gain": {"estimator": config["l2gain"]["estimator"],
                                   "mjls": config["l2gain"]["mjls"]},
                        "seed": config["seed"]}, sort_keys=True),
    log:
        "logs/l2gain/mjls.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate l2gain-mjls --gains {input.gains:q} --params {params.cfg:q} "
        "--json {output.record:q} --worst {output.worst:q} > {log:q} 2>&1"


rule l2gain_table:
    input:
        records=[V.l2gain_path(c, v, p, "json") for c, p, v, _ in L2_ROWS],
        code=code("l2gain-table"),
    output:
        csv=report(V.L2GAIN_TABLE[0], caption="../report/l2_gain_table.rst",
                   category="Beyond the paper", labels={"table": "L2 gains"}),
        md=V.L2GAIN_TABLE[1],
        section=V.L2GAIN_SECTION,
    log:
        "logs/l2gain/table.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate l2gain-table --inputs {input.records:q} --csv {output.csv:q} "
        "--md {output.md:q} --section {output.section:q} > {log:q} 2>&1"


rule l2gain_figure:
    input:
        table=V.L2GAIN_TABLE[0],
        code=code("l2gain-figure"),
    output:
        pdf=V.L2GAIN_FIGURE[0],
        png=report(V.L2GAIN_FIGURE[1], caption="../report/l2_gain_figure.rst",
                   category="Beyond the paper", labels={"figure": "L2 gains"}),
    params:
        style=json.dumps(config["figures"]["style"], sort_keys=True),
    log:
        "logs/l2gain/figure.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate l2gain-figure --table {input.table:q} --style {params.style:q} "
        "--pdf {output.pdf:q} --png {output.png:q} > {log:q} 2>&1"
