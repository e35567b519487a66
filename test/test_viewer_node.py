"""The ``viewer`` node watching topics from another process: what it records is what was
published, a ``/diagnostics`` ERROR becomes an event (the graph watch's hook), a bad
message is dropped and counted, and it subscribes with the sensor-data profile."""

import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Odometry
from rclpy.qos import ReliabilityPolicy
from ros_probe import probe_node
from viewer_fixtures import rrd_table

from formation_follower.core.geometry import quat_from_euler
from formation_follower.paths import config_dir

WAIT_S = 180.0  # a bound for a busy 2-core machine (start, discovery), not a timing
POSITIONS = {1: (4.0, -2.0, 7.0), 2: (-3.0, 5.0, 6.5)}
TARGET = (1.0, 1.0, 0.3)


def _odometry(node, pos, yaw=0.0):
    m = Odometry()
    m.header.stamp = node.get_clock().now().to_msg()
    m.header.frame_id = "world"
    m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z = pos
    q = m.pose.pose.orientation
    q.x, q.y, q.z, q.w = quat_from_euler(0.0, 0.0, yaw)
    return m


def test_the_viewer_node_records_the_topics_and_an_intruder_error(tmp_path):
    rrd, url_file = tmp_path / "view.rrd", tmp_path / "url.txt"
    env = dict(os.environ, PYTHONPATH=str(config_dir().parent))
    with open(tmp_path / "viewer.log", "w") as log:
        proc = subprocess.Popen(
            [sys.executable, "-m", "formation_follower.nodes.viewer_node", "--ros-args",
             "-p", "formationSize:=2", "-p", f"rrd:={rrd}", "-p", f"url_file:={url_file}",
             "-p", "rate:=20.0"], env=env, stdout=log, stderr=subprocess.STDOUT)
    try:
        with probe_node("viewer_feed") as (node, ex):
            pubs = {i: node.create_publisher(Odometry, f"/uav{i}/odometry", 10) for i in (1, 2)}
            det = node.create_publisher(PointStamped, "/uav1/target_detection", 10)
            target = node.create_publisher(Odometry, "/target/odometry", 10)
            diag = node.create_publisher(DiagnosticArray, "/diagnostics", 10)
            t0 = time.monotonic()
            while (node.count_subscribers("/uav2/odometry") < 1 or not url_file.exists()) \
                    and time.monotonic() - t0 < WAIT_S and proc.poll() is None:
                ex.spin_once(timeout_sec=0.1)
            assert proc.poll() is None, (tmp_path / "viewer.log").read_text()
            infos = node.get_subscriptions_info_by_topic("/uav1/odometry")
            assert [i.qos_profile.reliability for i in infos] == [ReliabilityPolicy.BEST_EFFORT]
            t1 = time.monotonic()
            while (elapsed := time.monotonic() - t1) < 3.0:
                for i, pub in pubs.items():
                    if i == 2 and 1.0 < elapsed < 1.4:
                        # uav2's newest is no number for several of the node's ticks (it
                        # decodes the newest message at each): dropped and counted, it goes on
                        pub.publish(_odometry(node, (math.nan, 0.0, 7.0)))
                    else:
                        pub.publish(_odometry(node, POSITIONS[i], yaw=0.5 * i))
                target.publish(_odometry(node, TARGET))
                d = PointStamped()
                d.header.stamp = node.get_clock().now().to_msg()
                d.point.x, d.point.y = 640.0, 360.0
                det.publish(d)
                if time.monotonic() - t1 > 1.0:  # the stranger arrives after a second
                    arr = DiagnosticArray()
                    arr.header.stamp = node.get_clock().now().to_msg()
                    arr.status = [DiagnosticStatus(
                        level=DiagnosticStatus.ERROR, name="uav1/follower/graph",
                        message="foreign publisher on /uav1/target_detection",
                        values=[KeyValue(key="event", value="intruder"),
                                KeyValue(key="node", value="/spy")])]
                    diag.publish(arr)
                ex.spin_once(timeout_sec=0.02)
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=WAIT_S)
    out = (tmp_path / "viewer.log").read_text()
    assert proc.returncode == 0, out
    assert "Traceback" not in out, out
    assert url_file.read_text().startswith("http://127.0.0.1:")
    uavs = rrd_table(rrd, "/world/uavs")
    last = uavs.column("/world/uavs:Points3D:positions").to_pylist()
    labels = uavs.column("/world/uavs:Points3D:labels").to_pylist()
    full = [(lab, pos) for lab, pos in zip(labels, last, strict=True) if lab == ["uav1", "uav2"]]
    assert full, "no row with both UAVs"
    for _, pos in full[-5:]:
        assert np.allclose(pos, [POSITIONS[1], POSITIONS[2]], atol=1e-5)
    target_rows = rrd_table(rrd, "/world/target").column(
        "/world/target:Points3D:positions").to_pylist()
    assert np.allclose(target_rows[-1][0], TARGET, atol=1e-5)
    texts = rrd_table(rrd, "/events").column("/events:TextLog:text").to_pylist()
    intruder = [t for t in texts if t and "foreign publisher" in t[0]]
    assert len(intruder) == 1 and "/spy" in intruder[0][0], texts
    assert "dropped odometry" in out, out
