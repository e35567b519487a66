#!/usr/bin/env bash
# scripts/ci_under_load.sh REPO [RUNS] [BRANCH]: the suite on a busy machine.
#
# RUNS (default 3) consecutive runs of `bash .ci/run`, each in a fresh clone of BRANCH
# (default main) of the git repository REPO (a path or URL), as CI runs it (CI=true, no
# standard input), with one busy process per core (2 here) running beside them. Prints a
# table of each run's exit status, wall time and closing line; the logs stay in the
# printed folder (the clones are removed after each run). Exit status 0 when every run
# passed.
set -euo pipefail
repo="${1:?usage: scripts/ci_under_load.sh REPO [RUNS] [BRANCH]}"
runs="${2:-3}"
branch="${3:-main}"
cores="$(nproc)"
out="$(mktemp -d "${TMPDIR:-/tmp}/ff-under-load.XXXXXX")"
busy=()
run_pid=""
stop_busy() {
  local p
  # an interrupted run: its whole session (pytest and the nodes it started)
  if [ -n "$run_pid" ]; then kill -TERM -- "-$run_pid" 2>/dev/null || true; fi
  for p in "${busy[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${busy[@]}"; do wait "$p" 2>/dev/null || true; done
  busy=()
}
trap stop_busy EXIT
# Ctrl-C / SIGTERM: leave through the EXIT trap too (the busy processes never outlive
# the script).
trap 'exit 130' INT
trap 'exit 143' TERM
# A busy loop of this shell's own (a subshell), not `python3 -c 'while True: pass'`: with a
# pyenv shim, $! would be the shim's bash and killing it would leave the python behind.
for _ in $(seq "$cores"); do
  ( while :; do :; done ) &
  busy+=("$!")
done
echo "[under-load] $cores busy processes (pids ${busy[*]}); logs in $out"

declare -a rcs walls lasts
for k in $(seq "$runs"); do
  clone="$out/clone$k"
  git clone -q --branch "$branch" "$repo" "$clone"
  t0=$(date +%s)
  set +e
  # In the background in a session of its own, waited for: a signal to this script is
  # handled at once (not after the run) and the EXIT trap stops the run's processes too.
  (cd "$clone" && CI=true exec setsid bash .ci/run </dev/null >"$out/run$k.log" 2>&1) &
  run_pid=$!
  wait "$run_pid"
  rc=$?
  run_pid=""
  set -e
  walls[k]=$(( $(date +%s) - t0 ))
  rcs[k]=$rc
  lasts[k]="$(grep -E "(passed|failed|error)" "$out/run$k.log" | tail -n 1 | cut -c1-70 || true)"
  echo "[under-load] run $k: exit ${rcs[k]} after ${walls[k]} s"
  rm -rf "$clone"
done
stop_busy

status=0
printf '\n| run | exit | wall [s] | closing line |\n| --- | --- | --- | --- |\n'
for k in $(seq "$runs"); do
  printf '| %s | %s | %s | %s |\n' "$k" "${rcs[k]}" "${walls[k]}" "${lasts[k]}"
  [ "${rcs[k]}" = 0 ] || status=1
done
echo "logs: $out/run<k>.log"
exit "$status"
