# Software of every rule, for `snakemake --use-conda` (not exercised in this repository's tests: the
# Makefile's virtual environment from requirements.txt is what runs here).  LIGGGHTS is not on
# conda-forge: install the Debian package `liggghts` (OpenMPI) on the machine, as `make setup` does.
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -r ../../requirements.txt
