"""``camera_simulator``: the target as pixels in this UAV's camera (thesis (35)-(39)).

From its own odometry and its target's (``target_topic``): ``target_detection`` (x = u,
y = v, raw pixels; only while the target is in view), ``camera_info`` and ``range`` (height
above the terrain). ``camera_info`` at ``camera_info_rate``: every frame when rendering, as a
driver does, else 1 Hz (the calibration does not change). Odometry subscribed best effort.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import yaml
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile
from sensor_msgs.msg import CameraInfo, Image, Range

from ..core.camera.intrinsics import CameraIntrinsics
from ..core.camera.model import CameraModel
from ..core.camera.mount import CameraMount
from ..core.inputs import StreamGuard
from ..sim.world.camera_sim import CameraSimConfig, CameraSimulator
from ..sim.world.faults import DelayLine, FaultSpec, render_seed
from ..sim.world.terrain import make_terrain
from ..vision.pattern import WhyconPattern
from ..vision.pipeline import RenderConfig, RenderedCamera
from .common import (
    DEFAULT_QOS,
    SENSOR_QOS,
    FFNode,
    RateLimit,
    Rejects,
    declare,
    spin_node,
    uav_index,
)
from .messages import new, point_msg, set_stamp, stamp_seconds, time_msg

if TYPE_CHECKING:  # the messages the nodes handle are rosbags'
    from rosbags.typesys.stores.ros2_jazzy import nav_msgs__msg__Odometry as OdometryMsg
    from rosbags.typesys.stores.ros2_jazzy import sensor_msgs__msg__CameraInfo as CameraInfoMsg


def camera_info_msg(intr: CameraIntrinsics, frame: str, t: float) -> CameraInfoMsg:
    """A CameraInfo of the intrinsics (plumb_bob; P = [K | 0], R = I)."""
    msg = new(CameraInfo)
    msg.header.stamp = time_msg(t)
    msg.header.frame_id = frame
    msg.width, msg.height = intr.width, intr.height
    msg.distortion_model = "plumb_bob"
    msg.d = np.array(intr.D, dtype=float)  # rosbags: numpy arrays
    msg.k = np.array(intr.K, dtype=float).ravel()
    msg.r = np.eye(3).ravel()
    K = intr.K
    msg.p = np.array([K[0, 0], 0.0, K[0, 2], 0.0, 0.0, K[1, 1], K[1, 2], 0.0, 0.0, 0.0, 1.0,
                      0.0])
    return msg


class CameraSimulatorNode(FFNode):
    """Projects the target with the core camera model at the camera rate (``qos``: the
    publications, ``qos_sensor``: the odometry)."""

    def __init__(self, qos: QoSProfile = DEFAULT_QOS, qos_sensor: QoSProfile = SENSOR_QOS,
                 **kwargs) -> None:
        super().__init__("camera_simulator", **kwargs)
        i = uav_index(self.get_namespace())
        self.uav = declare(self, "uav_name", f"uav{i}", "this UAV's name")
        rate = float(declare(self, "camera_rate", 30.0, "frames per second [Hz]", min=0.1,
                             max=1000.0))
        mount = self._declare_mount()
        self.render = bool(declare(self, "render", False, "publish rendered image_raw frames "
                                   "(for the detector node) instead of target_detection"))
        distort = bool(declare(self, "distort", self.render, "apply the lens distortion D "
                               "(58)"))
        intr = CameraIntrinsics.thesis_default()
        self.intrinsics = intr if distort else intr.undistorted()
        cfg = CameraSimConfig(
            noise_px=float(declare(self, "noise_px", 0.0, "pixel noise std [px]", min=0.0,
                                   max=1000.0)),
            distort=distort,
            range_noise=float(declare(self, "range_noise", 0.0, "range noise std [m]", min=0.0,
                                      max=100.0)))
        self.faults = self._declare_faults()
        seed = int(declare(self, "seed", i, "seed of the noise and faults", min=0,
                           max=2**31 - 1))
        terrain = make_terrain(yaml.safe_load(declare(
            self, "terrain", "{type: flat}", "terrain model (YAML of the scenario's terrain)")))
        self.sim = CameraSimulator(CameraModel(intr, mount), terrain, cfg,
                                   np.random.default_rng(seed), self.faults)
        self.frame = f"{self.uav}/camera"
        self.own = None
        self.target = None
        self.others: dict[str, tuple] = {}
        if self.render:
            self._start_rendering(CameraModel(intr, mount), distort, render_seed(seed), qos,
                                  qos_sensor)
        self.delayed: DelayLine[tuple[float, tuple[float, float]]] = DelayLine(
            self.faults.latency)
        self.rejects = Rejects(self)
        self.guard = StreamGuard(float(declare(self, "delayThreshold", 0.8, "data older than "
                                               "this is dropped [s]", min=0.001, max=60.0)),
                                 self.rejected)
        self.start_diagnostics(self.uav)
        self._start_publishing(qos)
        # the odometry comes faster than the frames: only the newest is read
        self.own_feed = self.subscribe_newest(Odometry, "odometry", qos_sensor)
        self.target_feed = self.subscribe_newest(Odometry, declare(
            self, "target_topic", "/target/odometry", "the odometry topic of the target this "
            "camera films"), qos_sensor)
        self.info_due = RateLimit(float(declare(
            self, "camera_info_rate", rate if self.render else 1.0, "the most camera_info "
            "a second, each with a frame [Hz]", min=0.01, max=1000.0)))
        self.timer = self.create_timer(1.0 / rate, self._tick)
        if self.faults.latency > 0.0:
            self.flush_timer = self.create_timer(0.01, self._flush)
        self._publish_info()

    def _start_publishing(self, qos: QoSProfile) -> None:
        """The publishers and the range's message, refilled at each frame (a detection is
        a new message, which the follower of this process reads as published)."""
        self.pub_det = self.publisher(PointStamped, "target_detection", qos, shares=True)
        self.pub_info = self.publisher(CameraInfo, "camera_info", qos)
        self.pub_range = self.publisher(Range, "range", qos)
        self.range_msg = new(Range, radiation_type=Range.INFRARED, field_of_view=0.05,
                             min_range=0.1, max_range=100.0)  # [rad, m]
        self.range_msg.header.frame_id = f"{self.uav}/range"
        self.info = camera_info_msg(self.intrinsics, self.frame, 0.0)

    def _declare_mount(self) -> CameraMount:
        """The camera's mounting on the body, (36)."""
        return CameraMount(t=tuple(float(declare(self, k, d, f"camera offset {k} [m]"))
                                   for k, d in (("cx", 0.211), ("cy", 0.0), ("cz", -0.05))),
                           roll=float(declare(self, "croll", 0.0, "camera roll [rad]")),
                           pitch=float(declare(self, "cpitch", 0.7, "camera pitch [rad]")),
                           yaw=float(declare(self, "cyaw", 0.0, "camera yaw [rad]")))

    def _start_rendering(self, camera: CameraModel, distort: bool, seed: int,
                         qos: QoSProfile, qos_sensor: QoSProfile) -> None:
        """The renderer, ``image_raw`` and the odometry of the UAVs it draws."""
        self.rendered = RenderedCamera(camera, RenderConfig(
            pattern=WhyconPattern(outer_diameter=float(declare(
                self, "outer_diameter", 0.4, "outer diameter of the target's pattern [m]",
                min=0.01, max=10.0))), distort=distort), np.random.default_rng(seed))
        self.pub_img = self.publisher(Image, "image_raw", qos)
        for name in declare(self, "neighbour_names", [""], "UAVs whose patterns are drawn "
                            "(their odometry)"):
            if name:
                self.subscribe(Odometry, f"/{name}/odometry",
                               lambda m, n=name: self._on_other(n, m), qos_sensor)

    def _declare_faults(self) -> FaultSpec:
        """The detection faults of the parameters."""
        def rate(name: str, description: str) -> float:
            return float(declare(self, name, 0.0, description, min=0.0, max=1.0))

        return FaultSpec(
            drop_rate=rate("drop_rate", "fraction of detections lost"),
            outlier_rate=rate("outlier_rate", "fraction of detections replaced by a random "
                              "pixel"),
            latency=float(declare(self, "latency", 0.0, "delay added to every detection [s]",
                                  min=0.0, max=10.0)),
            blackout=[tuple(x) for x in yaml.safe_load(declare(
                self, "blackout", "[]", "spans [[start s, duration s], ...] without "
                "detections (YAML)")) or ()])

    def _publish_info(self) -> None:
        set_stamp(self.info.header.stamp, self.now())  # the calibration does not change
        self.pub_info.publish(self.info)

    def _checked(self, kind: str, msg: OdometryMsg, stream: str):
        """(pos, quat, stamp) of a valid odometry, else None (dropped, counted, warned)."""
        p, q = msg.pose.pose.position, msg.pose.pose.orientation  # world frame
        pos, quat = (p.x, p.y, p.z), (q.x, q.y, q.z, q.w)
        stamp = stamp_seconds(msg.header.stamp)
        why = self.guard(kind, stamp, self.now(), pos + quat, stream)
        qx, qy, qz, qw = quat
        if why is None and qx * qx + qy * qy + qz * qz + qw * qw < 1e-6:
            why = "zero quaternion"
            self.rejected[kind] += 1
        if why:
            self.rejects.warn(kind, why)
            return None
        return pos, quat, stamp

    def _on_own(self, msg: OdometryMsg) -> None:
        self.own = self._checked("odometry", msg, "own") or self.own

    def _on_other(self, name: str, msg: OdometryMsg) -> None:
        got = self._checked("neighbour_odometry", msg, name)
        if got is not None:
            self.others[name] = got[0]

    def _on_target(self, msg: OdometryMsg) -> None:
        got = self._checked("target_odometry", msg, "target")
        if got is not None:
            self.target = got[0]

    def _tick(self) -> None:
        if self.info_due(self.now()):
            self._publish_info()
        own, target = self.own_feed.take(), self.target_feed.take()
        if own is not None:
            self._on_own(own)
        if target is not None:
            self._on_target(target)
        if self.own is None or self.target is None:
            return
        # the image is stamped with the pose it was taken from (its exposure time)
        pos, quat, t = self.own
        self._publish_range(t, float(self.sim.height(pos)))
        if self.render:
            if not self.faults.dark(t):  # blacked out: no frame, as in the rendered lockstep
                self._publish_image(t, self.rendered.frame(pos, quat, self.target,
                                                           list(self.others.values())))
            return
        px = self.sim.detect(pos, quat, self.target, t)
        if px is None:
            return
        if self.faults.latency > 0.0:
            self.delayed.hold(self.now(), (t, px))
        else:
            self._publish(t, px)

    def _publish_range(self, stamp: float, height: float) -> None:
        msg = self.range_msg
        msg.range = height
        set_stamp(msg.header.stamp, stamp)
        self.pub_range.publish(msg)

    def _publish(self, stamp: float, px) -> None:
        self.pub_det.publish(point_msg(stamp, self.frame, (px[0], px[1], 0.0)))  # u, v [px]

    def _publish_image(self, stamp: float, img: np.ndarray) -> None:
        msg = new(Image)
        msg.header.stamp = time_msg(stamp)
        msg.header.frame_id = self.frame
        msg.height, msg.width = img.shape
        msg.encoding, msg.is_bigendian, msg.step = "mono8", 0, img.shape[1]
        msg.data = np.ascontiguousarray(img, dtype=np.uint8).ravel()  # rosbags: uint8 array
        self.pub_img.publish(msg)

    def _flush(self) -> None:
        for stamp, px in self.delayed.release(self.now()):
            self._publish(stamp, px)


def main(args: list[str] | None = None) -> int:
    """Console script ``camera_simulator``."""
    return spin_node(CameraSimulatorNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
