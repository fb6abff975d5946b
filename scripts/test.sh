#!/usr/bin/env bash
# Set up (scripts/setup.sh) and run the whole check: ruff, then the test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
. .venv/bin/activate
ruff check .
python -m pytest "$@"
