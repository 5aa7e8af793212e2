# Quasi-LPV H-infinity synthesis of one control phase (Section IV).
# The params hold exactly the config slice the design depends on: the phase's
# quasi_lpv section, the solver and the seed of the certificate's random points.
# quasi_lpv_gains makes the stored (certified) design of any phase: the paper's three and the
# four of faults in joints 1 and 3 (issue 15, general_faults.smk; slice
# general_faults.quasi_lpv[phase]); quasi_lpv_variant_gains the paper's
# zero-velocity variant from the same slice; quasi_lpv_envelope checks the quasi-LPV runs
# against the certified envelope (A-QLPV-3, A-QLPV-14).

QLPV_VARIANT = V.QUASI_LPV_VARIANTS[1]


rule quasi_lpv_gains:
    input:
        arm=ARM,
        code=code("synth-quasi-lpv"),
    output:
        gains=V.gains_pattern("quasi_lpv"),
    params:
        cfg=lambda w: design_params("quasi_lpv", w.phase),
    log:
        "logs/quasi_lpv_gains/{phase}.log",
    wildcard_constraints:
        phase=V.wildcard(F.GENERAL_PHASES),
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate synth-quasi-lpv --phase {wildcards.phase} "
        "--params {params.cfg:q} --arm {input.arm:q} --out {output.gains:q} > {log} 2>&1"


rule quasi_lpv_variant_gains:
    input:
        arm=ARM,
        code=code("synth-quasi-lpv"),
    output:
        gains=V.quasi_lpv_variant_pattern(QLPV_VARIANT),
    params:
        cfg=lambda w: design_params("quasi_lpv", w.phase),
        variant=QLPV_VARIANT,
    log:
        f"logs/quasi_lpv_gains/{{phase}}_{QLPV_VARIANT}.log",
    wildcard_constraints:
        phase=V.wildcard(V.PHASES),
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate synth-quasi-lpv --phase {wildcards.phase} "
        "--variant {params.variant} --params {params.cfg:q} --arm {input.arm:q} "
        "--out {output.gains:q} > {log} 2>&1"


QLPV_FILES = {v: {p: V.quasi_lpv_gains_path(p, v) for p in V.PHASES}
              for v in V.QUASI_LPV_VARIANTS}


rule quasi_lpv_envelope:
    input:
        gains=list(QLPV_FILES[V.QUASI_LPV_VARIANTS[0]].values()),
        variant_gains=list(QLPV_FILES[QLPV_VARIANT].values()),
        trajectories=[V.trajectory_path(e, c) for e, c in V.QUASI_LPV_RUNS],
        arm=ARM,
        code=code("quasi-lpv-envelope"),
    output:
        table=report(V.QUASI_LPV_ENVELOPE_TABLE, caption="../report/quasi_lpv_envelope.rst",
                     category="Quasi-LPV certificate"),
        section=V.QUASI_LPV_ENVELOPE_SECTION,
    params:
        gains=key_file_args(QLPV_FILES[V.QUASI_LPV_VARIANTS[0]]),
        variant_gains=key_file_args(QLPV_FILES[QLPV_VARIANT]),
    log:
        "logs/quasi_lpv_envelope.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate quasi-lpv-envelope --gains {params.gains} "
        "--variant-gains {params.variant_gains} --trajectories {input.trajectories:q} "
        "--arm {input.arm:q} --table {output.table:q} --section {output.section:q} "
        "> {log} 2>&1"
