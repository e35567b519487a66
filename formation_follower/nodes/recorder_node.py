"""``recorder``: records a formation run to a rosbag2 MCAP bag and to the metric streams.

Every UAV topic of ``UAV_TOPICS``, the targets' odometry and ``/diagnostics`` go into the bag
as the serialized bytes DDS delivers; the stamped values also go into a ``StreamRecorder``,
from which every mode computes its metrics. The bag: ``<out>/run/`` and a hard link
``<out>/run.mcap`` (for Foxglove and PlotJuggler).
"""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, PoseStamped, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message
from sensor_msgs.msg import CameraInfo, Range
from std_msgs.msg import Header
from visualization_msgs.msg import MarkerArray

from ..sim.analysis.recording import StreamRecorder
from .common import FFNode, declare, run_nodes
from .messages import stamp_seconds, typestore

#: Reliable and deep, as ``ros2 bag record`` subscribes: every message is wanted.
RECORDER_QOS = QoSProfile(depth=100)

#: The statuses whose level changes are kept (``alerts``): the graph watch's, the members'.
ALERT_SUFFIXES = ("/graph", "/members")
# topic suffix -> (message class, rosbags type name, stream kind)
UAV_TOPICS = {
    "odometry": (Odometry, "nav_msgs/msg/Odometry", "odometry"),
    "target_detection": (PointStamped, "geometry_msgs/msg/PointStamped", "detection"),
    "reference": (PoseStamped, "geometry_msgs/msg/PoseStamped", "reference"),
    "formation/predicted_velocity": (TwistStamped, "geometry_msgs/msg/TwistStamped",
                                     "velocity"),
    "follower/target_estimate": (PointStamped, "geometry_msgs/msg/PointStamped", "estimate"),
    "follower/avoided": (Header, "std_msgs/msg/Header", "avoided"),
    "range": (Range, "sensor_msgs/msg/Range", None),
    "follower/debug": (MarkerArray, "visualization_msgs/msg/MarkerArray", None),
    "camera_info": (CameraInfo, "sensor_msgs/msg/CameraInfo", None),
}


def stream_sample(kind: str, msg) -> tuple[float, tuple[float, ...]]:
    """(stamp [s], the values a stream keeps) of a message (rclpy's or rosbags').

    ``odometry``, ``estimate``: position [m, world]; ``detection``: (u, v, 0) [px];
    ``reference``: [m, relative]; ``velocity``: x, y [m/s, world]; ``avoided``: (1.0,).
    """
    if kind == "avoided":
        return stamp_seconds(msg.stamp), (1.0,)
    stamp = stamp_seconds(msg.header.stamp)
    if kind == "velocity":
        v = msg.twist.linear
        return stamp, (v.x, v.y)
    if kind == "odometry":
        p = msg.pose.pose.position
    elif kind == "reference":
        p = msg.pose.position
    elif kind in ("detection", "estimate"):
        p = msg.point
    else:
        raise KeyError(kind)
    return stamp, (p.x, p.y, p.z)


