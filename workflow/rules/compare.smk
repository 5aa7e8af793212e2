# The comparison report (replicate.compare): every reference number of the paper against
# its reproduction, every claim against its metric, the errata and what is not
# reproduced. `snakemake --cores 2 compare` builds it (with everything upstream).

COMPARE_REFERENCE = config["compare"]["reference_dir"]
COMPARE_REFERENCE_FILES = [
    "table1_parameters.csv",
    "table2_gamma.csv",
    "gamma.csv",
    "table3_linearization.csv",
    "table4_energy.csv",
    "disturbance_ratio.csv",
    "positions_at_fault.csv",
    "claims.csv",
    "explanations.csv",
]
COMPARE_RUNS = [
    ("fully_actuated", "game_theory"),
    ("fully_actuated", "quasi_lpv"),
    ("underactuated", "game_theory"),
    ("underactuated", "quasi_lpv"),
    ("fault_no_brakes", "game_theory"),
    ("fault_no_brakes", "quasi_lpv"),
    ("fault_brakes", "game_theory"),
    ("fault_brakes", "quasi_lpv"),
    ("markov_fault", "markovian"),
]
# The assumptions register.
COMPARE_ASSUMPTIONS = ["docs/assumptions.md"]


rule compare:
    input:
        tables=expand("results/tables/table{n}.csv", n=[1, 2, 3, 4]),
        trajectories=[f"results/trajectories/{e}/{c}.parquet" for e, c in COMPARE_RUNS],
        gains=expand(
            "results/gains/{controller}/{phase}.parquet",
            controller=["game_theory", "quasi_lpv"],
            phase=["AAA", "APA_u", "APA_l"],
        )
        + ["results/gains/markov/uarm2.parquet"],
        reference=[f"{COMPARE_REFERENCE}/{f}" for f in COMPARE_REFERENCE_FILES],
        errata="data/errata.csv",
        assumptions=COMPARE_ASSUMPTIONS,
    output:
        report=report("results/comparison.md", category="Comparison with the paper"),
        headline="results/comparison_headline.md",
    params:
        cfg=lambda w: json.dumps(config["compare"], sort_keys=True),
    log:
        "logs/compare/compare.log",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate compare --params {params.cfg:q} "
        "--reference {input.reference:q} --tables {input.tables:q} "
        "--trajectories {input.trajectories:q} --gains {input.gains:q} "
        "--errata {input.errata:q} --assumptions {input.assumptions:q} "
        "--out {output.report:q} --headline {output.headline:q} > {log:q} 2>&1"
