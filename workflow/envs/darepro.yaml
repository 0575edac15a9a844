# Software of every rule: darepro and its pinned dependencies (constraints.txt), from the
# repository this workflow belongs to. Used only with `snakemake --sdm conda`; the README's
# install command provides the same environment without conda.
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - "-c ../../constraints.txt"
      - "-e ../.."
