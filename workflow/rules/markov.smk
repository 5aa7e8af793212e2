# Markov-jump H-infinity design of Section VII (issue 5): 24-mode model, coupled Riccati
# synthesis with gamma bisection, gains for the VII-C simulation.
# `json` and `config` come from the top-level Snakefile / common.smk.


rule markov_gains:
    input:
        transition=config["markov"]["transition"],
        arm=config["model"]["parameters"],
    output:
        gains="results/gains/markov/uarm2.parquet",
    params:
        cfg=lambda w: json.dumps(config["markov"], sort_keys=True),
    log:
        "logs/markov_gains.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate synth-markov --params {params.cfg:q} "
        "--transition {input.transition:q} --out {output.gains:q} > {log} 2>&1"
