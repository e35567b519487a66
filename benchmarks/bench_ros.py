#!/usr/bin/env python3
"""The ``ros`` mode's transport overhead: wall and CPU time against lockstep, same scenario.

    python benchmarks/bench_ros.py [--sizes 3,6,12] [--duration 60] [--repeat 2] [--bag]
                                [--domain-id D] [--json FILE]

For each formation size N, the thesis scenario (``config/scenarios/default.yaml``,
``--set formation.size=N``, ``duration``) runs in lockstep and in the ``ros`` mode
(:class:`~formation_follower.runners.inprocess.InProcessRun`: every real node in one
process on rclpy's executor, simulated time), ``--repeat`` times each, alternating; the
fastest repeat of each counts (the machine is shared: the load averages before and
after are printed with every row). Reported: wall seconds and process CPU seconds
of each mode, their ratios (ros / lockstep), callbacks run and callbacks per wall
second, and the largest difference of any UAV position between the two runs (the
ros mode is meant to be bit-identical: 0). ``--bag`` also times the ros mode with
the MCAP bag that ``formation-sim --mode ros`` writes.

The scenario is built once per size; the nodes' construction (parameters, MPC
matrices) is outside the timed part in both modes: only ``run()`` is timed.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import benchutil  # noqa: E402
import numpy as np  # noqa: E402

from formation_follower.runners.inprocess import InProcessRun  # noqa: E402
from formation_follower.runners.lockstep import LockstepSim  # noqa: E402
from formation_follower.sim.scenario.load import load_scenario  # noqa: E402
from formation_follower.sim.scenario.world import build_world  # noqa: E402

SCENARIO = benchutil.ROOT / "config" / "scenarios" / "default.yaml"


def timed(fn):
    """(result, wall s, CPU s of this process) of ``fn()``."""
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w0, time.process_time() - c0


def run_lockstep(scenario):
    sim = LockstepSim(build_world(scenario))
    return timed(sim.run)


def run_ros(scenario, domain_id: int, bag_dir: Path | None, cls=InProcessRun):
    run = cls(build_world(scenario), out_dir=bag_dir, domain_id=domain_id)
    try:
        log, wall, cpu = timed(run.run)
    finally:
        run.close()
    return log, wall, cpu, run.callbacks


def bench_size(n: int, duration: float, repeat: int, domain_id: int, bag: bool) -> dict:
    sc = load_scenario(SCENARIO, [f"formation.size={n}", f"duration={duration}"])
    before = benchutil.load()
    lock, ros, rosbag = [], [], []
    diff = 0.0
    callbacks = None
    for _ in range(repeat):
        log_l, w, c = run_lockstep(sc)
        lock.append((w, c))
        log_r, w, c, callbacks = run_ros(sc, domain_id, None)
        ros.append((w, c))
        diff = max(diff, float(np.nanmax(np.abs(log_r.positions - log_l.positions))))
        if bag:
            with tempfile.TemporaryDirectory(prefix="ff_bench_ros_") as tmp:
                _, w, c, _ = run_ros(sc, domain_id, Path(tmp))
            rosbag.append((w, c))
    after = benchutil.load()
    lw, lc = min(w for w, _ in lock), min(c for _, c in lock)
    rw, rc = min(w for w, _ in ros), min(c for _, c in ros)
    row = {"N": n, "duration": duration, "repeat": repeat,
           "lockstep_wall_s": lw, "lockstep_cpu_s": lc, "ros_wall_s": rw, "ros_cpu_s": rc,
           "ratio_wall": rw / lw, "ratio_cpu": rc / lc, "callbacks": callbacks,
           "callbacks_per_s": callbacks / rw, "callbacks_per_sim_s": callbacks / duration,
           "max_position_diff_m": diff, "all_wall": {"lockstep": lock, "ros": ros},
           "load_before": before, "load_after": after}
    if bag:
        bw, bc = min(w for w, _ in rosbag), min(c for _, c in rosbag)
        row.update(ros_bag_wall_s=bw, ros_bag_cpu_s=bc, ratio_bag_wall=bw / lw)
        row["all_wall"]["ros_bag"] = rosbag
    return row


def table(rows: list[dict]) -> str:
    bag = any("ros_bag_wall_s" in r for r in rows)
    head = ["N", "sim s", "lockstep wall s", "ros wall s", "wall ratio", "lockstep CPU s",
            "ros CPU s", "CPU ratio"] + (["ros+bag wall s", "ratio"] if bag else []) + [
            "callbacks", "callbacks/s (wall)", "max pos. diff m", "load 1 min"]
    out = []
    for r in rows:
        f = benchutil.fmt
        out.append([r["N"], f(r["duration"], 0), f(r["lockstep_wall_s"]), f(r["ros_wall_s"]),
                    f(r["ratio_wall"], 1), f(r["lockstep_cpu_s"]), f(r["ros_cpu_s"]),
                    f(r["ratio_cpu"], 1)]
                   + ([f(r.get("ros_bag_wall_s")), f(r.get("ratio_bag_wall"), 1)] if bag
                      else [])
                   + [r["callbacks"], f(r["callbacks_per_s"], 0),
                      f"{r['max_position_diff_m']:.1g}",
                      benchutil.load_text(r["load_before"], r["load_after"])])
    return benchutil.md_table(head, out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="3,6,12", help="formation sizes, comma-separated")
    ap.add_argument("--duration", type=float, default=60.0, help="simulated seconds")
    ap.add_argument("--repeat", type=int, default=2, help="runs per mode (the fastest counts)")
    ap.add_argument("--bag", action="store_true", help="also time the ros mode with the bag")
    ap.add_argument("--domain-id", type=int, default=None,
                    help="ROS_DOMAIN_ID (default: a free one, 101 first)")
    ap.add_argument("--json", type=Path, default=None, help="write the rows as JSON")
    args = ap.parse_args()
    domain = args.domain_id if args.domain_id is not None else benchutil.free_domain()
    rows = []
    for n in (int(s) for s in args.sizes.split(",") if s):
        row = bench_size(n, args.duration, args.repeat, domain, args.bag)
        rows.append(row)
        print(f"N={n}: lockstep {row['lockstep_wall_s']:.2f} s, ros {row['ros_wall_s']:.2f} s "
              f"wall ({row['ratio_wall']:.1f}x), CPU {row['ratio_cpu']:.1f}x, "
              f"{row['callbacks_per_s']:.0f} callbacks/s, max diff "
              f"{row['max_position_diff_m']:.1g} m, "
              f"{benchutil.load_text(row['load_before'], row['load_after'])}", flush=True)
    print()
    print(f"`python benchmarks/bench_ros.py --sizes {args.sizes} --duration {args.duration:g} "
          f"--repeat {args.repeat}{' --bag' if args.bag else ''}"
          f"` ({benchutil.stamp()}, "
          f"domain {domain}):\n")
    print(table(rows))
    benchutil.write_json(args.json, rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
