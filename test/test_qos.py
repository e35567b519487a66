"""REP 2003 across processes: every topic the README's nodes publish reaches a plain
rclpy subscriber (reliable, depth 10, as ``create_subscription(T, topic, cb, 10)``)
and a best-effort one (``qos_profile_sensor_data``) in another process.

The nodes run as a user starts them (``python -m`` with ``--ros-args``, a parameter
file, a namespace), in real time: the target; uav1's ``mpc_tracker``,
``camera_simulator`` and ``follower`` as three processes; uav2 as one ``uav_stack``
with the rendering camera and the ``detector``; and the ``recorder``, which
publishes nothing of its own: a reliable publisher of this process must match it.
uav2's camera also draws two patterned UAVs, ``ghost_left`` and ``ghost_right``, whose
odometry this process publishes just above the top edge of the target area of uav2's
image, one left and one right of the optical axis (wherever uav2 flies), so that the
detector publishes ``neighbours/left`` and ``neighbours/right``.
Every wait is bounded and polled; a failure names the topic, the QoS it was
expected with and what the publishers on it offer.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, PoseArray, PoseStamped, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from ros_probe import probe_node
from sensor_msgs.msg import CameraInfo, Image, Range
from std_msgs.msg import Header
from visualization_msgs.msg import MarkerArray

from formation_follower.core.geometry import rotate2, yaw_from_quat
from formation_follower.paths import config_dir

CONFIG = config_dir()
PARAMS = ["--params-file", str(CONFIG / "mixing.yaml")]
# facing the target (at the origin) from 6 m behind it: the camera sees it
POSE = ["-p", "initial_pose:=[-6.0, 0.0, 7.0, 0.0]"]
# a busy machine can hold a message back for seconds: a QoS test keeps what comes late
LATE_OK = ["-p", "delayThreshold:=60.0"]
NODES = {  # name: (module, arguments after the module)
    "target": ("target_node", ["--ros-args"] + PARAMS),
    "mpc_tracker": ("mpc_tracker_node", ["--ros-args"] + PARAMS + POSE + ["-r", "__ns:=/uav1"]),
    "camera_simulator": ("camera_simulator_node",
                         ["--ros-args"] + PARAMS + LATE_OK + ["-r", "__ns:=/uav1"]),
    # a collision radius wider than the two UAVs' distance (both start at POSE): uav1's
    # avoidance changes every setpoint, so ~/avoided is published all along
    "follower": ("follower_node", ["--ros-args"] + PARAMS + LATE_OK + [
        "-p", "collisionRadius:=50.0", "-r", "__ns:=/uav1"]),
    # rendering may lag far behind real time on a busy machine: LATE_OK keeps its images
    "uav_stack": ("uav_stack", ["--detector", "--ros-args"] + PARAMS + POSE + LATE_OK + [
        "-p", "render:=true", "-p", "camera_rate:=5.0", "-r", "__ns:=/uav2",
        "-p", "neighbour_names:=[ghost_left, ghost_right]",
        # uav2 holds its pose (no setpoint, no turn, no avoidance of uav1, which starts at
        # the same point): moving, with this process's ghost odometry lagging on a busy
        # machine, it let the ghosts into the target area, and the detector dropped their
        # roles (seen once, load average 5.5)
        "-p", "beta:=0.0", "-p", "maxHeadingChange:=0.0", "-p", "collisionAvoidance:=false",
        # this process publishes the ghosts' odometry: trusted (nodes/graph_watch.py)
        "-p", "trustedPublishers:=[/uav1/, /uav2/, /target, /qos_probe]"]),
    "recorder": ("recorder_node", ["--ros-args", "-p", "formationSize:=3"]),
}
# topic: (message type, the nodes that publish it)
TOPICS = {
    "/target/odometry": (Odometry, "target"),
    "/uav1/odometry": (Odometry, "mpc_tracker"),
    "/uav1/target_detection": (PointStamped, "camera_simulator"),
    "/uav1/camera_info": (CameraInfo, "camera_simulator"),
    "/uav1/range": (Range, "camera_simulator"),
    "/uav1/reference": (PoseStamped, "follower"),
    "/uav1/formation/predicted_velocity": (TwistStamped, "follower"),
    "/uav1/formation/peer_state": (Odometry, "follower"),
    "/uav1/follower/target_estimate": (PointStamped, "follower"),
    "/uav1/follower/debug": (MarkerArray, "follower"),
    "/uav1/follower/avoided": (Header, "follower"),
    "/diagnostics": (DiagnosticArray, "follower, camera_simulator, mpc_tracker, uav_stack"),
    "/uav2/odometry": (Odometry, "uav_stack (mpc_tracker)"),
    "/uav2/image_raw": (Image, "uav_stack (camera_simulator, render)"),
    "/uav2/camera_info": (CameraInfo, "uav_stack (camera_simulator)"),
    "/uav2/range": (Range, "uav_stack (camera_simulator)"),
    "/uav2/reference": (PoseStamped, "uav_stack (follower)"),
    "/uav2/whycon/markers": (PoseArray, "uav_stack (detector)"),
    "/uav2/target_detection": (PointStamped, "uav_stack (detector)"),
    "/uav2/neighbours/left": (PointStamped, "uav_stack (detector), sees ghost_left"),
    "/uav2/neighbours/right": (PointStamped, "uav_stack (detector), sees ghost_right"),
}
# Where the ghosts fly in uav2's body frame (x forward, y left, z up), metres: 3 m ahead,
# 1 m to a side, 17 degrees below the camera (cpitch 0.7 rad: the image's top edge is
# 14.3 degrees below the horizon, the target area starts at 20) less the 0.15 m at which
# a UAV's pattern is drawn above it. Checked offline: the detector finds each of them.
_DOWN = np.tan(np.radians(17.0)) * np.hypot(3.0, 1.0) + 0.15
GHOSTS = {"ghost_left": np.array([3.211, 1.0, -0.05 - _DOWN]),
          "ghost_right": np.array([3.211, -1.0, -0.05 - _DOWN])}
PROFILES = {"reliable depth 10": QoSProfile(depth=10),
            "best effort (sensor data)": qos_profile_sensor_data}
TIMEOUT = 120.0  # seconds for every node to start and every topic to arrive (2 busy cores)


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(CONFIG.parent), env.get("PYTHONPATH", "")])
    return env


def _offered(node, topic: str) -> str:
    infos = node.get_publishers_info_by_topic(topic)
    if not infos:
        return "no publisher on the topic"
    return "; ".join(f"{i.node_namespace}/{i.node_name}: {i.qos_profile.reliability.name}, "
                     f"{i.qos_profile.durability.name}, depth {i.qos_profile.depth}"
                     for i in infos)


@pytest.fixture(scope="module")
def processes(tmp_path_factory):
    logs = tmp_path_factory.mktemp("qos_logs")
    procs = {}
    for name, (module, args) in NODES.items():
        with open(logs / f"{name}.log", "w") as out:  # a pipe could fill and block a node
            procs[name] = subprocess.Popen(
                [sys.executable, "-m", f"formation_follower.nodes.{module}"] + args,
                env=_env(), stdout=out, stderr=subprocess.STDOUT, text=True)
        procs[name].log = logs / f"{name}.log"
    yield procs
    for p in procs.values():
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in procs.values():
        try:
            p.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            p.kill()
            p.communicate()


@pytest.fixture(scope="module")
def probe():
    with probe_node("qos_probe") as pair:
        yield pair


def _dead(processes) -> str:
    dead = {n: p for n, p in processes.items() if p.poll() is not None}
    return "; ".join(f"{n} exited {p.returncode}: {p.log.read_text()[-500:]}"
                     for n, p in dead.items())


def _fly_ghosts(node):
    """Publish each ghost's odometry at its offset from uav2, on every uav2 odometry."""
    pubs = {name: node.create_publisher(Odometry, f"/{name}/odometry", 10) for name in GHOSTS}

    def on_uav2(msg: Odometry) -> None:
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        yaw = yaw_from_quat(q.x, q.y, q.z, q.w)
        for name, (bx, by, bz) in GHOSTS.items():
            dx, dy = rotate2(bx, by, yaw)  # body to world axes
            out = Odometry()
            out.header.stamp = msg.header.stamp
            out.header.frame_id = msg.header.frame_id
            out.pose.pose.position.x = p.x + dx
            out.pose.pose.position.y = p.y + dy
            out.pose.pose.position.z = p.z + bz
            out.pose.pose.orientation.w = 1.0
            pubs[name].publish(out)

    node.create_subscription(Odometry, "/uav2/odometry", on_uav2, qos_profile_sensor_data)


