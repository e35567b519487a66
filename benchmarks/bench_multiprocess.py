#!/usr/bin/env python3
"""The multi-process mode in real time: late control ticks, CPU and memory, against N and
UAVs per process.

    python benchmarks/bench_multiprocess.py [--sizes 3,6,9,12] [--per-process 1,2,3]
                                         [--duration 15] [--repeat 1] [--json FILE]

Each (N, K) runs the thesis scenario (``config/scenarios/default.yaml``, ``--set
formation.size=N``, ``duration``) through
:func:`~formation_follower.runners.multiprocess.run_multiprocess` with K UAVs per
``uav_stack`` process (``--uavs-per-process K``), plus the target and the recorder
(which writes the bag), all on this machine, in real time.

Late ticks come from ``info["tick_timing"]``: every follower tick is due at
``phase + k / 25 Hz`` (the rcl timer's lattice, its phase estimated from the ticks);
a tick whose reference is stamped more than 5 ms after its due time, and a due slot
with no reference at all, is late. A run is *real time* when fewer than 1 % of all
due ticks are late and no process died. CPU is each process's user + system time
over the run window divided by the window (100 % = one core); memory its peak RSS.
Per UAV: the UAV processes' sums divided by N. The load averages before and after
each run are printed with it (the machine is shared).

The platform's own share (*floor*): during every run a trivial process sleeps to a
25 Hz lattice (``time.sleep`` to each due time, nothing else) and the same statistic is
computed for it. On a virtual machine whose vCPUs the host pauses now and then, this
floor is not zero, and no N can do better than it.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import benchutil  # noqa: E402

from formation_follower.runners.multiprocess import LaunchError, run_multiprocess  # noqa: E402
from formation_follower.sim.analysis.metrics import compute_metrics  # noqa: E402
from formation_follower.sim.scenario.load import load_scenario  # noqa: E402
from formation_follower.sim.scenario.world import build_world  # noqa: E402

SCENARIO = benchutil.ROOT / "config" / "scenarios" / "default.yaml"
LATE_LIMIT = 0.01
#: The floor probe: sleeps to a 25 Hz lattice for argv[1] seconds, then prints the
#: lateness of each tick in ms (JSON) on stdout.
FLOOR_CODE = """
import json, sys, time
P, n = 0.04, int(float(sys.argv[1]) / 0.04)
t0 = time.time() + 0.05
late = []
for k in range(n):
    due = t0 + k * P
    d = due - time.time()
    if d > 0:
        time.sleep(d)
    late.append(1e3 * (time.time() - due))
print(json.dumps(late))
"""


def floor_start(seconds: float) -> subprocess.Popen:
    """Start the floor probe for ``seconds``."""
    return subprocess.Popen([sys.executable, "-c", FLOOR_CODE, str(seconds)],
                            stdout=subprocess.PIPE, text=True)


def floor_result(proc: subprocess.Popen, skip_s: float) -> dict:
    """Late fraction (> 5 ms) and p99 of the probe's ticks after the first ``skip_s``."""
    import numpy as np

    out, _ = proc.communicate(timeout=120)
    late = np.asarray(json.loads(out)[int(skip_s / 0.04):], dtype=float)
    if len(late) == 0:
        return {"floor_ticks": 0, "floor_late_fraction": None, "floor_p99_ms": None}
    return {"floor_ticks": int(len(late)), "floor_late_fraction": float(np.mean(late > 5.0)),
            "floor_p99_ms": float(np.percentile(late, 99)), "floor_max_ms": float(late.max())}


