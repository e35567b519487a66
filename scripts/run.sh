#!/usr/bin/env bash
# The main job: sets up .venv when missing, then simulates the default scenario
# (3 UAVs, mixing law) and writes metrics.json and the plots to ./out/default.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
source scripts/venv.sh
formation-sim config/scenarios/default.yaml --out out/default "$@"
