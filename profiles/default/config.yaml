# Default Snakemake profile (picked up automatically from ./profiles/default).
# After an interruption (Ctrl-C), Snakemake 9 marks outputs of the jobs it stopped as
# incomplete; rerunning them is the right thing, so a plain `snakemake --cores 2` resumes.
rerun-incomplete: true
