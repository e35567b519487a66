#!/usr/bin/env bash
# The test command: sets up .venv when missing, lints, type-checks the core (mypy.ini),
# checks the packaging (the wheel alone in a fresh venv: scripts/ci_wheel.sh; a colcon
# build: scripts/ci_colcon.sh), runs the whole suite. Arguments go to pytest in place of
# the whole test folder, and the packaging checks are then skipped unless FF_PACKAGING=1
# (FF_PACKAGING=0 skips them always).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
source scripts/venv.sh
ruff check formation_follower scripts research benchmarks test launch
mypy  # strict on formation_follower/core (mypy.ini)
if [ "${FF_PACKAGING:-$([ $# -eq 0 ] && echo 1 || echo 0)}" = 1 ]; then
  bash scripts/ci_wheel.sh
  bash scripts/ci_colcon.sh
fi
# the given tests only; the whole suite without arguments
if [ $# -eq 0 ]; then set -- test; fi
python -m pytest -q -p no:cacheprovider "$@"
