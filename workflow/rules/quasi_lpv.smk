# Quasi-LPV H-infinity synthesis of one control phase (Section IV; issue 4).
# Output: results/gains/quasi_lpv/{AAA,APA_u,APA_l}.parquet (tidy gains + metadata).
# The params hold exactly the config slice the design depends on: the phase's
# quasi_lpv section, the solver and the seed of the certificate's random points.


rule quasi_lpv_gains:
    input:
        arm=config["model"]["parameters"],
    output:
        gains="results/gains/quasi_lpv/{phase}.parquet",
    params:
        cfg=lambda w: json.dumps(
            {
                **config["quasi_lpv"][w.phase],
                "solver": config["quasi_lpv"]["solver"],
                "seed": config["seed"],
            },
            sort_keys=True,
        ),
    log:
        "logs/quasi_lpv_gains/{phase}.log",
    wildcard_constraints:
        phase="AAA|APA_u|APA_l",
    conda:
        "../envs/replicate.yaml"
    shell:
        "python -m replicate synth-quasi-lpv --phase {wildcards.phase} "
        "--params {params.cfg:q} --out {output.gains:q} > {log} 2>&1"
