"""The nodes as a user starts them: console scripts with --ros-args, parameters at run time."""

import os
import subprocess
import sys
import time

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import Parameter as ParameterMsg
from rclpy.context import Context
from rclpy.parameter import Parameter
from ros_probe import probe_node, run_until_message
from sensor_msgs.msg import CameraInfo

from formation_follower.nodes.common import DEFAULT_QOS
from formation_follower.paths import config_dir

CONFIG = config_dir()
NODES = {
    # module, topic it publishes, message type, QoS
    "follower": ("follower_node", "/diagnostics", DiagnosticArray, DEFAULT_QOS),
    "camera_simulator": ("camera_simulator_node", "/uav1/camera_info", CameraInfo,
                         DEFAULT_QOS),
    "mpc_tracker": ("mpc_tracker_node", "/uav1/odometry", Odometry, DEFAULT_QOS),
    "target": ("target_node", "/target/odometry", Odometry, DEFAULT_QOS),
}


#: Seconds a node may take to start and publish, and to stop after SIGINT (a few on an
#: idle machine): a bound for a busy 2-core machine, not a timing.
WAIT_S = 180.0


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(CONFIG.parent), env.get("PYTHONPATH", "")])
    return env


@pytest.fixture()
def listener():
    with probe_node("test_listener") as pair:
        yield pair


@pytest.mark.parametrize("name", sorted(NODES))
def test_console_script_starts_with_params_file_and_namespace(name, listener):
    node, ex = listener
    module, topic, msgtype, qos = NODES[name]
    got = []
    node.create_subscription(msgtype, topic, got.append, qos)
    cmd = [sys.executable, "-m", f"formation_follower.nodes.{module}", "--ros-args",
           "--params-file", str(CONFIG / "mixing.yaml"), "-r", "__ns:=/uav1"]
    proc, out = run_until_message(cmd, _env(), ex, got, WAIT_S)
    assert got, (f"{name}: expected a {msgtype.__name__} on {topic} within {WAIT_S:g} s, "
                 f"none came; exit {proc.returncode}:\n{out}")
    assert proc.returncode == 0, f"{name}: expected exit status 0, got {proc.returncode}:\n{out}"
    assert "Traceback" not in out, out


def test_bad_parameter_file_is_one_line_exit_2(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    algorithm: sideways\n")
    proc = subprocess.run([sys.executable, "-m", "formation_follower.nodes.follower_node",
                           "--ros-args", "--params-file", str(bad)], env=_env(),
                          capture_output=True, text=True, timeout=WAIT_S)
    assert proc.returncode == 2, f"expected exit status 2, got {proc.returncode}: {proc.stderr}"
    assert "Traceback" not in proc.stderr
    err = [line for line in proc.stderr.splitlines() if "algorithm" in line]
    assert len(err) == 1 and "sideways" in err[0] and "original" in err[0], proc.stderr


def test_runtime_parameters_are_validated():
    from formation_follower.nodes.follower_node import FollowerNode

    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    try:
        node = FollowerNode(context=ctx, namespace="/uav2",
                            parameter_overrides=[Parameter("algorithm", value="exact")])
        assert node.params.law == "exact"
        # default neighbours of a regular polygon: uav1 left, uav3 right (N = 3)
        assert node.inputs.left_ring[0] == "uav1" and node.inputs.right_ring[0] == "uav3"
        ok = node.set_parameters([Parameter("alpha", value=2.0),
                                  Parameter("formationShapeWeight", value=-0.5)])
        assert all(r.successful for r in ok)
        assert node.core.params.alpha == 2.0 and node.core.params.formationShapeWeight == -0.5
        bad = node.set_parameters([Parameter("expFiltConst", value=1.5)])
        assert not bad[0].successful and "expFiltConst" in bad[0].reason
        assert node.core.params.expFiltConst == 0.2
        frozen = node.set_parameters([Parameter("tau_a", value=7)])
        assert not frozen[0].successful and "cannot change while running" in frozen[0].reason
        assert isinstance(ParameterMsg(), ParameterMsg)
        node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)


def test_node_clock_reads_the_rcl_clock_in_sim_and_wall_time():
    """FFNode.now() == get_clock().now() in seconds: simulated (override) and system time."""
    from rclpy.time import Time
    from rclpy.time_source import TimeSource

    from formation_follower.nodes.target_node import TargetNode

    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    try:
        sim = TargetNode(context=ctx, parameter_overrides=[Parameter("use_sim_time",
                                                                     value=True)])
        ts = TimeSource()
        ts.attach_clock(sim.get_clock())
        ts.ros_time_is_active = True
        for ns in (0, 1, 1_234_567_891, 86_400_000_000_123):
            sim.get_clock().set_ros_time_override(
                Time(nanoseconds=ns, clock_type=sim.get_clock().clock_type))
            assert sim.now() == ns * 1e-9 == sim.get_clock().now().nanoseconds * 1e-9
        wall = TargetNode(context=ctx, namespace="/w")
        before = time.time()
        t = wall.now()
        assert before - 1.0 < t < time.time() + 1.0  # the system clock, seconds
        sim.destroy_node()
        wall.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)
