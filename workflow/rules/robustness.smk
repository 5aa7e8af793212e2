# The Monte Carlo study of the robustness claims (issue 11; replicate.studies.robustness.study*): every run
# of Sections VI-VII on plants sampled with a fixed seed (config robustness.study), for the
# main study and each item study. robustness_plants samples the plants; the plants are
# scattered into shards of robustness.study.shard_size plants (Snakemake's scattergather),
# each an independent job that simulates every run on its plants and evaluates every claim
# and number on each plant; robustness_gather stacks the shards; robustness_plot and
# robustness_report draw and describe the distributions. The default run makes a modest
# study; a cluster study of 1e4-1e5 plants: README, profiles/slurm.
from replicate.studies.robustness import study as R

ROB = config["robustness"]
ROB_STUDY = {k: v for k, v in ROB.items() if k != "summary"}  # what the simulations read
ROB_ITEMS = {name: V.robustness_item_plants(name) for name in ROB["study"]["item_studies"]}
ROB_BAND_RUNS = [V.trajectory_path(e, c) for e, c in V.RUNS
                 if e in V.ROBUSTNESS_BAND_EXPERIMENTS]
ROB_COMPARE = {k: config["compare"][k] for k in ("claim_params", "energy_method")}


scattergather:
    robustness=R.shard_count(ROB["study"]),


rule robustness_plants:
    input:
        arm=ARM,
        code=code("robustness-plants"),
    output:
        plants=V.ROBUSTNESS_PLANTS,
        item_plants=list(ROB_ITEMS.values()),
    params:
        # the plants do not depend on the shard size: another size reshards the same plants
        cfg=json.dumps(R.sampling_section(ROB_STUDY), sort_keys=True),
        item_files=key_file_args(ROB_ITEMS),
    log:
        "logs/robustness/plants.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate robustness-plants --params {params.cfg:q} --arm {input.arm:q} "
        "--out {output.plants:q} --items {params.item_files} > {log:q} 2>&1"


rule robustness_shard:
    input:
        plants=V.ROBUSTNESS_PLANTS,
        item_plants=list(ROB_ITEMS.values()),
        gains=V.all_gains(),
        arm=ARM,
        reference=reference("claims.csv"),
        code=code("robustness-shard", *V.CONTROLLER_MODULES.values()),
    output:
        **{kind: V.robustness_shard_path(kind) for kind in V.ROBUSTNESS_KINDS},
    params:
        cfg=json.dumps({"experiments": config["experiments"],
                        "simulation": config["simulation"], "brakes": config["brakes"],
                        "plant": config["plant"], "robustness": ROB_STUDY,
                        "compare": ROB_COMPARE}, sort_keys=True),
        item_files=key_file_args(ROB_ITEMS),
    log:
        "logs/robustness/shard/{scatteritem}.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate robustness-shard --params {params.cfg:q} "
        "--scatteritem {wildcards.scatteritem} --plants {input.plants:q} "
        "--items {params.item_files} --gains {input.gains:q} --arm {input.arm:q} "
        "--reference {input.reference:q} --study-metrics {output.study_metrics:q} "
        "--claims {output.claims:q} --numbers {output.numbers:q} --band {output.band:q} "
        "> {log:q} 2>&1"


rule robustness_gather:
    input:
        **{kind: gather.robustness(V.robustness_shard_path(kind))
           for kind in V.ROBUSTNESS_KINDS},
        code=code("robustness-gather"),
    output:
        metrics=V.ROBUSTNESS_METRICS_TABLE,
        **V.ROBUSTNESS_TABLES,
    params:
        cfg=json.dumps(ROB_STUDY, sort_keys=True),
    log:
        "logs/robustness/gather.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate robustness-gather --params {params.cfg:q} "
        "--study-metrics-in {input.study_metrics:q} --claims-in {input.claims:q} "
        "--numbers-in {input.numbers:q} --band-in {input.band:q} "
        "--metrics {output.metrics:q} --study-metrics {output.study_metrics:q} "
        "--claims {output.claims:q} --numbers {output.numbers:q} --band {output.band:q} "
        "> {log:q} 2>&1"


rule robustness_plot:
    input:
        study_metrics=V.ROBUSTNESS_TABLES["study_metrics"],
        band=V.ROBUSTNESS_TABLES["band"],
        nominal=ROB_BAND_RUNS,
        code=code("robustness-plot"),
    output:
        pdf=[V.robustness_figure(n)[0] for n in V.ROBUSTNESS_FIGURES],
        png=[
            report(V.robustness_figure(n)[1], caption="../report/robustness_band.rst"
                   if n == V.ROBUSTNESS_BAND_FIGURE else "../report/robustness_metrics.rst",
                   category="Robustness over uncertain plants", labels={"figure": n})
            for n in V.ROBUSTNESS_FIGURES
        ],
    params:
        style=lambda w: json.dumps(config["figures"]["style"], sort_keys=True),
        cfg=json.dumps(ROB, sort_keys=True),
    log:
        "logs/robustness/plot.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate robustness-plot --study-metrics {input.study_metrics:q} "
        "--band {input.band:q} --nominal {input.nominal:q} --style {params.style:q} "
        "--params {params.cfg:q} --pdf {output.pdf:q} --png {output.png:q} > {log:q} 2>&1"


rule robustness_report:
    input:
        study_metrics=V.ROBUSTNESS_TABLES["study_metrics"],
        claims=V.ROBUSTNESS_TABLES["claims"],
        numbers=V.ROBUSTNESS_TABLES["numbers"],
        trajectories=[V.trajectory_path(e, c) for e, c in V.RUNS],
        gains=V.all_gains(),
        reference=reference("claims.csv", "table4_energy.csv", "disturbance_ratio.csv"),
        code=code("robustness-report"),
    output:
        section=V.ROBUSTNESS_SECTION,
    params:
        cfg=json.dumps({"robustness": ROB, "compare": ROB_COMPARE,
                        "experiments": {e: config["experiments"][e]
                                        for e in V.DISTURBANCE_EXPERIMENTS}}, sort_keys=True),
        figures=" ".join(V.robustness_figure(n)[1] for n in V.ROBUSTNESS_FIGURES),  # linked
    log:
        "logs/robustness/report.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate robustness-report --params {params.cfg:q} "
        "--study-metrics {input.study_metrics:q} --claims {input.claims:q} "
        "--numbers {input.numbers:q} --trajectories {input.trajectories:q} "
        "--gains {input.gains:q} --reference {input.reference:q} "
        "--figures {params.figures} --out {output.section:q} > {log:q} 2>&1"
