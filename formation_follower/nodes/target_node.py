"""``target``: the followed object moving along a scenario path over the terrain.

Publishes ``/target/odometry`` (nav_msgs/Odometry, world frame; ``topic``: e.g.
``/b/target/odometry`` for formation ``b`` of an airspace) at ``rate``, with the
system-default QoS (REP 2003: reliable, depth 10; overridable by parameters).
"""

from __future__ import annotations

import yaml
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile

from ..sim.world.target import make_path, target_position, target_velocity
from ..sim.world.terrain import make_terrain
from .common import DEFAULT_QOS, FFNode, declare, spin_node
from .messages import fill_odometry, new

DEFAULT_PATH = "{type: waypoints, points: [[0, 0], [32, 0], [0, 0]], speed: 0.8, " \
               "pauses: [[40.0, 10.0]]}"


class TargetNode(FFNode):
    """Moves a point along a path (waypoints, circle, figure8) at a height above the terrain."""

    def __init__(self, qos: QoSProfile = DEFAULT_QOS, **kwargs) -> None:
        super().__init__("target", **kwargs)
        self.path = make_path(yaml.safe_load(declare(
            self, "path", DEFAULT_PATH, "the scenario's target.path block as YAML")))
        self.terrain = make_terrain(yaml.safe_load(declare(
            self, "terrain", "{type: flat}", "terrain model (YAML of the scenario's terrain)")))
        self.height = float(declare(self, "height", 3.0, "height above the ground [m]",
                                    min=0.0, max=1000.0))
        rate = float(declare(self, "rate", 100.0, "publication rate [Hz]", min=1.0, max=1000.0))
        self.frame = declare(self, "world_frame", "world", "frame of the odometry")
        self.start_time = float(declare(self, "start_time", 0.0, "clock time of the path's "
                                        "t = 0 (wall seconds in the multi-process mode); "
                                        "the target waits at its start before it [s]"))
        topic = declare(self, "topic", "/target/odometry", "the odometry topic")
        self.pub = self.publisher(Odometry, topic, qos)
        self.child_frame = topic.strip("/").removesuffix("/odometry") or "target"
        self.timer = self.create_timer(1.0 / rate, self._tick)

    def _tick(self) -> None:
        now = self.now()
        t = max(0.0, now - self.start_time)  # path time
        pos = target_position(self.path, self.terrain, self.height, t)
        vel = (target_velocity(self.path, self.terrain, t) if now >= self.start_time
               else (0.0, 0.0, 0.0))
        self.pub.publish(fill_odometry(new(Odometry), now, self.frame, self.child_frame, pos,
                                       (0.0, 0.0, 0.0, 1.0), vel))


def main(args: list[str] | None = None) -> int:
    """Console script ``target``."""
    return spin_node(TargetNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
