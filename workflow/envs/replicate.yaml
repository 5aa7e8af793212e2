# Software of every rule: the `replicate` package and its dependencies (pyproject.toml).
# Used only with `snakemake --use-conda`; the Quick start installs the same with pip.
channels:
  - conda-forge
dependencies:
  - python>=3.11
  - pip
  - pip:
      - -e ../..
