#!/usr/bin/env bash
# One formation over two "hosts": two Linux network namespaces joined by a veth pair.
#
#   sudo scripts/netns_sim.sh [--size N] [--split K] [--duration S] [--domain-id D]
#                             [--uavs-per-process P] [--out DIR] [--scenario FILE]
#
# Host A (namespace ffsimA, 10.200.0.1/24) runs UAVs 1..K; host B (ffsimB, 10.200.0.2/24)
# runs UAVs K+1..N, the target and the recorder. Both use DDS discovery over the veth
# (ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET, multicast routed to the veth); each namespace
# has only its loopback and its veth end, so no traffic leaves the pair.
#
# 1. sets the namespaces up (lo up, the veth ends addressed and up, 224.0.0.0/4 via the
#    veth), checks the link with one ping (if ping is installed);
# 2. starts `formation-launch --only uav1-uavK` in A (it joins: keeps its UAVs running)
#    and then `formation-launch --only uavK+1-uavN,target,recorder` in B, which waits
#    for every UAV's topics (A's ones across the veth), runs the scenario in real time
#    and writes DIR/B/metrics.json (with the late-tick statistics of all N followers:
#    the recorder in B receives A's references over the veth);
# 3. stops A's launcher (SIGTERM; it stops its children), prints the metrics, the
#    bytes that crossed the veth and each process's CPU and memory;
# 4. tears everything down on exit (trap): A's launcher if still running, then the
#    namespaces (which takes the veth pair with them).
#
# Needs root (ip netns) and iproute2 (`apt-get install -y iproute2`). Python: $PYTHON,
# else .venv/bin/python, else /tmp/ffvenv/bin/python, else python3.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=scripts/netns_pair.sh
source "$ROOT/scripts/netns_pair.sh"
SIZE=6
SPLIT=""
DURATION=60
DOMAIN=42
PER_PROCESS=1
OUT="$ROOT/out/netns"
SCENARIO="$ROOT/config/scenarios/default.yaml"
while [[ $# -gt 0 ]]; do
    case "$1" in
        --size) SIZE="$2"; shift 2 ;;
        --split) SPLIT="$2"; shift 2 ;;
        --duration) DURATION="$2"; shift 2 ;;
        --domain-id) DOMAIN="$2"; shift 2 ;;
        --uavs-per-process) PER_PROCESS="$2"; shift 2 ;;
        --out) OUT="$2"; shift 2 ;;
        --scenario) SCENARIO="$2"; shift 2 ;;
        -h|--help) sed -n '2,27p' "$0"; exit 0 ;;
        *) echo "netns_sim.sh: unknown argument $1" >&2; exit 2 ;;
    esac
done
SPLIT="${SPLIT:-$((SIZE / 2))}"
if (( SPLIT < 1 || SPLIT >= SIZE )); then
    echo "netns_sim.sh: --split $SPLIT must be in 1..$((SIZE - 1))" >&2; exit 2
fi
if [[ -z "${PYTHON:-}" ]]; then
    for p in "$ROOT/.venv/bin/python" /tmp/ffvenv/bin/python; do
        [[ -x "$p" ]] && { PYTHON="$p"; break; }
    done
    PYTHON="${PYTHON:-python3}"
fi
command -v ip >/dev/null || { echo "netns_sim.sh: ip not found (apt-get install -y iproute2)" >&2; exit 2; }
[[ $(id -u) -eq 0 ]] || { echo "netns_sim.sh: needs root (ip netns)" >&2; exit 2; }

NSA=ffsimA NSB=ffsimB VA=ffsimvA VB=ffsimvB
A_PID=""

