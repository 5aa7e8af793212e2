# The general-fault study (issue 15): a free-joint fault in any joint. Outside the default
# run: `snakemake --cores 2 general_faults`. The 56-mode Markov model (AAA plus the unlocked
# and locked sets of each faulty joint), its coupled-Riccati design and LMI check, and the
# game-theory and quasi-LPV designs of the new phases (faults of joints 1 and 3: the rules
# game_theory_gains and quasi_lpv_gains, whose phases are all seven, F.GENERAL_PHASES).
from replicate.studies.general_faults import names as GF

GF_CFG = config["general_faults"]


rule general_faults:
    input:
        GF.general_outputs(),


rule markov_general_gains:
    input:
        transition=GF_CFG["markov"]["transition"],
        arm=MR.resolve(MK, MR.default_reading(MK))["design_parameters"],
        code=code("synth-markov-general"),
    output:
        gains=GF.GENERAL_MARKOV_GAINS,
    params:
        cfg=lambda w: json.dumps({"markov": MK, "general_faults": {"markov": GF_CFG["markov"]}},
                                 sort_keys=True),
    log:
        "logs/general_faults/markov_general_gains.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate synth-markov-general --params {params.cfg:q} "
        "--transition {input.transition:q} --arm {input.arm:q} --out {output.gains:q} "
        "> {log} 2>&1"


rule markov_general_check:
    input:
        gains=GF.GENERAL_MARKOV_GAINS,
        gains24=V.gains_path("markovian"),
        code=code("markov-general-check"),
    output:
        check=GF.GENERAL_MARKOV_LMI,
    params:
        cfg=lambda w: json.dumps(
            {"lmi_lumped": GF_CFG["markov"]["lmi_lumped"],
             **{k: MK[k] for k in ("gamma_bisection_tol", "gamma_max", "riccati_tol",
                                   "riccati_max_iter")}}, sort_keys=True),
    log:
        "logs/general_faults/markov_general_check.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate markov-general-check --gains {input.gains:q} "
        "--gains24 {input.gains24:q} --params {params.cfg:q} --out {output.check:q} "
        "> {log} 2>&1"


rule simulate_fault:
    input:
        unpack(lambda w: GF.general_run_gains(int(w.joint), w.scenario, w.controller)),
        arm=ARM,
        code=lambda w: code("simulate-fault", V.CONTROLLER_MODULES[w.controller]),
    output:
        trajectory="results/trajectories/fault_joint{joint}_{scenario}/{controller}.parquet",
    params:
        cfg=lambda w: json.dumps(
            {**json.loads(simulation_params(GF.SCENARIO_BASE[w.scenario])),
             "divergence": GF_CFG["divergence"]}, sort_keys=True),
        gains=lambda w: key_file_args(
            GF.general_run_gains(int(w.joint), w.scenario, w.controller)),
    log:
        "logs/general_faults/simulate/{joint}_{scenario}/{controller}.log",
    wildcard_constraints:
        joint=V.wildcard(str(j) for j in F.FAULT_JOINTS),
        scenario=V.wildcard(GF.GENERAL_SCENARIOS),
        controller=V.wildcard(V.CONTROLLERS),
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate simulate-fault --joint {wildcards.joint} "
        "--scenario {wildcards.scenario} --controller {wildcards.controller} "
        "--gains {params.gains} --params {params.cfg:q} --arm {input.arm:q} "
        "--out {output.trajectory:q} > {log} 2>&1"


GF_RUN_FILES = {f"{j}/{s}/{c}": GF.general_trajectory_path(j, s, c) for j, s, c in GF.GENERAL_RUNS}
GF_QLPV_FILES = {p: GF.general_phase_gains_path(V.PHASE_GAINS[1], p) for p in F.NEW_FAULT_PHASES
                 if (V.PHASE_GAINS[1], p) not in GF.NOT_DESIGNED}


rule general_faults_report:
    input:
        runs=list(GF_RUN_FILES.values()),
        gains=GF.GENERAL_MARKOV_GAINS,
        check=GF.GENERAL_MARKOV_LMI,
        qlpv=list(GF_QLPV_FILES.values()),
        code=code("general-faults-report"),
    output:
        csv=report(GF.GENERAL_MATRIX[0], caption="../report/general_faults.rst",
                   category="General faults"),
        md=GF.GENERAL_MATRIX[1],
        section=GF.GENERAL_SECTION,
    params:
        cfg=lambda w: json.dumps(
            {"experiments": {e: config["experiments"][e] for e in GF.SCENARIO_BASE.values()}},
            sort_keys=True),
        runs=key_file_args(GF_RUN_FILES),
        qlpv=key_file_args(GF_QLPV_FILES),
    log:
        "logs/general_faults/report.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate general-faults-report --runs {params.runs} "
        "--gains {input.gains:q} --check {input.check:q} --qlpv {params.qlpv} "
        "--params {params.cfg:q} "
        "--csv {output.csv:q} --md {output.md:q} --section {output.section:q} > {log} 2>&1"


rule general_faults_figure:
    input:
        runs=lambda w: list(GF.general_figure_runs(int(w.joint)).values()),
        code=code("general-faults-figure"),
    output:
        pdf="figures/general_faults/positions_joint{joint}.pdf",
        png=report("figures/general_faults/positions_joint{joint}.png",
                   caption="../report/general_faults_figure.rst", category="General faults"),
    params:
        style=lambda w: json.dumps(config["figures"]["style"], sort_keys=True),
        runs=lambda w: key_file_args(GF.general_figure_runs(int(w.joint))),
    log:
        "logs/general_faults/figure_joint{joint}.log",
    wildcard_constraints:
        joint=V.wildcard(str(j) for j in F.FAULT_JOINTS),
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate general-faults-figure --joint {wildcards.joint} "
        "--runs {params.runs} --style {params.style:q} --pdf {output.pdf:q} "
        "--png {output.png:q} > {log} 2>&1"
