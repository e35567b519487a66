"""The recorder child process of the multi-process launch: the recorder node, the discovery
check, and on exit the files the launcher reads back from its ``out_dir``."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

STREAMS_FILE = "streams.npz"
REJECTED_FILE = "rejected.json"
ALERTS_FILE = "alerts.json"


def _missing(node, expect: dict) -> list[str]:
    miss = [f"{t} publishers {node.count_publishers(t)}/{n}"
            for t, n in expect["publishers"].items() if node.count_publishers(t) < n]
    miss += [f"{t} subscriptions {node.count_subscribers(t)}/{n}"
             for t, n in expect["subscribers"].items() if node.count_subscribers(t) < n]
    mine = {s.topic_name: s for s in node.subscriptions}
    miss += [f"{t} not matched by the recorder" for t in expect["publishers"]
             if t in mine and mine[t].get_publisher_count() < 1]
    return miss


def recorder_main(args: list[str] | None = None) -> int:
    """The recorder process: :class:`RecorderNode` until SIGINT, then the bag, streams,
    rejects and alerts saved. Once the graph holds what ``--expect`` names, the wall-clock
    time [epoch s] goes to ``--ready``."""
    from rclpy.utilities import remove_ros_args

    from ..nodes.recorder_node import RecorderNode
    from ..nodes.uav_stack import run_nodes

    argv = list(sys.argv if args is None else args)
    ap = argparse.ArgumentParser(prog="recorder")
    ap.add_argument("--expect", type=Path, default=None)
    ap.add_argument("--ready", type=Path, default=None)
    ap.add_argument("--no-qos-events", action="store_true")
    opts = ap.parse_args(remove_ros_args(argv)[1:])
    expect = json.loads(opts.expect.read_text()) if opts.expect else None

    def make() -> list:
        node = RecorderNode(qos_events=not opts.no_qos_events)
        if expect is None or opts.ready is None:
            return [node]
        t0 = time.time()
        last_log = [t0]

        def check() -> None:
            miss = _missing(node, expect)
            now = time.time()
            if not miss:
                tmp = opts.ready.with_suffix(".tmp")
                tmp.write_text(json.dumps({"time": now, "waited": now - t0}))
                tmp.replace(opts.ready)  # atomic: the launcher never reads half a file
                node.get_logger().info(f"discovery complete after {now - t0:.2f} s")
                timer.cancel()
            elif now - last_log[0] >= 2.0:
                last_log[0] = now
                node.get_logger().info(f"waiting for {len(miss)}: {'; '.join(miss[:4])}")

        timer = node.create_timer(0.05, check)
        return [node]

    def save(nodes: list) -> None:
        if not nodes:
            return
        node = nodes[0]
        node.close()  # the bag
        out = node.get_parameter("out_dir").value
        if out:
            node.streams.save(Path(out) / STREAMS_FILE)
            (Path(out) / REJECTED_FILE).write_text(json.dumps(
                {"total": node.rejected_total(), "by_follower": node.rejected}))
            (Path(out) / ALERTS_FILE).write_text(json.dumps(node.alerts))

    return run_nodes(make, argv, "recorder", on_exit=save)
