"""A test's own rclpy node on its own context and executor (shared by the node tests)."""
import os
import signal
import subprocess
import time
from collections.abc import Iterator
from contextlib import contextmanager

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

#: Seconds from the launch to the scenario's t = 0. Discovery (5 Python processes starting
#: rclpy, then DDS matching) must be complete by then, else the first seconds of the run
#: go unrecorded. The launcher's default (4 s + 0.3 s per process, about 5.5 s) is less
#: than discovery takes on a busy 2-core machine (5-8.4 s measured at load averages of 7
#: to 16): twice that here. The launcher's own discovery timeout (60 s) bounds the wait.
#: (Used by every test that runs formation-launch.)
STARTUP_LEAD = 15.0


@contextmanager
def probe_node(name: str) -> Iterator[tuple]:
    """Yield ``(node, executor)`` on this test process's ROS_DOMAIN_ID; shut down after."""
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    node = rclpy.create_node(name, context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        yield node, ex
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)


@contextmanager
def follower_at(now: float, overrides: list) -> Iterator:
    """Yield a ``/uav1`` FollowerNode (parameter ``overrides``) whose simulated clock stands
    at ``now`` seconds, on its own context; destroyed after."""
    from rclpy.parameter import Parameter
    from rclpy.time import Time
    from rclpy.time_source import TimeSource

    from formation_follower.nodes.follower_node import FollowerNode

    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    node = FollowerNode(context=ctx, namespace="/uav1", parameter_overrides=[
        Parameter("use_sim_time", value=True), *overrides])
    ts = TimeSource()
    ts.attach_clock(node.get_clock())
    ts.ros_time_is_active = True
    node.get_clock().set_ros_time_override(Time(seconds=now,
                                                clock_type=node.get_clock().clock_type))
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.shutdown(context=ctx)


def run_until_message(cmd: list[str], env: dict, ex, got: list, wait_s: float) -> tuple:
    """Start ``cmd``, spin ``ex`` until ``got`` holds a message (or ``wait_s`` seconds, or the
    process ends), then stop it with SIGINT; return ``(process, output)``. A process still
    running ``wait_s`` seconds after the SIGINT is killed, and its output says so."""
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)
    try:
        deadline = time.monotonic() + wait_s
        while not got and proc.poll() is None and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            out, _ = proc.communicate(timeout=wait_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, _ = proc.communicate()
            out = f"(still running {wait_s:g} s after SIGINT: killed)\n{out}"
    return proc, out
