# The experiments of Sections VI-VII: one simulation per (experiment, controller).


rule simulate:
    input:
        unpack(simulation_gains),
        arm=config["model"]["parameters"],
    output:
        trajectory="results/trajectories/{experiment}/{controller}.parquet",
    params:
        cfg=lambda w: simulation_params(w.experiment),
        gains=lambda w, input: " ".join(f"{k}={v}" for k, v in input.items() if k != "arm"),
    log:
        "logs/simulate/{experiment}/{controller}.log",
    wildcard_constraints:
        experiment="fully_actuated|underactuated|fault_no_brakes|fault_brakes|markov_fault",
        controller="game_theory|quasi_lpv|markovian",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate simulate --experiment {wildcards.experiment} "
        "--controller {wildcards.controller} --gains {params.gains} "
        "--params {params.cfg:q} --out {output.trajectory:q} > {log} 2>&1"


rule disturbance_ratio:
    input:
        fully_actuated=expand(
            "results/trajectories/fully_actuated/{c}.parquet", c=RUNS["fully_actuated"]
        ),
        underactuated=expand(
            "results/trajectories/underactuated/{c}.parquet", c=RUNS["underactuated"]
        ),
    output:
        table="results/disturbance_ratio.csv",
    log:
        "logs/disturbance_ratio.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate disturbance-ratio --trajectories {input.fully_actuated:q} "
        "{input.underactuated:q} --out {output.table:q} > {log} 2>&1"