def test_every_published_topic_reaches_reliable_and_best_effort_subscribers(processes,
                                                                          probe):
    node, ex = probe
    _fly_ghosts(node)
    got: dict[tuple[str, str], str] = {}  # (topic, profile) -> the type that came
    for topic, (msgtype, _) in TOPICS.items():
        for label, qos in PROFILES.items():
            node.create_subscription(
                msgtype, topic, lambda m, k=(topic, label): got.setdefault(k, type(m).__name__),
                qos)
    deadline = time.monotonic() + TIMEOUT
    want = {(t, label) for t in TOPICS for label in PROFILES}
    while not want <= got.keys() and time.monotonic() < deadline:
        dead = _dead(processes)
        assert not dead, f"a node died: {dead}"
        ex.spin_once(timeout_sec=0.1)
    missing = sorted(want - got.keys())
    assert not missing, "\n".join(
        f"{topic} (from {TOPICS[topic][1]}): expected a {TOPICS[topic][0].__name__} with a "
        f"{label} subscriber, none came in {TIMEOUT:g} s; publishers offer: "
        f"{_offered(node, topic)}" for topic, label in missing)
    wrong = {k: v for k, v in got.items() if v != TOPICS[k[0]][0].__name__}
    assert not wrong, f"unexpected message types: {wrong}"


def test_the_recorder_matches_a_default_qos_publisher(processes, probe):
    """The recorder subscribes to uav3's odometry (formationSize 3; no uav3 runs here)."""
    node, ex = probe
    pub = node.create_publisher(Odometry, "/uav3/odometry", 10)
    deadline = time.monotonic() + TIMEOUT
    while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
        dead = _dead(processes)
        assert not dead, f"a node died: {dead}"
        ex.spin_once(timeout_sec=0.1)
    subs = node.get_subscriptions_info_by_topic("/uav3/odometry")
    assert pub.get_subscription_count() >= 1, (
        f"/uav3/odometry: expected the recorder to match a reliable depth-10 publisher, "
        f"matched {pub.get_subscription_count()}; subscriptions on the topic: "
        f"{[(s.node_name, s.qos_profile.reliability.name) for s in subs]}")
