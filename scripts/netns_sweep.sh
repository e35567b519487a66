#!/usr/bin/env bash
# formation-sweep across two "hosts": two Linux network namespaces joined by a veth pair
# (the set-up of scripts/netns_sim.sh, with its own names and subnet).
#
#   sudo scripts/netns_sweep.sh [--out DIR] [--scenario FILE] [--port P] [--workers-b K]
#
# Host A (namespace ffswA, 10.201.0.1/24) runs `dask scheduler` and one `dask worker`;
# host B (ffswB, 10.201.0.2/24) runs K more workers (default 1), which reach the
# scheduler across the veth. Then:
#
# 1. waits (bounded) until the scheduler sees 1 + K workers;
# 2. runs `formation-sweep --scheduler tcp://10.201.0.1:P` in A: a small sweep
#    (formation.size = 3,4 x follower.file = exact.yaml,mixing.yaml x seeds 0-1,
#    4 simulated s, camera noise 1 px so the seed matters) -> DIR/netns/;
# 3. runs the same sweep on a local cluster of 2 workers in the root namespace
#    -> DIR/local/;
# 4. compares the two tables (every column but the wall-time ones and the worker) and
#    prints which worker ran how many runs (the `worker` column);
# 5. tears everything down on exit (trap): the processes in the namespaces (by pid),
#    then the namespaces (which takes the veth pair with them).
#
# Needs root (ip netns) and iproute2. Python: $PYTHON, else .venv/bin/python (with dask
# and distributed from requirements.txt), else python3. Exit status 0 when the tables
# are equal.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=scripts/netns_pair.sh
source "$ROOT/scripts/netns_pair.sh"
OUT="$ROOT/out/netns_sweep"
SCENARIO="$ROOT/config/scenarios/default.yaml"
PORT=8786
WORKERS_B=1
while [[ $# -gt 0 ]]; do
    case "$1" in
        --out) OUT="$2"; shift 2 ;;
        --scenario) SCENARIO="$2"; shift 2 ;;
        --port) PORT="$2"; shift 2 ;;
        --workers-b) WORKERS_B="$2"; shift 2 ;;
        -h|--help) sed -n '2,24p' "$0"; exit 0 ;;
        *) echo "netns_sweep.sh: unknown argument $1" >&2; exit 2 ;;
    esac
done
if [[ -z "${PYTHON:-}" ]]; then
    [[ -x "$ROOT/.venv/bin/python" ]] && PYTHON="$ROOT/.venv/bin/python"
    PYTHON="${PYTHON:-python3}"
fi
command -v ip >/dev/null || { echo "netns_sweep.sh: ip not found (apt-get install -y iproute2)" >&2; exit 2; }
[[ $(id -u) -eq 0 ]] || { echo "netns_sweep.sh: needs root (ip netns)" >&2; exit 2; }
"$PYTHON" -c "import distributed" 2>/dev/null || { echo "netns_sweep.sh: $PYTHON has no dask distributed (pip install -r requirements.txt)" >&2; exit 2; }

NSA=ffswA NSB=ffswB VA=ffswvA VB=ffswvB
ADDR_A=10.201.0.1 ADDR_B=10.201.0.2
SCHED="tcp://$ADDR_A:$PORT"

cleanup() {
    local rc=$?
    set +e
    for ns in "$NSA" "$NSB"; do  # the scheduler and workers, by pid
        for pid in $(ip netns pids "$ns" 2>/dev/null); do kill -TERM "$pid" 2>/dev/null; done
    done
    for _ in $(seq 1 50); do  # up to 10 s for them to stop
        [[ -z "$(ip netns pids "$NSA" 2>/dev/null)$(ip netns pids "$NSB" 2>/dev/null)" ]] && break
        sleep 0.2
    done
    netns_pair_down "$NSA" "$NSB" "$VA"
    echo "netns_sweep.sh: namespaces $NSA, $NSB and veth $VA/$VB removed"
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# -- the two hosts
netns_pair_up "$NSA" "$NSB" "$VA" "$VB" "$ADDR_A" "$ADDR_B"
echo "netns_sweep.sh: $NSA ($VA $ADDR_A) <-> $NSB ($VB $ADDR_B) up"

# -- the cluster: scheduler + worker a1 in A, workers b1.. in B
rm -rf "$OUT"
mkdir -p "$OUT"
export PYTHONPATH="$ROOT${PYTHONPATH:+:$PYTHONPATH}" PYTHONUNBUFFERED=1
export DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES=1
ip netns exec "$NSA" "$PYTHON" -m distributed.cli.dask_scheduler --host "$ADDR_A" \
    --port "$PORT" --no-dashboard >"$OUT/scheduler.log" 2>&1 &
ip netns exec "$NSA" "$PYTHON" -m distributed.cli.dask_worker "$SCHED" --name a1 \
    --nthreads 1 --host "$ADDR_A" --no-dashboard >"$OUT/worker_a1.log" 2>&1 &
for i in $(seq 1 "$WORKERS_B"); do
    ip netns exec "$NSB" "$PYTHON" -m distributed.cli.dask_worker "$SCHED" --name "b$i" \
        --nthreads 1 --host "$ADDR_B" --no-dashboard >"$OUT/worker_b$i.log" 2>&1 &
done
ip netns exec "$NSA" "$PYTHON" - "$SCHED" "$((1 + WORKERS_B))" <<'EOF'
import sys
from distributed import Client
with Client(sys.argv[1], timeout="60s") as c:
    c.wait_for_workers(int(sys.argv[2]), timeout=120)
    print("netns_sweep.sh: workers", sorted(w["name"] for w in c.scheduler_info()["workers"].values()))
EOF

# -- the same sweep on the namespaces' cluster and on a local one
SWEEP=("$SCENARIO" --grid formation.size=3,4 --grid follower.file=exact.yaml,mixing.yaml
       --seeds 0-1 --set duration=4 --set camera.noise_px=1.0 --no-plots)
ip netns exec "$NSA" "$PYTHON" -m formation_follower.tools.sweep "${SWEEP[@]}" \
    --out "$OUT/netns" --scheduler "$SCHED"
"$PYTHON" -m formation_follower.tools.sweep "${SWEEP[@]}" --out "$OUT/local" --workers 2

# -- compare
"$PYTHON" - "$OUT" <<'EOF' | tee "$OUT/compare.txt"
import sys
from pathlib import Path
import pandas as pd
from formation_follower.tools.sweep_report import comparable
out = Path(sys.argv[1])
a = comparable(pd.read_parquet(out / "netns" / "runs.parquet"))
b = comparable(pd.read_parquet(out / "local" / "runs.parquet"))
same = a.equals(b)
runs = pd.read_csv(out / "netns" / "runs.csv")
print("netns_sweep.sh: runs per worker across the namespaces:",
      dict(sorted(runs["worker"].astype(str).value_counts().items())))
print(f"netns_sweep.sh: {len(a)} runs across the namespaces, {len(b)} local; "
      f"tables {'equal' if same else 'DIFFERENT'}")
sys.exit(0 if same else 1)
EOF