class BagWriter:
    """A rosbag2 MCAP bag written with ``rosbags`` to ``out_dir/run/`` and ``out_dir/run.mcap``."""

    def __init__(self, out_dir: Path) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer

        self.out_dir = Path(out_dir)
        self.folder = self.out_dir / "run"
        if self.folder.exists():
            shutil.rmtree(self.folder)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.typestore = typestore()
        self.writer = Writer(self.folder, version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self.connections: dict[str, object] = {}
        self.count = 0

    def write(self, topic: str, msgtype: str, msg, t_ns: int) -> None:
        """Append one message (rclpy's or serialized bytes) received at ``t_ns`` [ns]."""
        conn = self.connections.get(topic)
        if conn is None:
            conn = self.connections[topic] = self.writer.add_connection(
                topic, msgtype, typestore=self.typestore)
        data = msg if isinstance(msg, bytes | bytearray | memoryview) else \
            serialize_message(msg)
        self.writer.write(conn, t_ns, data)
        self.count += 1

    def close(self) -> Path:
        """Finish the bag; return the path of ``run.mcap``."""
        self.writer.close()
        link = self.out_dir / "run.mcap"
        if link.exists():
            link.unlink()
        try:
            os.link(self.folder / "run.mcap", link)
        except OSError:
            shutil.copyfile(self.folder / "run.mcap", link)
        return link


class RecorderNode(FFNode):
    """Subscribes to every topic of the formation; records them."""

    def __init__(self, size: int | None = None, out_dir: str | None = None, **kwargs) -> None:
        super().__init__("recorder", **kwargs)
        self.size = int(declare(self, "formationSize", 3 if size is None else size,
                                "N, the UAVs to record", min=1, max=1000))
        names = [n for n in declare(self, "uav_names", [""], "the UAVs to record, by name "
                                    "(default: uav1 .. uav<formationSize>)") if n]
        self.names = names or [f"uav{i}" for i in range(1, self.size + 1)]
        self.size = len(self.names)
        targets = [t for t in declare(self, "target_topics", ["/target/odometry"], "each "
                                      "formation's target odometry, in formation order") if t]
        out = declare(self, "out_dir", out_dir or "", "folder of the bag; empty: no bag")
        self.streams = StreamRecorder(self.size)
        self.rejected: dict[str, dict[str, int]] = {}
        self.levels: dict[str, int] = {}  # the last level of each alert status
        self.alerts: list[dict] = []  # its changes: t (node clock, s), name, level, ...
        self.bag = BagWriter(Path(out)) if out else None
        self.typestore = typestore()  # reads the streams' bytes
        for i, name in enumerate(self.names, start=1):
            for suffix, (cls, typename, kind) in UAV_TOPICS.items():
                topic = f"/{name}/{suffix}"
                self.create_subscription(
                    cls, topic, lambda m, t=topic, n=typename, k=kind, j=i:
                    self._on(t, n, k, j, m), RECORDER_QOS, raw=True)
        for k, topic in enumerate(targets or ["/target/odometry"]):
            self.create_subscription(Odometry, topic, lambda m, t=topic, g=k:
                                     self._on_target(t, g, m), RECORDER_QOS, raw=True)
        self.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, RECORDER_QOS,
                                 raw=True)
        self.start_graph_watch("recorder")

    def _t_ns(self) -> int:
        return self.now_ns()

    def _on(self, topic: str, typename: str, kind: str | None, uav: int, raw: bytes) -> None:
        if self.bag is not None:
            self.bag.write(topic, typename, raw, self._t_ns())
        if kind is not None:
            stamp, values = stream_sample(kind, self.typestore.deserialize_cdr(raw, typename))
            self.streams.add(kind, uav, stamp, *values)

    def _on_target(self, topic: str, group: int, raw: bytes) -> None:
        typename = "nav_msgs/msg/Odometry"
        if self.bag is not None:
            self.bag.write(topic, typename, raw, self._t_ns())
        stamp, values = stream_sample("odometry", self.typestore.deserialize_cdr(raw, typename))
        self.streams.add_target(stamp, *values, group=group)

    def _on_diag(self, raw: bytes) -> None:
        typename = "diagnostic_msgs/msg/DiagnosticArray"
        if self.bag is not None:
            self.bag.write("/diagnostics", typename, raw, self._t_ns())
        for st in self.typestore.deserialize_cdr(raw, typename).status:
            if st.name.endswith("/rejected"):
                self.rejected[st.name] = {kv.key: int(kv.value) for kv in st.values}
            elif st.name.endswith(ALERT_SUFFIXES) and self.levels.get(st.name) != st.level:
                self.levels[st.name] = st.level
                self.alerts.append({"t": self.now(), "name": st.name, "level": int(st.level),
                                    "message": st.message,
                                    "values": {kv.key: kv.value for kv in st.values}})

    def rejected_total(self) -> dict[str, int]:
        """Rejected inputs by kind, summed over the followers."""
        total: dict[str, int] = {}
        for counts in self.rejected.values():
            for k, v in counts.items():
                total[k] = total.get(k, 0) + v
        return total

    def close(self) -> Path | None:
        """Finish the bag."""
        return self.bag.close() if self.bag is not None else None


def main(args: list[str] | None = None) -> int:
    """Console script ``recorder`` (the bag is finished on Ctrl-C / SIGTERM)."""
    argv = list(sys.argv if args is None else args)
    return run_nodes(lambda: [RecorderNode()], argv, "recorder",
                     on_exit=lambda nodes: [n.close() for n in nodes])


if __name__ == "__main__":
    raise SystemExit(main())
