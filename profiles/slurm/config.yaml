# SLURM profile (snakemake-executor-plugin-slurm; `pip install snakemake-executor-plugin-slurm`).
#   snakemake --profile profiles/slurm --configfile profiles/slurm/large_study.yaml
# Every job is one `sbatch` on the shared file system; the shards of the Monte Carlo study
# (rule robustness_shard) are independent jobs, each reading only its declared inputs. Set
# your account and partition below (or with --default-resources on the command line).
# Resources: runtime in minutes, mem_mb in MB, for the shipped configuration and the large
# study of large_study.yaml (shard_size 500); a robustness_shard holds every run of its plants
# in memory: about 1.6 MB per plant and study that is not deterministic (A-ROB-14).
executor: slurm
jobs: 200
latency-wait: 60
retries: 1
rerun-incomplete: true
printshellcmds: true
default-resources:
  slurm_account: "<your account>"
  slurm_partition: "<your partition>"
  runtime: 15
  mem_mb: 2000
  cpus_per_task: 1
set-resources:
  # the paper's designs, runs, figures and tables
  table1: {runtime: 5, mem_mb: 1000}
  table2: {runtime: 5, mem_mb: 1000}
  table3: {runtime: 5, mem_mb: 1000}
  table4: {runtime: 5, mem_mb: 1000}
  game_theory_gains: {runtime: 5, mem_mb: 1000}
  quasi_lpv_gains: {runtime: 30, mem_mb: 4000}
  quasi_lpv_variant_gains: {runtime: 30, mem_mb: 4000}
  # the quasi-LPV readings (workflow/rules/quasi_lpv_readings.smk, outside the default run)
  quasi_lpv_reading_gains: {runtime: 30, mem_mb: 4000}
  quasi_lpv_reading_simulate: {runtime: 10, mem_mb: 2000}
  quasi_lpv_reading_friction: {runtime: 30, mem_mb: 4000}
  quasi_lpv_readings_table: {runtime: 10, mem_mb: 2000}
  markov_gains: {runtime: 15, mem_mb: 2000}
  simulate: {runtime: 10, mem_mb: 1500}
  disturbance_ratio: {runtime: 5, mem_mb: 1000}
  figure: {runtime: 5, mem_mb: 1500}
  compare: {runtime: 10, mem_mb: 2000}
  quasi_lpv_envelope: {runtime: 10, mem_mb: 2000}
  markov_reading_gains: {runtime: 15, mem_mb: 2000}
  markov_reading_lmi: {runtime: 30, mem_mb: 4000}
  markov_reading_simulate: {runtime: 10, mem_mb: 1500}
  markov_readings_table: {runtime: 5, mem_mb: 1000}
  l2gain_design: {runtime: 30, mem_mb: 3000}
  l2gain_mjls: {runtime: 30, mem_mb: 3000}
  l2gain_table: {runtime: 5, mem_mb: 1000}
  l2gain_figure: {runtime: 5, mem_mb: 1500}
  # the sensitivity study (workflow/rules/sensitivity.smk): the default rules reused per variant
  sens_game_theory_gains: {runtime: 5, mem_mb: 1000}
  sens_quasi_lpv_gains: {runtime: 30, mem_mb: 4000}
  sens_markov_gains: {runtime: 15, mem_mb: 2000}
  sens_simulate: {runtime: 10, mem_mb: 1500}
  sens_evaluate: {runtime: 15, mem_mb: 3000}
  sens_gather: {runtime: 10, mem_mb: 2000}
  sens_plot: {runtime: 10, mem_mb: 2000}
  sens_report: {runtime: 10, mem_mb: 2000}
  # the Monte Carlo study (workflow/rules/robustness.smk)
  robustness_plants: {runtime: 15, mem_mb: 4000}
  robustness_shard: {runtime: 60, mem_mb: 8000}
  robustness_gather: {runtime: 30, mem_mb: 16000}
  robustness_plot: {runtime: 20, mem_mb: 8000}
  robustness_report: {runtime: 20, mem_mb: 8000}
  # the verdicts study (workflow/rules/verdicts.smk, outside the default run): one job per run
  # set (72) on every plant of verdicts.plants; a run set holds every plant's full trajectory
  # in memory (about 0.3 MB per plant at Ts = 5 ms). Measured at 32 plants (A-VER-3): a run
  # set 2-13 s, an evaluate job (20 cells) 20-29 s. At 1e4 plants a run set takes about
  # 15 min and 3 GB (the figures below); a verdicts_evaluate job reads only its shard's rows
  # (verdicts.shard_size plants) of the 46 run sets of its reading: about 14 MB per plant, so
  # set shard_size 250 (about 3.5 GB, 20 cells x 250 plants, about 3 min) for 1e4 plants.
  verdicts_plants: {runtime: 5, mem_mb: 2000}
  verdicts_runs: {runtime: 60, mem_mb: 6000}
  verdicts_evaluate: {runtime: 30, mem_mb: 6000}
  verdicts_evaluate_variant: {runtime: 30, mem_mb: 6000}   # one cell per shard
  verdicts_summary: {runtime: 30, mem_mb: 16000}
  verdicts_plot: {runtime: 10, mem_mb: 4000}
  # the general-fault study (workflow/rules/general_faults.smk, outside the default run;
  # its game-theory and quasi-LPV designs are jobs of game_theory_gains and quasi_lpv_gains)
  markov_general_gains: {runtime: 30, mem_mb: 4000}
  markov_general_check: {runtime: 60, mem_mb: 8000}
  simulate_fault: {runtime: 10, mem_mb: 1500}
  general_faults_report: {runtime: 10, mem_mb: 2000}
  general_faults_figure: {runtime: 5, mem_mb: 1500}
