# The rules' software environment for `snakemake --sw-deps conda` (e.g. on a cluster without
# the project's .venv): Python 3.11 plus the hash-pinned lock and cagepipe itself.
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - --require-hashes
      - -r ../../environment.lock