cleanup() {
    local rc=$?
    set +e
    if [[ -n "$A_PID" ]] && kill -0 "$A_PID" 2>/dev/null; then
        kill -TERM "$A_PID"  # the joining launcher stops its UAV processes
        for _ in $(seq 1 150); do kill -0 "$A_PID" 2>/dev/null || break; sleep 0.1; done
        kill -KILL "$A_PID" 2>/dev/null
    fi
    netns_pair_down "$NSA" "$NSB" "$VA"
    echo "netns_sim.sh: namespaces $NSA, $NSB and veth $VA/$VB removed"
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# -- the two hosts
netns_pair_up "$NSA" "$NSB" "$VA" "$VB" 10.200.0.1 10.200.0.2 multicast
if command -v ping >/dev/null; then
    ip netns exec "$NSA" ping -c 1 -W 2 10.200.0.2 >/dev/null
fi
echo "netns_sim.sh: $NSA ($VA 10.200.0.1) <-> $NSB ($VB 10.200.0.2) up"

veth_bytes() {  # rx tx bytes of A's veth end
    ip -n "$NSA" -s link show "$VA" | awk '/RX:/{getline; rx=$1} /TX:/{getline; tx=$1} END{print rx, tx}'
}

# -- the run
export ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET ROS_DOMAIN_ID="$DOMAIN" PYTHONUNBUFFERED=1
unset ROS_STATIC_PEERS
rm -rf "$OUT"
mkdir -p "$OUT/A" "$OUT/B"
SETS=(--set "formation.size=$SIZE" --set "duration=$DURATION")
ONLY_A="uav1-$SPLIT"
ONLY_B="uav$((SPLIT + 1))-$SIZE,target,recorder"
read -r RX0 TX0 < <(veth_bytes)
uptime | tee "$OUT/uptime_before.txt"

ip netns exec "$NSA" "$PYTHON" "$ROOT/scripts/launch_sim.py" "$SCENARIO" --out "$OUT/A" \
    "${SETS[@]}" --uavs-per-process "$PER_PROCESS" --only "$ONLY_A" \
    --member-timeout "$((DURATION + 180))" >"$OUT/A/launcher.log" 2>&1 &
A_PID=$!
echo "netns_sim.sh: host A: UAVs 1..$SPLIT (launcher pid $A_PID)"
echo "netns_sim.sh: host B: UAVs $((SPLIT + 1))..$SIZE, target, recorder; $DURATION s"
set +e
ip netns exec "$NSB" "$PYTHON" "$ROOT/scripts/launch_sim.py" "$SCENARIO" --out "$OUT/B" \
    "${SETS[@]}" --uavs-per-process "$PER_PROCESS" --only "$ONLY_B" --no-plots \
    2>&1 | tee "$OUT/B/launcher.log"
B_RC=${PIPESTATUS[0]}
set -e
uptime | tee "$OUT/uptime_after.txt"
kill -TERM "$A_PID"
set +e
wait "$A_PID"
A_RC=$?
set -e
A_PID=""
read -r RX1 TX1 < <(veth_bytes)
cat "$OUT/A/launcher.log"

# -- report
"$PYTHON" - "$OUT" "$((RX1 - RX0))" "$((TX1 - TX0))" "$B_RC" "$A_RC" <<'EOF' | tee "$OUT/summary.txt"
import json, sys
from pathlib import Path
out, rx, tx, b_rc, a_rc = Path(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), sys.argv[4], sys.argv[5]
m = json.loads((out / "B" / "metrics.json").read_text())
a = json.loads((out / "A" / "member.json").read_text())
run = m["run"]
print(f"exit status: host B launcher {b_rc}, host A launcher {a_rc}")
print(f"veth (A side): received {rx / 1e6:.1f} MB, sent {tx / 1e6:.1f} MB "
      f"({(rx + tx) / 1e6 / m['sim_time']:.2f} MB/s)")
print(f"discovery {run['discovery_s']:.2f} s after B's launch "
      f"(late by {run['discovery_late_s']:.2f} s)")
for k in ("target_visible_any", "target_visible_all", "centroid_error_rms",
          "formation_error_rms", "min_separation", "pixel_error_rms", "realtime_factor"):
    print(f"  {k} = {m[k]:.4g}")
ts = run["tick_summary"]
print(f"late ticks (> 5 ms or missed): {ts['late']}/{ts['due']} "
      f"({100 * ts['late_fraction']:.2f} %), worst UAV {100 * ts['worst_uav_late_fraction']:.1f} %, "
      f"p99 lateness {ts['lateness_p99_ms_max']:.1f} ms")
for host, procs in (("B", run["processes"]), ("A", a["processes"])):
    for name, p in procs.items():
        cpu = p["run_cpu_percent"]
        print(f"  host {host} {name:10s} exit {p['exit_code']}, CPU "
              f"{'-' if cpu is None else f'{cpu:.0f} %'}, peak RSS {p['peak_rss_mb']:.0f} MB")
EOF
[[ "$B_RC" -eq 0 && "$A_RC" -eq 0 ]]
