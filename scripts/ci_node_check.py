"""Start a node, wait (bounded) for its first message on a topic, stop it with SIGINT.

``python scripts/ci_node_check.py --topic /uav1/odometry --type nav_msgs/msg/Odometry
--frame-id ID [--timeout S] -- COMMAND...``

Used by ``scripts/ci_wheel.sh`` and ``scripts/ci_colcon.sh`` with the Python of the
installation under test (it imports only rclpy and the message package). The
subscription uses the sensor-data profile (best effort), which matches a reliable and
a best-effort publisher alike. Only messages whose ``header.frame_id`` is ``ID`` count
(give the node that frame, e.g. ``-p world_frame:=ID``): another run on the same
domain and topic cannot pass for the node under test. Exit status 0 when a message came
within ``--timeout`` seconds and the node then exited 0 on SIGINT within
``--stop-timeout``; otherwise 1,
with one line saying what was expected and what came, and the tail of the node's log.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import subprocess
import sys
import tempfile
import time


def _message_type(name: str):
    package, _, cls = name.replace("/msg/", "/").partition("/")
    return getattr(importlib.import_module(f"{package}.msg"), cls)


def _tail(path: str, lines: int = 20) -> str:
    with open(path, encoding="utf-8", errors="replace") as f:
        return "".join(f.readlines()[-lines:])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--topic", required=True)
    ap.add_argument("--type", required=True, help="e.g. nav_msgs/msg/Odometry")
    ap.add_argument("--frame-id", required=True, help="header.frame_id of the node's messages")
    ap.add_argument("--timeout", type=float, default=90.0, help="seconds to wait for a message")
    ap.add_argument("--stop-timeout", type=float, default=30.0,
                    help="seconds the node may take to exit after SIGINT")
    ap.add_argument("command", nargs=argparse.REMAINDER)
    args = ap.parse_args(argv)
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        ap.error("no command after --")

    import rclpy
    from rclpy.qos import qos_profile_sensor_data

    log = tempfile.NamedTemporaryFile("w", prefix="ci_node_", suffix=".log", delete=False)
    proc = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True)
    got: list = []
    others: list = []
    rclpy.init()
    node = rclpy.create_node("ci_node_check")
    node.create_subscription(
        _message_type(args.type), args.topic,
        lambda m: (got if m.header.frame_id == args.frame_id else others).append(m),
        qos_profile_sensor_data)
    t0 = time.monotonic()
    try:
        while not got and proc.poll() is None and time.monotonic() - t0 < args.timeout:
            rclpy.spin_once(node, timeout_sec=0.2)
    finally:
        waited = time.monotonic() - t0
        publishers = node.count_publishers(args.topic)
        node.destroy_node()
        rclpy.shutdown()
    if proc.poll() is not None:
        print(f"ci_node_check: expected {command[0]} to run and publish on {args.topic}; "
              f"it exited with status {proc.returncode} after {waited:.1f} s. Its log:\n"
              f"{_tail(log.name)}", file=sys.stderr)
        return 1
    proc.send_signal(signal.SIGINT)
    try:
        rc = proc.wait(timeout=args.stop_timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        rc = None
    if not got:
        print(f"ci_node_check: expected a {args.type} with frame {args.frame_id!r} on "
              f"{args.topic} within {args.timeout:g} s; none came ({len(others)} of other "
              f"frames, {publishers} publisher(s) seen). Log of {command[0]}:\n"
              f"{_tail(log.name)}", file=sys.stderr)
        return 1
    if rc != 0:
        what = "did not exit" if rc is None else f"exited with status {rc}"
        print(f"ci_node_check: expected {command[0]} to exit 0 within {args.stop_timeout:g} s "
              f"of SIGINT; it {what}. Its log:\n{_tail(log.name)}", file=sys.stderr)
        return 1
    print(f"ci_node_check: {command[0]}: first {args.type} of {args.frame_id} on "
          f"{args.topic} after {waited:.1f} s; exit 0 on SIGINT")
    return 0


if __name__ == "__main__":
    sys.exit(main())
