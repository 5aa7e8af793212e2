# Game-theory H-infinity design of Section V / V-A, one rule run per control phase.


rule game_theory_gains:
    output:
        gains="results/gains/game_theory/{phase}.parquet",
    params:
        cfg=lambda w: json.dumps(config["game_theory"][w.phase], sort_keys=True),
    log:
        "logs/game_theory_gains/{phase}.log",
    wildcard_constraints:
        phase="AAA|APA_u|APA_l",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate synth-game-theory --phase {wildcards.phase} "
        "--params {params.cfg:q} --out {output.gains:q} > {log} 2>&1"
