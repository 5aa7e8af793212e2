# Figures 2-21 of Sections VI-VII (replicate.paper.figures). One job per figure, reading only
# parquet (replicate.core.vocabulary.FIGURES says which); its params hold the shared style and
# that figure's own options, so changing config figures.figNN reruns only figure NN.
# Fig. 1 (a photograph) is not reproducible.


rule figure:
    input:
        data=lambda w: V.FIGURES[w.fig].input_path,
        code=code("figure"),
    output:
        pdf="figures/fig{fig}.pdf",
        png=report(
            "figures/fig{fig}.png",
            caption="../report/figure.rst",
            category="Figures of the paper",
            subcategory=lambda w: V.FIGURES[w.fig].section,
            labels=lambda w: {"figure": f"Fig. {int(w.fig)}",
                              "shows": V.FIGURES[w.fig].caption},
        ),
    params:
        style=lambda w: json.dumps(config["figures"]["style"], sort_keys=True),
        opts=lambda w: json.dumps(config["figures"][f"fig{w.fig}"], sort_keys=True),
    log:
        "logs/figure/fig{fig}.log",
    wildcard_constraints:
        fig=V.wildcard(V.FIGURES),
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate figure --fig {wildcards.fig} --inputs {input.data:q} "
        "--style {params.style:q} --opts {params.opts:q} "
        "--pdf {output.pdf:q} --png {output.png:q} > {log:q} 2>&1"


rule all_figures:
    input:
        [p for fig in V.FIGURES for p in V.figure_paths(fig)],
