# Markov-jump H-infinity design of Section VII: 24-mode model, coupled Riccati synthesis
# with gamma bisection, gains for the VII-C simulation. The design has named readings
# (config markov.readings, replicate.studies.markov_readings.readings, A-MJ-12): the default one is the
# workflow's design (results/gains/markov/uarm2.parquet); every reading gets an LMI check,
# the others their own gains and VII-C run, and the readings table compares them all.
MK = config["markov"]
MARKOV_READINGS = MR.reading_names(MK)
MARKOV_OTHERS = MR.other_readings(MK)


rule markov_gains:
    input:
        transition=MK["transition"],
        arm=MR.resolve(MK, MR.default_reading(MK))["design_parameters"],
        code=code("synth-markov"),
    output:
        gains=V.gains_path("markovian"),
    params:
        cfg=lambda w: design_params("markovian"),
    log:
        "logs/markov_gains.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate synth-markov --params {params.cfg:q} "
        "--transition {input.transition:q} --arm {input.arm:q} --out {output.gains:q} "
        "> {log} 2>&1"


rule markov_reading_gains:
    input:
        transition=MK["transition"],
        arm=lambda w: MR.resolve(MK, w.reading)["design_parameters"],
        code=code("synth-markov"),
    output:
        gains=V.markov_reading_gains_path("{reading}"),
    params:
        cfg=lambda w: MR.settings_json(MK, w.reading),
    log:
        "logs/markov_reading_gains/{reading}.log",
    wildcard_constraints:
        reading=V.wildcard(MARKOV_OTHERS),
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate synth-markov --params {params.cfg:q} "
        "--transition {input.transition:q} --arm {input.arm:q} --out {output.gains:q} "
        "> {log} 2>&1"


rule markov_reading_lmi:
    input:
        gains=lambda w: MR.gains_file(MK, w.reading),
        reference=reference("gamma.csv"),
        code=code("markov-reading-lmi"),
    output:
        lmi=MR.lmi_file("{reading}"),
    log:
        "logs/markov_reading_lmi/{reading}.log",
    wildcard_constraints:
        reading=V.wildcard(MARKOV_READINGS),
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate markov-reading-lmi --gains {input.gains:q} "
        "--reference {input.reference:q} --out {output.lmi:q} > {log} 2>&1"


rule markov_reading_simulate:
    input:
        gains=V.markov_reading_gains_path("{reading}"),
        arm=ARM,
        code=code("simulate-markov-reading", "replicate.controllers.markov"),
    output:
        trajectory=V.markov_reading_path("{reading}",
                                         f"{V.MARKOV_READINGS_EXPERIMENT}.parquet"),
    params:
        cfg=lambda w: simulation_params(V.MARKOV_READINGS_EXPERIMENT),
    log:
        "logs/markov_reading_simulate/{reading}.log",
    wildcard_constraints:
        reading=V.wildcard(MARKOV_OTHERS),
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate simulate-markov-reading --reading {wildcards.reading} "
        "--gains {input.gains:q} --params {params.cfg:q} --arm {input.arm:q} "
        "--out {output.trajectory:q} > {log} 2>&1"


MARKOV_COMPARED = MR.compared_runs(reference("claims.csv")[0])


rule markov_readings_table:
    input:
        gains=[MR.gains_file(MK, r) for r in MARKOV_READINGS],
        lmi=[MR.lmi_file(r) for r in MARKOV_READINGS],
        trajectories=[MR.trajectory_file(MK, r) for r in MARKOV_READINGS],
        runs=list(MARKOV_COMPARED.values()),
        reference=reference("gamma.csv", "positions_at_fault.csv", "table4_energy.csv",
                            "claims.csv"),
        code=code("markov-readings-table"),
    output:
        csv=report(V.MARKOV_READINGS_TABLE[0], caption="../report/markov_readings.rst",
                   category="Markov readings"),
        md=V.MARKOV_READINGS_TABLE[1],
        section=V.MARKOV_READINGS_SECTION,
    params:
        cfg=lambda w: json.dumps(
            {"markov": {k: MK[k] for k in ("Ts", "reading", "readings", "gamma_account")},
             "experiment": config["experiments"][V.MARKOV_READINGS_EXPERIMENT],
             "compare": {k: config["compare"][k] for k in ("claim_params", "energy_method")}},
            sort_keys=True),
        gains=key_file_args({r: MR.gains_file(MK, r) for r in MARKOV_READINGS}),
        lmi=key_file_args({r: MR.lmi_file(r) for r in MARKOV_READINGS}),
        trajectories=key_file_args({r: MR.trajectory_file(MK, r) for r in MARKOV_READINGS}),
        runs=key_file_args(MARKOV_COMPARED),
    log:
        "logs/markov_readings_table.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate markov-readings-table --params {params.cfg:q} "
        "--gains {params.gains} --lmi {params.lmi} --trajectories {params.trajectories} "
        "--runs {params.runs} --reference {input.reference:q} --csv {output.csv:q} "
        "--md {output.md:q} --section {output.section:q} > {log} 2>&1"
