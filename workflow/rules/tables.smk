# Tables I-IV (replicate.tables) -> results/tables/tableN.csv + .md.
# Reference values come from data/reference (config compare.reference_dir); the reference
# tables a rule reads are its inputs, so editing one reruns that table.


rule table1:
    input:
        parameters=config["model"]["parameters"],
    output:
        csv="results/tables/table1.csv",
        md="results/tables/table1.md",
    log:
        "logs/table1/table1.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate table1 --parameters {input.parameters:q} "
        "--csv {output.csv:q} --md {output.md:q} > {log:q} 2>&1"


rule table2:
    input:
        gains=expand(
            "results/gains/{controller}/{phase}.parquet",
            controller=["quasi_lpv", "game_theory"],
            phase=["AAA", "APA_u", "APA_l"],
        ),
        reference=expand(
            "{ref}/{name}",
            ref=config["compare"]["reference_dir"],
            name=["table2_gamma.csv", "gamma.csv"],
        ),
    output:
        csv="results/tables/table2.csv",
        md="results/tables/table2.md",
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
        gains="results/gains/markov/uarm2.parquet",
        reference=expand(
            "{ref}/table3_linearization.csv", ref=config["compare"]["reference_dir"]
        ),
    output:
        csv="results/tables/table3.csv",
        md="results/tables/table3.md",
    log:
        "logs/table3/table3.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate tables --table 3 --inputs {input.gains:q} "
        "--reference {input.reference:q} --csv {output.csv:q} --md {output.md:q} "
        "> {log:q} 2>&1"


rule table4:
    input:
        trajectories=[
            "results/trajectories/fault_brakes/game_theory.parquet",
            "results/trajectories/fault_brakes/quasi_lpv.parquet",
            "results/trajectories/markov_fault/markovian.parquet",
        ],
        reference=expand("{ref}/table4_energy.csv", ref=config["compare"]["reference_dir"]),
    output:
        csv="results/tables/table4.csv",
        md="results/tables/table4.md",
    log:
        "logs/table4/table4.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate tables --table 4 --inputs {input.trajectories:q} "
        "--reference {input.reference:q} --csv {output.csv:q} --md {output.md:q} "
        "> {log:q} 2>&1"
