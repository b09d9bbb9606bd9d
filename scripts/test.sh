#!/usr/bin/env bash
# Set up .venv from environment.lock, then run lint and the test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/env.sh
export PATH="$PWD/.venv/bin:$PATH"
ruff check .
ruff format --check .
snakemake --lint --cores 1
exec python -m pytest -n "${PYTEST_WORKERS:-2}" --dist loadfile "$@"
