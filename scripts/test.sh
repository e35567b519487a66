#!/usr/bin/env bash
# The test command: sets up .venv when missing, lints, runs the whole suite.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
source scripts/venv.sh
ruff check formation_follower scripts benchmarks test
python -m pytest -q -p no:cacheprovider "$@" test
