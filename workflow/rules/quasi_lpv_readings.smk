# Named readings of the quasi-LPV design (issue 23; config quasi_lpv.readings,
# replicate.studies.quasi_lpv_readings, A-QLPV-16..18). The default reading's designs and runs
# are the workflow's (quasi_lpv.smk, experiments.smk); every other reading gets its own
# designs (synth-quasi-lpv with its resolved phase settings) and quasi-LPV runs (simulate),
# and every reading and the game-theory designs a VI-A run on the friction-only plants of the
# robustness study. `snakemake --cores 1 quasi_lpv_readings` builds the table and the report
# section; the next default run appends the section (optional_sections, as the sensitivity).
# The helpers (QLPV_*, qlpv_*) are in common.smk.

rule quasi_lpv_reading_gains:
    input:
        arm=ARM,
        code=code("synth-quasi-lpv"),
    output:
        gains=QR.reading_gains_pattern(),
    params:
        cfg=lambda w: QR.design_json(QLPV, w.reading, w.phase, config["seed"]),
    log:
        "logs/quasi_lpv_readings/{reading}/gains_{phase}.log",
    wildcard_constraints:
        reading=V.wildcard(QLPV_OTHERS),
        phase=V.wildcard(V.PHASES),
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate synth-quasi-lpv --phase {wildcards.phase} "
        "--params {params.cfg:q} --arm {input.arm:q} --out {output.gains:q} > {log} 2>&1"


rule quasi_lpv_reading_simulate:
    input:
        unpack(lambda w: qlpv_reading_gains(w.reading, w.experiment)),
        arm=ARM,
        code=code("simulate", V.CONTROLLER_MODULES["quasi_lpv"]),
    output:
        trajectory=QR.reading_path("{reading}", "{experiment}.parquet"),
    params:
        cfg=lambda w: simulation_params(w.experiment),
        gains=lambda w: QR.name_file_args(qlpv_reading_gains(w.reading, w.experiment)),
    log:
        "logs/quasi_lpv_readings/{reading}/{experiment}.log",
    wildcard_constraints:
        reading=V.wildcard(QLPV_OTHERS),
        experiment=V.wildcard(QLPV_EXPERIMENTS),
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate simulate --experiment {wildcards.experiment} "
        "--controller quasi_lpv --gains {params.gains} --params {params.cfg:q} "
        "--arm {input.arm:q} --out {output.trajectory:q} > {log} 2>&1"


rule quasi_lpv_reading_friction:
    input:
        unpack(qlpv_friction_gains),
        plants=V.robustness_item_plants(QLPV_FRICTION),
        arm=ARM,
        code=code("quasi-lpv-reading-friction", V.CONTROLLER_MODULES["quasi_lpv"],
                  V.CONTROLLER_MODULES["game_theory"]),
    output:
        metrics=QR.friction_file("{reading}"),
    params:
        cfg=lambda w: qlpv_friction_params(),
        gains=lambda w: QR.name_file_args(qlpv_friction_gains(w)),
        controller=lambda w: "game_theory" if w.reading == "game_theory" else "quasi_lpv",
    log:
        "logs/quasi_lpv_readings/{reading}/friction.log",
    wildcard_constraints:
        reading=V.wildcard([*QLPV_READINGS, "game_theory"]),
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate quasi-lpv-reading-friction --controller {params.controller} "
        "--gains {params.gains} --plants {input.plants:q} --params {params.cfg:q} "
        "--arm {input.arm:q} --out {output.metrics:q} > {log} 2>&1"


QLPV_COMPARED = QR.compared_inputs(reference("claims.csv")[0])
QLPV_GAINS = {f"{r}/{p}": QR.gains_file(QLPV, r, p) for r in QLPV_READINGS for p in V.PHASES}
QLPV_RUNS = {f"{r}/{e}": QR.trajectory_file(QLPV, r, e) for r in QLPV_READINGS
             for e in QLPV_EXPERIMENTS}
QLPV_FRICTIONS = {r: QR.friction_file(r) for r in [*QLPV_READINGS, "game_theory"]}


rule quasi_lpv_readings_table:
    input:
        gains=list(QLPV_GAINS.values()),
        runs=list(QLPV_RUNS.values()),
        others=list(QLPV_COMPARED.values()),
        friction=list(QLPV_FRICTIONS.values()),
        reference=reference("gamma.csv", "claims.csv"),
        code=code("quasi-lpv-readings-table"),
    output:
        csv=report(QR.READINGS_TABLE[0], caption="../report/quasi_lpv_readings.rst",
                   category="Quasi-LPV readings"),
        md=QR.READINGS_TABLE[1],
        section=QR.READINGS_SECTION,
    params:
        cfg=lambda w: json.dumps(
            {"quasi_lpv": {k: QLPV[k] for k in ("reading", "readings")},
             "Ts": config["simulation"]["Ts"],
             "settling_band_deg": config["robustness"]["settling_band_deg"],
             "compare": {k: config["compare"][k] for k in ("claim_params", "energy_method")}},
            sort_keys=True),
        gains=QR.name_file_args(QLPV_GAINS),
        runs=QR.name_file_args(QLPV_RUNS),
        others=QR.name_file_args(QLPV_COMPARED),
        friction=QR.name_file_args(QLPV_FRICTIONS),
    log:
        "logs/quasi_lpv_readings/table.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate quasi-lpv-readings-table --params {params.cfg:q} "
        "--gains {params.gains} --runs {params.runs} --others {params.others} "
        "--friction {params.friction} --reference {input.reference:q} --csv {output.csv:q} "
        "--md {output.md:q} --section {output.section:q} > {log} 2>&1"


rule quasi_lpv_readings:
    input:
        rules.quasi_lpv_readings_table.output,
