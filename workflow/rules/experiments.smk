# The experiments of Sections VI-VII: one simulation per run (experiment, controller) of
# replicate.core.vocabulary.RUNS.


rule simulate:
    input:
        unpack(simulation_gains),
        arm=ARM,
        code=simulation_code,
    output:
        trajectory=V.TRAJECTORY_PATTERN,
    params:
        cfg=lambda w: simulation_params(w.experiment),
        gains=lambda w: key_file_args(simulation_gains(w)),
    log:
        "logs/simulate/{experiment}/{controller}.log",
    wildcard_constraints:
        experiment=V.wildcard(V.EXPERIMENTS),
        controller=V.wildcard(V.CONTROLLERS),
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate simulate --experiment {wildcards.experiment} "
        "--controller {wildcards.controller} --gains {params.gains} "
        "--params {params.cfg:q} --arm {input.arm:q} --out {output.trajectory:q} > {log} 2>&1"


rule disturbance_ratio:
    input:
        trajectories=[V.trajectory_path(e, c) for e, c in V.RUNS
                      if e in V.DISTURBANCE_EXPERIMENTS],
        reference=reference("disturbance_ratio.csv"),
        code=code("disturbance-ratio"),
    output:
        table=report(V.DISTURBANCE_TABLE, caption="../report/disturbance_ratio.rst",
                     category="Comparison with the paper"),
    log:
        "logs/disturbance_ratio.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate disturbance-ratio --trajectories {input.trajectories:q} "
        "--reference {input.reference:q} --out {output.table:q} > {log} 2>&1"
