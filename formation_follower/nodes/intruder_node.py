"""``intruder``: a foreign node publishing plausible messages on one of the formation's
topics (the scenario fault ``faults.intruder``; it runs no graph watch).

Within [``start``, ``stop``) (clock time [s]; epoch seconds in the multi-process mode) on a
``target_detection`` topic: the principal point moved by ``offset`` [px] at ``rate``; on the
others: each genuine message copied with ``offset`` [m, m/s] added to x, y. ``out_file``
(JSON): when it ``created``, ``matched`` (the watch's delay starts here), ``destroyed``.
"""

from __future__ import annotations

import json
import sys
from collections import deque
from pathlib import Path

from geometry_msgs.msg import PointStamped, PoseStamped, TwistStamped
from nav_msgs.msg import Odometry

from ..core.camera.intrinsics import CameraIntrinsics
from .common import DEFAULT_QOS, FFNode, declare, run_nodes
from .messages import point_msg, type_name, typestore

#: The message type of each topic an intruder can take (``sim.world.faults.INTRUDER_TOPICS``).
TOPIC_TYPES = {"target_detection": PointStamped, "odometry": Odometry,
               "formation/peer_state": Odometry, "formation/predicted_velocity": TwistStamped,
               "formation/target_estimate": Odometry, "reference": PoseStamped}


def shifted(msg, dx: float, dy: float):
    """``msg`` (a fresh rosbags message) with (dx, dy) added to its position (velocity)."""
    if hasattr(msg, "pose"):
        p = msg.pose.pose.position if hasattr(msg.pose, "pose") else msg.pose.position
        p.x, p.y = p.x + dx, p.y + dy
    else:
        msg.twist.linear.x += dx
        msg.twist.linear.y += dy
    return msg


class IntruderNode(FFNode):
    """The foreign publisher of one ``faults.intruder`` entry (see the module docstring)."""

    def __init__(self, **kwargs) -> None:
        super().__init__("intruder", **kwargs)
        self.topic = declare(self, "topic", "/uav1/target_detection", "the topic to publish on")
        suffix = self.topic.strip("/").partition("/")[2]
        if suffix not in TOPIC_TYPES:
            raise ValueError(f"topic {self.topic!r}: expected /uav<i>/<{' | '.join(TOPIC_TYPES)}>")
        self.msg_type = TOPIC_TYPES[suffix]
        self.start = float(declare(self, "start", 0.0, "clock time to begin [s]"))
        self.stop = float(declare(self, "stop", 1e18, "clock time to end [s]"))
        self.offset = [float(v) for v in declare(self, "offset", [200.0, 0.0],
                                                 "added to the truth: px, m or m/s")]
        self.out = declare(self, "out_file", "", "JSON of the times (empty: none)")
        rate = float(declare(self, "rate", 30.0, "detections a second [Hz]", min=1.0, max=1000.0))
        intr = CameraIntrinsics.thesis_default()
        self.pixel = (intr.cx + self.offset[0], intr.cy + self.offset[1])
        self.frame = f"{self.topic.strip('/').partition('/')[0]}/camera"
        self.pub = self.sub = None
        self.sent: deque[bytes] = deque(maxlen=64)  # own copies heard back
        self.times: dict[str, float] = {}
        self.timer = self.create_timer(1.0 / rate, self._tick)

    def _tick(self) -> None:
        now = self.now()
        if self.pub is None and self.start <= now < self.stop:
            self.pub = self.publisher(self.msg_type, self.topic, DEFAULT_QOS)
            if self.msg_type is not PointStamped:
                self.sub = self.create_subscription(self.msg_type, self.topic, self._copy,
                                                    DEFAULT_QOS, raw=True)
            self._note("created", now)
        if self.pub is None:
            return
        if now >= self.stop:
            self.destroy_publisher(self.pub.publisher)
            if self.sub is not None:
                self.destroy_subscription(self.sub)
            self.pub = self.sub = None
            self.start = float("inf")
            self._note("destroyed", now)
            return
        subs = self.count_subscribers(self.topic)
        if "matched" not in self.times and subs and self.pub.publisher.get_subscription_count(
                ) >= subs:
            self._note("matched", now)
        if self.msg_type is PointStamped:
            self.pub.publish(point_msg(now, self.frame, (*self.pixel, 0.0)))

    def _copy(self, data: bytes) -> None:
        if self.pub is None or data in self.sent:
            return
        msg = typestore().deserialize_cdr(data, type_name(self.msg_type))
        out = typestore().serialize_cdr(shifted(msg, *self.offset), type_name(self.msg_type))
        self.sent.append(bytes(out))
        self.pub.publisher.publish(bytes(out))

    def _note(self, what: str, t: float) -> None:
        self.times[what] = t
        self.get_logger().warning(f"intruder on {self.topic}: {what} at {t:.3f}")
        if self.out:
            Path(self.out).write_text(json.dumps(dict(self.times, topic=self.topic,
                                                      node=self.get_fully_qualified_name())))


def main(args: list[str] | None = None) -> int:
    """``python -m formation_follower.nodes.intruder_node --ros-args ...``."""
    return run_nodes(lambda: [IntruderNode()], list(sys.argv if args is None else args),
                     "intruder")


if __name__ == "__main__":
    raise SystemExit(main())
