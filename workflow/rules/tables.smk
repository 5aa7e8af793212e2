# Tables I-IV (replicate.paper.tables) -> results/tables/tableN.csv + .md.
# Reference values come from data/reference (config compare.reference_dir); the reference
# tables a rule reads are its inputs, so editing one reruns that table.


rule table1:
    input:
        parameters=ARM,
        code=code("table1"),
    output:
        **table_outputs(1),
    log:
        "logs/table1/table1.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate table1 --parameters {input.parameters:q} "
        "--csv {output.csv:q} --md {output.md:q} > {log:q} 2>&1"


rule table2:
    input:
        gains=[V.gains_path(c, p) for c in V.TABLE2_CONTROLLERS for p in V.PHASES],
        reference=reference("table2_gamma.csv", "gamma.csv"),
        code=code("tables"),
    output:
        **table_outputs(2),
    log:
        "logs/table2/table2.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate tables --table 2 --inputs {input.gains:q} "
        "--reference {input.reference:q} --csv {output.csv:q} --md {output.md:q} "
        "> {log:q} 2>&1"


rule table3:
    input:
        gains=V.gains_path("markovian"),
        code=code("tables"),
    output:
        **table_outputs(3),
    log:
        "logs/table3/table3.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate tables --table 3 --inputs {input.gains:q} "
        "--csv {output.csv:q} --md {output.md:q} > {log:q} 2>&1"


rule table4:
    input:
        trajectories=[V.trajectory_path(e, c) for c, (e, _) in V.TABLE4_RUNS.items()],
        reference=reference("table4_energy.csv"),
        code=code("tables"),
    output:
        **table_outputs(4),
    params:
        cfg=lambda w: json.dumps({"energy_method": config["compare"]["energy_method"]}),
    log:
        "logs/table4/table4.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate tables --table 4 --inputs {input.trajectories:q} "
        "--reference {input.reference:q} --params {params.cfg:q} "
        "--csv {output.csv:q} --md {output.md:q} "
        "> {log:q} 2>&1"
