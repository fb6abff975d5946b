#!/usr/bin/env bash
# Set up (scripts/setup.sh) and run the whole check: ruff, then the test suite in two processes (a test
# module stays in one process, so its module-wide fixtures are made once).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
. .venv/bin/activate
ruff check .
python -m pytest -n 2 --dist loadfile "$@"
