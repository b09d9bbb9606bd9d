#!/usr/bin/env bash
# Set up .venv from environment.lock, then run the default Snakemake target (rule all).
# Extra arguments go to snakemake, e.g. `scripts/run.sh study` or `scripts/run.sh -n`.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/env.sh
export PATH="$PWD/.venv/bin:$PATH"
exec snakemake --cores "${CORES:-2}" "$@"
