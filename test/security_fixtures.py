"""Shared pieces of the security tests: what each camera truly sees in a recorded run, and
a graph snapshot of a running formation (the graph API of rclpy)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def bag_poses(bag: Path) -> dict[str, np.ndarray]:
    """Per odometry topic of the bag (``/uav<i>/odometry``, ``/target/odometry``): rows of
    (header stamp s, x, y, z, qx, qy, qz, qw), by stamp."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    rows: dict[str, list] = {}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        conns = [c for c in reader.connections if c.topic.endswith("/odometry")]
        for conn, _, raw in reader.messages(connections=conns):
            m = reader.deserialize(raw, conn.msgtype)
            p, q = m.pose.pose.position, m.pose.pose.orientation
            rows.setdefault(conn.topic, []).append(
                (m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec, p.x, p.y, p.z,
                 q.x, q.y, q.z, q.w))
    return {t: np.array(sorted(r)) for t, r in rows.items()}


def true_visibility(bag: Path, world, start_time: float, t0: float, t1: float,
                    rate: float = 25.0) -> dict[int, float]:
    """The fraction of the instants ``t0 + k / rate`` < ``t1`` (scenario seconds) at which
    the target truly projects into each UAV's camera (the camera simulator's projection
    of the recorded poses, no noise, no faults), by UAV index."""
    from formation_follower.core.camera.model import CameraModel
    from formation_follower.core.follower import default_camera
    from formation_follower.core.geometry import quat_to_rows

    poses = bag_poses(bag)
    target = poses["/target/odometry"]
    ticks = start_time + np.arange(t0, t1, 1.0 / rate)
    out = {}
    for u in world.uavs:
        cam = CameraModel(world.intrinsics.undistorted(), default_camera(u.params).mount)
        odo = poses[f"/{u.name}/odometry"]
        k = np.clip(np.searchsorted(odo[:, 0], ticks, side="right") - 1, 0, len(odo) - 1)
        j = np.clip(np.searchsorted(target[:, 0], ticks, side="right") - 1, 0, len(target) - 1)
        seen = [cam.project_point(tuple(target[b, 1:4]), tuple(odo[a, 1:4]),
                                  quat_to_rows(*odo[a, 4:8]), distort=False) is not None
                for a, b in zip(k, j, strict=True)]
        out[u.index] = float(np.mean(seen))
    return out
