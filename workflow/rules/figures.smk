# Figures 2-21 of Sections VI-VII (replicate.figures). One job per figure, reading only
# parquet; its params hold the shared style and that figure's own options, so changing
# config figures.figNN reruns only figure NN. Fig. 1 (a photograph) is not reproducible.

# figure -> (folder, file stem) of its single parquet input: a trajectory
# results/trajectories/<experiment>/<controller>.parquet, or for Fig. 18 the Markov gains.
# Mirrors replicate.figures.FIGURE_SPECS (checked by tests/test_figures.py).
FIGURES = {
    "02": ("fully_actuated", "quasi_lpv"),
    "03": ("fully_actuated", "quasi_lpv"),
    "04": ("fully_actuated", "game_theory"),
    "05": ("fully_actuated", "game_theory"),
    "06": ("underactuated", "quasi_lpv"),
    "07": ("underactuated", "quasi_lpv"),
    "08": ("underactuated", "game_theory"),
    "09": ("underactuated", "game_theory"),
    "10": ("fault_no_brakes", "quasi_lpv"),
    "11": ("fault_no_brakes", "quasi_lpv"),
    "12": ("fault_no_brakes", "game_theory"),
    "13": ("fault_no_brakes", "game_theory"),
    "14": ("fault_brakes", "quasi_lpv"),
    "15": ("fault_brakes", "quasi_lpv"),
    "16": ("fault_brakes", "game_theory"),
    "17": ("fault_brakes", "game_theory"),
    "18": ("markov", "uarm2"),
    "19": ("markov_fault", "markovian"),
    "20": ("markov_fault", "markovian"),
    "21": ("markov_fault", "markovian"),
}
# Fig. 18 reads the gains (results/gains/markov/uarm2.parquet), the others a trajectory.
FIGURE_INPUTS = {
    fig: f"results/{'gains' if fig == '18' else 'trajectories'}/{folder}/{stem}.parquet"
    for fig, (folder, stem) in FIGURES.items()
}


rule figure:
    input:
        data=lambda w: FIGURE_INPUTS[w.fig],
    output:
        pdf="figures/fig{fig}.pdf",
        png="figures/fig{fig}.png",
    params:
        style=lambda w: json.dumps(config["figures"]["style"], sort_keys=True),
        opts=lambda w: json.dumps(config["figures"].get(f"fig{w.fig}", {}), sort_keys=True),
    log:
        "logs/figure/fig{fig}.log",
    wildcard_constraints:
        fig="|".join(FIGURES),
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate figure --fig {wildcards.fig} --inputs {input.data:q} "
        "--style {params.style:q} --opts {params.opts:q} "
        "--pdf {output.pdf:q} --png {output.png:q} > {log:q} 2>&1"


rule all_figures:
    input:
        pdf=expand("figures/fig{fig}.pdf", fig=sorted(FIGURES)),
        png=expand("figures/fig{fig}.png", fig=sorted(FIGURES)),
