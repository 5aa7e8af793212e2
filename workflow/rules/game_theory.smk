# Game-theory H-infinity design of Section V / V-A, one job per control phase: the paper's three
# and the four of faults in joints 1 and 3 (issue 15, general_faults.smk; their slice is
# general_faults.game_theory[phase]).


rule game_theory_gains:
    input:
        code=code("synth-game-theory"),
    output:
        gains=V.gains_pattern("game_theory"),
    params:
        cfg=lambda w: design_params("game_theory", w.phase),
    log:
        "logs/game_theory_gains/{phase}.log",
    wildcard_constraints:
        phase=V.wildcard(F.GENERAL_PHASES),
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate synth-game-theory --phase {wildcards.phase} "
        "--params {params.cfg:q} --out {output.gains:q} > {log} 2>&1"
