# The one-at-a-time sensitivity study of the unstated choices (issue 14):
# `snakemake --cores 2 sensitivity`. Each variant of docs/choices.yaml is the shipped
# configuration with the keys of one choice changed. Its jobs are the default rules reused
# (`use rule ... with:`) with the variant's configuration slice and outputs under
# results/sensitivity/variants/<variant>/; a design or a run whose configuration slice --
# and whose inputs -- the variant leaves unchanged is not rerun: the variant reads the
# default run's file. Every variant's numbers and claims are evaluated, gathered into
# results/sensitivity/table.parquet and drawn as one tornado figure per headline number.


rule sensitivity:
    input:
        table=SENS_TABLE,
        figures=[p for q in SENS_HEADLINE for p in sens_figure(q)],
        section=SENS_SECTION,
    default_target: False


use rule game_theory_gains as sens_game_theory_gains with:
    output:
        gains=sens_pattern(V.gains_pattern("game_theory")),
    params:
        cfg=lambda w: design_params("game_theory", w.phase, sens_config(w.variant)),
    log:
        "logs/sensitivity/{variant}/game_theory_gains/{phase}.log",
    wildcard_constraints:
        phase=V.wildcard(V.PHASES),
        variant=SENS_WILDCARD,


use rule quasi_lpv_gains as sens_quasi_lpv_gains with:
    output:
        gains=sens_pattern(V.gains_pattern("quasi_lpv")),
    params:
        cfg=lambda w: design_params("quasi_lpv", w.phase, sens_config(w.variant)),
    log:
        "logs/sensitivity/{variant}/quasi_lpv_gains/{phase}.log",
    wildcard_constraints:
        phase=V.wildcard(V.PHASES),
        variant=SENS_WILDCARD,


use rule markov_gains as sens_markov_gains with:
    output:
        gains=sens_pattern(V.gains_path("markovian")),
    params:
        cfg=lambda w: design_params("markovian", cfg=sens_config(w.variant)),
    log:
        "logs/sensitivity/{variant}/markov_gains.log",
    wildcard_constraints:
        variant=SENS_WILDCARD,


use rule simulate as sens_simulate with:
    input:
        unpack(sens_simulation_gains),
        arm=ARM,
        code=simulation_code,
    output:
        trajectory=sens_pattern(V.TRAJECTORY_PATTERN),
    params:
        cfg=lambda w: simulation_params(w.experiment, sens_config(w.variant)),
        gains=lambda w: key_file_args(sens_simulation_gains(w)),
    log:
        "logs/sensitivity/{variant}/simulate/{experiment}/{controller}.log",
    wildcard_constraints:
        experiment=V.wildcard(V.EXPERIMENTS),
        controller=V.wildcard(V.CONTROLLERS),
        variant=SENS_WILDCARD,


rule sens_evaluate:
    input:
        gains=lambda w: [sens_gains(w.variant, c, p) for c, p in DESIGNS],
        trajectories=lambda w: [sens_trajectory(w.variant, e, c) for e, c in V.RUNS],
        reference=reference(*REFERENCE_FILES),
        code=code("sensitivity-evaluate"),
    output:
        numbers=S.variant_numbers(),
    params:
        cfg=lambda w: json.dumps(sens_config(w.variant)["compare"], sort_keys=True),
    log:
        "logs/sensitivity/{variant}/evaluate.log",
    wildcard_constraints:
        variant=SENS_WILDCARD,
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate sensitivity-evaluate --params {params.cfg:q} "
        "--reference {input.reference:q} --gains {input.gains:q} "
        "--trajectories {input.trajectories:q} --out {output.numbers:q} > {log:q} 2>&1"


rule sens_gather:
    input:
        default=S.variant_numbers(SENS_DEFAULT),
        numbers=[S.variant_numbers(v.name) for v in SENS_VARIANTS],
        code=code("sensitivity-gather"),
    output:
        table=SENS_TABLE,
    params:
        numbers=key_file_args((v.name, S.variant_numbers(v.name)) for v in SENS_VARIANTS),
    log:
        "logs/sensitivity/gather.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate sensitivity-gather --default {input.default:q} "
        "--numbers {params.numbers} --out {output.table:q} > {log:q} 2>&1"


rule sens_plot:
    input:
        table=SENS_TABLE,
        code=code("sensitivity-plot"),
    output:
        pdf=[sens_figure(q)[0] for q in SENS_HEADLINE],
        png=[
            report(sens_figure(q)[1], caption="../report/sensitivity.rst",
                   category="Sensitivity to the unstated choices")
            for q in SENS_HEADLINE
        ],
    params:
        quantities=" ".join(shlex.quote(q) for q in SENS_HEADLINE),
        style=lambda w: json.dumps(config["figures"]["style"], sort_keys=True),
    log:
        "logs/sensitivity/plot.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate sensitivity-plot --table {input.table:q} "
        "--quantities {params.quantities} --style {params.style:q} "
        "--pdf {output.pdf:q} --png {output.png:q} > {log:q} 2>&1"


rule sens_report:
    input:
        table=SENS_TABLE,
        figures=[sens_figure(q)[1] for q in SENS_HEADLINE],
        code=code("sensitivity-report"),
    output:
        section=report(SENS_SECTION, caption="../report/sensitivity.rst",
                       category="Sensitivity to the unstated choices"),
    params:
        cfg=lambda w: json.dumps(config["compare"], sort_keys=True),
    log:
        "logs/sensitivity/report.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate sensitivity-report --table {input.table:q} "
        "--params {params.cfg:q} --figures {input.figures:q} --out {output.section:q} "
        "> {log:q} 2>&1"
