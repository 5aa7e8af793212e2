# Replication of Siqueira & Terra (2004), "Nonlinear and Markovian H-infinity controls of
# underactuated manipulators", IEEE TCST 12(6). This file only wires the workflow: the
# logic lives in the installed package `replicate` (rules call `python -m replicate ...`).

from snakemake.utils import min_version, validate

from replicate.config import schema_json

min_version("8.0")


configfile: "config/config.yaml"


# config/schema.yaml (descriptions and defaults), given to validate as its JSON rendering,
# kept in .snakemake/replicate/ on the YAML's hash: Snakemake reads JSON in milliseconds and
# the 72 kB YAML in 0.4 s at each parse (issue 24)
validate(config, schema_json(workflow.basedir))


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"


rule all:
    input:
        V.final_outputs(),
    default_target: True


include: "workflow/rules/tables.smk"
include: "workflow/rules/game_theory.smk"
include: "workflow/rules/quasi_lpv.smk"
include: "workflow/rules/quasi_lpv_readings.smk"
include: "workflow/rules/markov.smk"
include: "workflow/rules/experiments.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/compare.smk"
include: "workflow/rules/l2gain.smk"
include: "workflow/rules/sensitivity.smk"
include: "workflow/rules/robustness.smk"
include: "workflow/rules/general_faults.smk"
include: "workflow/rules/verdicts.smk"
