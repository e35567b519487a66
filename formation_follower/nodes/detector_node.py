"""``detector``: WhyCon-style marker detection on ``image_raw`` (the thesis' WhyCon detector).

Per frame: ``whycon/markers`` (PoseArray, optical frame, possibly empty), and when found
``target_detection`` (x = u, y = v, raw pixels) and ``neighbours/left``, ``/right`` (optical
frame, m). Roles by ID when ``target_id`` >= 0, else by the thesis' role rules (image areas).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from geometry_msgs.msg import PointStamped, Pose, PoseArray
from rclpy.qos import QoSProfile
from sensor_msgs.msg import CameraInfo, Image

from ..core.inputs import StreamGuard
from ..vision.pattern import WhyconPattern
from ..vision.pipeline import DetectorPipeline
from .common import (
    DEFAULT_QOS,
    SENSOR_QOS,
    FFNode,
    Rejects,
    declare,
    spin_node,
)
from .messages import CameraInfoReader, new, stamp_seconds

if TYPE_CHECKING:  # the messages the nodes handle are rosbags'
    from rosbags.typesys.stores.ros2_jazzy import sensor_msgs__msg__CameraInfo as CameraInfoMsg
    from rosbags.typesys.stores.ros2_jazzy import sensor_msgs__msg__Image as ImageMsg


def image_to_array(msg: ImageMsg) -> np.ndarray:
    """A mono8 sensor_msgs/Image as an (H, W) uint8 array (ValueError otherwise)."""
    if msg.encoding not in ("mono8", "8UC1"):
        raise ValueError(f"image encoding {msg.encoding!r}: expected mono8")
    if msg.height == 0 or msg.width == 0 or msg.step < msg.width:
        raise ValueError(f"image {msg.width}x{msg.height} step {msg.step}: empty or short rows")
    buf = np.frombuffer(msg.data, dtype=np.uint8)
    if buf.size < msg.step * msg.height:
        raise ValueError(f"image data {buf.size} bytes: expected {msg.step * msg.height}")
    return buf[: msg.step * msg.height].reshape(msg.height, msg.step)[:, : msg.width]


class DetectorNode(FFNode):
    """Runs the detector on every image once camera_info has arrived (``qos``: the
    publications, ``qos_sensor``: image and camera_info)."""

    def __init__(self, qos: QoSProfile = DEFAULT_QOS, qos_sensor: QoSProfile = SENSOR_QOS,
                 **kwargs) -> None:
        super().__init__("detector", **kwargs)
        self.pattern = WhyconPattern(
            outer_diameter=float(declare(self, "outer_diameter", 0.4, "outer diameter of the "
                                         "black ring [m]", min=0.01, max=10.0)),
            id_bits=int(declare(self, "id_bits", 0, "bits of the ID necklace (0: plain)",
                                min=0, max=32)))
        ids = tuple(int(declare(self, f"{r}_id", -1, f"ID of the {r} pattern (-1: by image "
                                "area)", min=-1, max=2**31 - 1)) for r in
                    ("target", "left", "right"))
        self.ids = ids if ids[0] >= 0 else None
        self.tilt = float(declare(self, "cpitch", 0.7, "camera tilt below the horizontal "
                                  "[rad]"))
        self.pipeline: DetectorPipeline | None = None
        self.rejects = Rejects(self)
        self.camera_info = CameraInfoReader(self.rejects)
        self.guard = StreamGuard(float(declare(self, "delayThreshold", 0.8, "images older "
                                               "than this are dropped [s]", min=0.001,
                                               max=60.0)), self.rejected)
        self.start_diagnostics(declare(self, "uav_name", self.get_namespace().strip("/") or
                                       "uav1", "this UAV's name"))
        self.pub_markers = self.publisher(PoseArray, "whycon/markers", qos)
        # a new message per frame, which the follower of this process reads as it is
        self.pub_target = self.publisher(PointStamped, "target_detection", qos, shares=True)
        self.pub_left = self.publisher(PointStamped, "neighbours/left", qos)
        self.pub_right = self.publisher(PointStamped, "neighbours/right", qos)
        self.subscribe(CameraInfo, "camera_info", self._on_info, qos_sensor)
        self.subscribe(Image, "image_raw", self._on_image, qos_sensor)

    def _on_info(self, msg: CameraInfoMsg) -> None:
        intr = self.camera_info(msg)
        if intr is None:
            return
        self.pipeline = DetectorPipeline(intr.K, intr.D, intr.width, intr.height,
                                         self.pattern, self.tilt, self.ids)

    def _on_image(self, msg: ImageMsg) -> None:
        why = self.guard("image", stamp_seconds(msg.header.stamp), self.now(), ())
        if why:
            self.rejects.warn("image", why)
            return
        if self.pipeline is None:
            self.rejects("image", "no camera_info yet")
            return
        try:
            img = image_to_array(msg)
            if img.shape != (self.pipeline.detector.height, self.pipeline.detector.width):
                raise ValueError(f"image {img.shape[1]}x{img.shape[0]} does not match "
                                 "camera_info")
        except ValueError as e:
            self.rejects("image", str(e))
            return
        try:
            dets, target, left, right = self.pipeline(np.ascontiguousarray(img))
        except Exception as e:  # noqa: BLE001 - a frame must never take the node down
            self.rejects("image", f"detector failed on this frame: {type(e).__name__}: {e}")
            return
        for err in self.pipeline.errors:
            self.rejects.warn("role", err)
        header = msg.header  # the image's
        arr = new(PoseArray, header=header)
        for d in dets:
            p = new(Pose)
            p.position.x, p.position.y, p.position.z = (float(c) for c in d.position)
            p.orientation.w = 1.0
            arr.poses.append(p)
        self.pub_markers.publish(arr)
        if target is not None:
            t = new(PointStamped, header=header)
            t.point.x, t.point.y = float(target.u), float(target.v)
            self.pub_target.publish(t)
        for det, pub in ((left, self.pub_left), (right, self.pub_right)):
            if det is not None:
                m = new(PointStamped, header=header)
                m.point.x, m.point.y, m.point.z = (float(c) for c in det.position)
                pub.publish(m)


def main(args: list[str] | None = None) -> int:
    """Console script ``detector``."""
    return spin_node(DetectorNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
