#!/usr/bin/env python3
"""What the graph watch costs (nodes/graph_watch.py): CPU per look and per UAV process.

1. One look (``GraphWatch.check``) of uav1's follower of an N-UAV formation in one
   process, every topic it reads published by a member: CPU microseconds per look
   (``time.process_time`` over ``--looks`` looks, after a warm-up), and what that is at
   the default ``graphWatchPeriod`` (0.5 s) as a share of one core.
2. Side by side in one multi-process run (N UAVs, one process each, ``--duration`` s):
   the watch on in half the UAV processes, off (``graphWatchPeriod`` 0) in the other
   half, then swapped; ``--reps`` such pairs. Per run, the mean CPU share of the
   processes with the watch on minus those with it off (each ``uav_stack`` process
   holds three nodes: follower, camera simulator, tracker). The machine is shared: the
   difference between processes of one run is what counts, and its spread over runs.

Usage: ``python benchmarks/bench_graph_watch.py [--n 4] [--looks 2000] [--duration 30]
[--reps 3] [--skip-multiprocess]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

ROOT = Path(__file__).resolve().parents[1]


def look_cost(n: int, looks: int) -> tuple[float, int]:
    """CPU us per look of uav1's follower in an n-UAV graph, and the topics it watches."""
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    from formation_follower.nodes.follower_node import FollowerNode

    ctx = Context()
    rclpy.init(context=ctx)
    follower = FollowerNode(context=ctx, namespace="/uav1", parameter_overrides=[
        Parameter("formationSize", value=n), Parameter("graphWatchPeriod", value=0.0)])
    topics = follower.graph_watch.topics()
    members: dict[str, Node] = {}
    pubs = []
    for sub in follower.subscriptions:  # a member publishes on every topic it reads
        if sub.topic_name in topics:
            ns = "/" + sub.topic_name.strip("/").split("/")[0]
            if ns not in members:
                members[ns] = Node("mpc_tracker", namespace=ns, context=ctx)
            node = members[ns]
            pubs.append(node.create_publisher(sub.msg_type, sub.topic_name, 10))
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline and any(
            not follower.get_publishers_info_by_topic(t) for t in topics):
        time.sleep(0.05)
    for _ in range(50):
        follower.graph_watch.check()
    t0 = time.process_time()
    for _ in range(looks):
        follower.graph_watch.check()
    us = (time.process_time() - t0) / looks * 1e6
    assert not follower.graph_watch.state.found and pubs, follower.graph_watch.state.found
    for node in [follower, *members.values()]:
        node.destroy_node()
    rclpy.shutdown(context=ctx)
    return us, len(topics)


def side_by_side(n: int, duration: float, on: set[int], out: Path) -> dict[int, float]:
    """One multi-process run, the watch on in the UAVs of ``on``: CPU % per UAV process."""
    from formation_follower.runners import launch_plan
    from formation_follower.runners.multiprocess import run_multiprocess
    from formation_follower.sim.scenario.load import load_scenario
    from formation_follower.sim.scenario.world import build_world

    world = build_world(load_scenario(ROOT / "config" / "scenarios" / "default.yaml",
                                      [f"formation.size={n}", f"duration={duration:g}"]))
    original = launch_plan.uav_parameters

    def parameters(w, index: int) -> dict:
        values = original(w, index)
        if index not in on:
            values["graphWatchPeriod"] = 0.0
        return values

    launch_plan.uav_parameters = parameters
    try:
        _, info = run_multiprocess(world, out, startup_lead=15.0)
    finally:
        launch_plan.uav_parameters = original
    return {i: info["processes"][f"uav{i}"]["run_cpu_percent"] for i in range(1, n + 1)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=4)
    ap.add_argument("--looks", type=int, default=2000)
    ap.add_argument("--duration", type=float, default=30.0)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--skip-multiprocess", action="store_true")
    args = ap.parse_args()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    us, topics = look_cost(args.n, args.looks)
    print(f"1. one look of uav1's follower (N = {args.n}, {topics} topics): {us:.0f} us CPU; "
          f"every 0.5 s: {us / 0.5e6 * 100:.3f} % of a core")
    if args.skip_multiprocess:
        return 0
    odd = {i for i in range(1, args.n + 1) if i % 2}
    even = set(range(1, args.n + 1)) - odd
    diffs = []
    with tempfile.TemporaryDirectory() as tmp:
        for rep in range(args.reps):
            for on in (odd, even):
                cpu = side_by_side(args.n, args.duration, on, Path(tmp) / f"r{rep}")
                a = statistics.mean(cpu[i] for i in on)
                b = statistics.mean(cpu[i] for i in cpu if i not in on)
                diffs.append(a - b)
                print(f"2. run {len(diffs)}: watch on in {sorted(on)}: {a:.2f} % CPU per "
                      f"process, off: {b:.2f} %, on - off {a - b:+.2f} points "
                      f"({', '.join(f'uav{i} {c:.1f}' for i, c in sorted(cpu.items()))})")
    print(f"2. on - off over {len(diffs)} runs: mean {statistics.mean(diffs):+.2f}, "
          f"min {min(diffs):+.2f}, max {max(diffs):+.2f} points of one core per process "
          "(3 nodes)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