def run_one(n: int, k: int, duration: float, domain_id: int, out: Path,
            extra_sets: list[str], executor: str | None = None, nice: int = 0) -> dict:
    sc = load_scenario(SCENARIO, [f"formation.size={n}", f"duration={duration}"] + extra_sets)
    world = build_world(sc)
    before = benchutil.load()
    row: dict = {"N": n, "K": k, "duration": duration, "domain_id": domain_id,
                 "load_before": before}
    n_proc = -(-n // k) + 2
    lead = 4.0 + 0.3 * n_proc  # run_multiprocess's default startup lead
    floor = floor_start(lead + duration)
    try:
        log, info = run_multiprocess(world, out, domain_id=domain_id, uavs_per_process=k,
                                     executor=executor, recorder_nice=nice)
    except LaunchError as e:
        floor.kill()
        floor.wait()
        row.update(error=str(e).splitlines()[0], load_after=benchutil.load(), ok=False)
        return row
    row["load_after"] = benchutil.load()
    row.update(floor_result(floor, lead))
    row["executor"] = info["executor"]
    row["recorder_nice"] = nice
    m = compute_metrics(log)
    procs = info["processes"]
    uav = {name: p for name, p in procs.items() if name.startswith("uav")}

    def total(d: dict, key: str) -> float | None:
        vals = [p[key] for p in d.values() if p[key] is not None]
        return sum(vals) if vals else None

    uav_cpu, uav_rss = total(uav, "run_cpu_percent"), total(uav, "peak_rss_mb")
    ts = info["tick_summary"]
    row.update(
        processes=len(procs), uav_processes=len(uav),
        late=ts["late"], due=ts["due"], missed=ts["missed"],
        late_fraction=ts["late_fraction"],
        worst_uav_late_fraction=ts["worst_uav_late_fraction"],
        lateness_p99_ms=ts["lateness_p99_ms_max"], lateness_max_ms=ts["lateness_max_ms"],
        cpu_per_uav_percent=uav_cpu / n if uav_cpu is not None else None,
        rss_per_uav_mb=uav_rss / n if uav_rss is not None else None,
        cpu_per_uav_process_percent=uav_cpu / len(uav) if uav_cpu is not None else None,
        rss_per_uav_process_mb=uav_rss / len(uav) if uav_rss is not None else None,
        recorder_cpu_percent=procs["recorder"]["run_cpu_percent"],
        recorder_rss_mb=procs["recorder"]["peak_rss_mb"],
        target_cpu_percent=procs["target"]["run_cpu_percent"],
        total_cpu_percent=total(procs, "run_cpu_percent"),
        discovery_s=info.get("discovery_s"), discovery_late_s=info.get("discovery_late_s"),
        died_early=info["died_early"],
        target_visible_any=m["target_visible_any"],
        formation_error_rms=m["formation_error_rms"],
        centroid_error_rms=m["centroid_error_rms"], min_separation=m["min_separation"],
        tick_timing=info["tick_timing"],
        process_table={name: {"uavs": p["uavs"], "cpu_percent": p["run_cpu_percent"],
                              "peak_rss_mb": p["peak_rss_mb"]} for name, p in procs.items()})
    row["ok"] = (not info["died_early"] and ts["late_fraction"] is not None
                 and ts["late_fraction"] < LATE_LIMIT)
    return row


def table(rows: list[dict]) -> str:
    f = benchutil.fmt
    head = ["N", "K", "executor", "procs", "late ticks", "late %", "floor late %", "worst UAV %",
            "p99 late ms",
            "CPU/UAV %", "RSS/UAV MB", "CPU/UAV proc %", "RSS/UAV proc MB", "recorder CPU %",
            "total CPU %", "visible", "real time", "load 1 min"]
    out = []
    for r in rows:
        if "error" in r:
            out.append([r["N"], r["K"], r.get("executor", "-"), "-", "-", "-", "-", "-", "-",
                        "-", "-", "-", "-", "-", "-", "-", f"no ({r['error'][:60]})",
                        benchutil.load_text(r["load_before"], r["load_after"])])
            continue
        out.append([r["N"], r["K"], r["executor"], r["processes"], f"{r['late']}/{r['due']}",
                    f(100 * r["late_fraction"], 2),
                    f(100 * r["floor_late_fraction"], 2) if r.get("floor_late_fraction")
                    is not None else "-",
                    f(100 * r["worst_uav_late_fraction"], 1),
                    f(r["lateness_p99_ms"], 1), f(r["cpu_per_uav_percent"], 1),
                    f(r["rss_per_uav_mb"], 0), f(r["cpu_per_uav_process_percent"], 1),
                    f(r["rss_per_uav_process_mb"], 0), f(r["recorder_cpu_percent"], 0),
                    f(r["total_cpu_percent"], 0), f(r["target_visible_any"], 3),
                    "yes" if r["ok"] else "no",
                    benchutil.load_text(r["load_before"], r["load_after"])])
    return benchutil.md_table(head, out)


def summary(rows: list[dict]) -> str:
    """Per executor and K: the largest N real time in every run of it, and in some run.

    With ``--repeat`` a size counts as real time only when all its runs were; one that
    made it in some runs only is named apart, with its count.
    """
    groups: dict[tuple, dict[int, list[bool]]] = {}
    for r in rows:
        runs = groups.setdefault((r.get("executor", "-"), r["K"]), {})
        runs.setdefault(r["N"], []).append(bool(r.get("ok")))
    parts = []
    for (ex, k), runs in sorted(groups.items()):
        always = [n for n, oks in runs.items() if all(oks)]
        text = (f"{ex} executor, K={k}: largest N real time in every run "
                f"{max(always) if always else 'none'}")
        sometimes = {n: oks for n, oks in runs.items() if any(oks) and not all(oks)}
        if sometimes:
            text += " (in some runs: " + ", ".join(
                f"N={n} {sum(oks)} of {len(oks)}" for n, oks in sorted(sometimes.items())) + ")"
        parts.append(text + f" (tried {', '.join(map(str, sorted(runs)))})")
    return "; ".join(parts)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="3,6,9,12")
    ap.add_argument("--per-process", default="1,2,3", help="UAVs per process K, comma-separated")
    ap.add_argument("--executor", default="events",
                    help="the processes' executors to try, comma-separated: events, single")
    ap.add_argument("--recorder-nice", type=int, default=0,
                    help="niceness of the recorder process (launcher option recorder_nice)")
    ap.add_argument("--duration", type=float, default=15.0)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--set", dest="sets", action="append", default=[],
                    help="extra scenario keys (key=value)")
    ap.add_argument("--domain-id", type=int, default=None,
                    help="ROS_DOMAIN_ID (default: a free one per run, 101 first)")
    ap.add_argument("--floor-only", type=float, default=None, metavar="S",
                    help="only the floor probe, alone, for S seconds (the platform's own "
                         "late ticks); nothing else runs")
    ap.add_argument("--out", type=Path, default=None, help="keep the runs' folders here")
    ap.add_argument("--json", type=Path, default=None, help="write the rows as JSON")
    args = ap.parse_args()
    if args.floor_only:
        before = benchutil.load()
        res = floor_result(floor_start(args.floor_only), 0.0)
        print(f"floor probe alone, {args.floor_only:g} s: {res['floor_ticks']} ticks, "
              f"{100 * res['floor_late_fraction']:.2f} % more than 5 ms late, p99 "
              f"{res['floor_p99_ms']:.1f} ms, max {res['floor_max_ms']:.1f} ms, "
              f"{benchutil.load_text(before, benchutil.load())}")
        return 0
    sizes = [int(s) for s in args.sizes.split(",") if s]
    ks = [int(s) for s in args.per_process.split(",") if s]
    executors = [s for s in args.executor.split(",") if s]
    work = args.out or Path(tempfile.mkdtemp(prefix="ff_bench_mp_"))
    rows = []
    try:
        runs = [(n, k, ex, rep) for n in sizes for k in ks for ex in executors
                for rep in range(args.repeat) if k <= n]
        for n, k, ex, rep in runs:
            domain = (args.domain_id if args.domain_id is not None
                      else benchutil.free_domain())
            row = run_one(n, k, args.duration, domain,
                          work / f"n{n}_k{k}_{ex}_{rep}", args.sets, ex, args.recorder_nice)
            rows.append(row)
            if "error" in row:
                print(f"N={n} K={k} {ex}: {row['error']}", flush=True)
                continue
            print(f"N={n} K={k} {ex}: late {row['late']}/{row['due']} "
                  f"({100 * row['late_fraction']:.2f} %; floor "
                  f"{benchutil.fmt(100 * (row.get('floor_late_fraction') or 0), 2)} %), p99 "
                  f"{benchutil.fmt(row['lateness_p99_ms'], 1)} ms, CPU/UAV "
                  f"{benchutil.fmt(row['cpu_per_uav_percent'], 1)} %, RSS/UAV "
                  f"{benchutil.fmt(row['rss_per_uav_mb'], 0)} MB, recorder "
                  f"{benchutil.fmt(row['recorder_cpu_percent'], 0)} %, total "
                  f"{benchutil.fmt(row['total_cpu_percent'], 0)} %, "
                  f"{'real time' if row['ok'] else 'NOT real time'}, "
                  f"{benchutil.load_text(row['load_before'], row['load_after'])}",
                  flush=True)
            benchutil.write_json(args.json, rows)  # after every run: a sweep keeps what it has
    finally:
        if args.out is None:
            shutil.rmtree(work, ignore_errors=True)
    print()
    print(f"`python benchmarks/bench_multiprocess.py --sizes {args.sizes} --per-process "
          f"{args.per_process} --executor {args.executor} --duration {args.duration:g} "
          f"--repeat {args.repeat}"
          f"{f' --recorder-nice {args.recorder_nice}' if args.recorder_nice else ''}` "
          f"({benchutil.stamp()}):\n")
    print(table(rows))
    print()
    print(summary(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
