"""``viewer``: watches a running formation from its topics in the Rerun web viewer.

Subscribes, for uav1..uavN (``formationSize``), ``odometry``, ``target_detection``,
``follower/target_estimate``, ``follower/avoided`` and ``camera_info``, plus
``/target/odometry`` and ``/diagnostics``, every one with the sensor-data profile
(REP 2003: best effort, keep last 5; a viewer wants the newest sample and must never
hold a publisher back). Each arrives serialized and only the newest of a topic is kept;
at ``rate`` (Hz, the node's clock) the newest ones are decoded into one row of the
viewer's track, and the rows are sent every ``push_period`` s
(``formation_follower.viewer``). A ``/diagnostics`` status at
level ERROR is an event (the hook of the graph watch, docs/viewer.md).

Parameters: ``formationSize``, ``scenario`` (a scenario file: terrain, path, camera
mounts; empty: flat ground and the thesis camera), ``port`` (web viewer, 0: 9090 when
free), ``rate``, ``push_period``, ``rrd`` (also write a recording), ``url_file`` (the
viewer's URL is written there once it serves), ``start_time`` (the node's clock at the
run's t = 0; 0: the first tick). Without Rerun the node logs how to install it and exits
with 2.

Run: ``viewer --ros-args -p formationSize:=6``; ``formation-launch ... --view``,
``formation-sim ... --view`` and ``formation.launch.py view:=true`` start it.
"""

from __future__ import annotations

import math
import sys
from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo
from std_msgs.msg import Header

from ..core.camera.intrinsics import CameraIntrinsics
from ..core.camera.model import CameraModel
from ..viewer.events import DiagnosticWatch, ViewEvent
from ..viewer.serve import INSTALL_HINT, ViewerUnavailableError
from ..viewer.track import ALIVE_TIMEOUT, DETECTION_TIMEOUT, ViewSetup, default_setup
from .common import SENSOR_QOS, FFNode, Rejects, declare, run_nodes
from .messages import shared_decode, stamp_seconds, type_name

#: topic suffix of a UAV -> message class
UAV_TOPICS = {"odometry": Odometry, "target_detection": PointStamped,
              "follower/target_estimate": PointStamped, "follower/avoided": Header,
              "camera_info": CameraInfo}


def scenario_setup(path: str, title: str) -> ViewSetup:
    """The scene of a scenario file (its world built as the simulator builds it)."""
    from ..sim.scenario.load import load_scenario
    from ..sim.scenario.world import build_world
    from ..viewer.track import setup_from_world

    return setup_from_world(build_world(load_scenario(path)), title)


class ViewerNode(FFNode):
    """The formation's topics into a viewer session (see the module docstring)."""

    def __init__(self, **kwargs) -> None:
        super().__init__("viewer", **kwargs)
        self.size = int(declare(self, "formationSize", 3, "N, the UAVs shown", min=1, max=1000))
        scenario = declare(self, "scenario", "", "scenario file of the scene; empty: flat "
                           "ground, the thesis camera")
        port = int(declare(self, "port", 0, "web viewer port (0: 9090 when free)", min=0,
                           max=65535))
        rate = float(declare(self, "rate", 10.0, "rows of the view per second [Hz]", min=0.5,
                             max=100.0))
        self.push_period = float(declare(self, "push_period", 0.5, "seconds between two "
                                         "sends to the viewer (rows are sent in batches)",
                                         min=0.0, max=10.0))
        self.last_push = -math.inf
        rrd = declare(self, "rrd", "", "also write the recording to this file")
        url_file = declare(self, "url_file", "", "write the viewer's URL to this file")
        self.start_time = float(declare(self, "start_time", 0.0, "clock time of t = 0 [s]; "
                                        "0: the first tick"))
        from ..viewer.session import ViewSession

        setup = scenario_setup(scenario, Path(scenario).stem) if scenario else \
            default_setup(self.size, title=f"formation of {self.size}")
        if setup.size != self.size:
            raise ValueError(f"formationSize {self.size}: the scenario {scenario} has "
                             f"{setup.size} UAVs")
        self.session = ViewSession(setup, serve=True, port=port or None, rrd=rrd or None)
        self.camera_known = bool(scenario)
        if url_file:
            Path(url_file).write_text(self.session.served.url + "\n")
        self.get_logger().info(f"viewer at {self.session.served.url}")
        self.rejected = Counter()
        self.rejects = Rejects(self)
        self.latest: dict[tuple[str, int], bytes] = {}
        self.avoided: set[int] = set()
        self.events: list[ViewEvent] = []
        self.diag = DiagnosticWatch()
        self.decode = {cls: shared_decode(type_name(cls))
                       for cls in (Odometry, PointStamped, Header, CameraInfo, DiagnosticArray)}
        for i in range(1, self.size + 1):
            for suffix, cls in UAV_TOPICS.items():
                self.create_subscription(cls, f"/uav{i}/{suffix}",
                                         lambda raw, s=suffix, j=i: self._keep(s, j, raw),
                                         SENSOR_QOS, raw=True)
        self.create_subscription(Odometry, "/target/odometry",
                                 lambda raw: self._keep("target", 0, raw), SENSOR_QOS, raw=True)
        self.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics,
                                 SENSOR_QOS, raw=True)
        self.timer = self.create_timer(1.0 / rate, self._tick)

    # -- callbacks: keep the bytes, decode at the tick ----------------------------------
    def _keep(self, suffix: str, uav: int, raw: bytes) -> None:
        if suffix == "follower/avoided":
            self.avoided.add(uav)
        else:
            self.latest[(suffix, uav)] = raw

    def _decoded(self, suffix: str, uav: int, cls):
        raw = self.latest.get((suffix, uav))
        if raw is None:
            return None
        try:
            return self.decode[cls](raw)
        except Exception as e:  # bytes that are no valid message: drop and count
            del self.latest[(suffix, uav)]
            self.rejects(suffix, f"uav{uav}: {e}")
            return None

    def _on_diagnostics(self, raw: bytes) -> None:
        try:
            arr = self.decode[DiagnosticArray](raw)
        except Exception as e:
            self.rejects("diagnostics", str(e))
            return
        t = stamp_seconds(arr.header.stamp) - (self.start_time or 0.0)
        for st in arr.status:
            level = st.level if isinstance(st.level, int) else ord(st.level)
            ev = self.diag.update(t, level, st.name, st.message,
                                  {kv.key: kv.value for kv in st.values})
            if ev is not None:
                self.events.append(ev)

    # -- the tick ----------------------------------------------------------------------
    def _pose(self, i: int, now: float):
        """(position, quaternion, live) of uav<i>'s newest odometry."""
        msg = self._decoded("odometry", i, Odometry)
        if msg is None:
            return None, None, False
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        quat = (q.x, q.y, q.z, q.w)
        if not all(math.isfinite(c) for c in (p.x, p.y, p.z, *quat)) or \
                sum(c * c for c in quat) < 1e-12:
            del self.latest[("odometry", i)]
            self.rejects("odometry", f"uav{i}: a position or attitude that is no number")
            return None, None, False
        return (p.x, p.y, p.z), quat, now - stamp_seconds(msg.header.stamp) <= ALIVE_TIMEOUT

    def _point(self, suffix: str, i: int, now: float, within: float):
        msg = self._decoded(suffix, i, PointStamped)
        if msg is None or now - stamp_seconds(msg.header.stamp) > within:
            return None
        return msg.point

    def _camera(self, i: int) -> None:
        """The first camera_info sets the cameras of a scene without a scenario."""
        msg = self._decoded("camera_info", i, CameraInfo)
        if msg is None or self.camera_known:
            return
        try:
            intr = CameraIntrinsics.from_camera_info(msg.width, msg.height, msg.k, msg.d)
        except ValueError as e:
            self.rejects("camera_info", str(e))
            return
        self.camera_known = True
        setup = self.session.setup
        cams = tuple(CameraModel(intr, c.mount) for c in setup.cameras)
        self.session.scene.setup = self.session.setup = replace(setup, cameras=cams)

    def _tick(self) -> None:
        now = self.now()
        if not self.start_time:
            self.start_time = now
        n = self.size
        pos, quat = np.full((n, 3), np.nan), np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
        alive, px = np.zeros(n, bool), np.full((n, 2), np.nan)
        est = np.full((n, 3), np.nan)
        for j in range(n):
            i = j + 1
            self._camera(i)
            p, q, alive[j] = self._pose(i, now)
            if p is not None:
                pos[j], quat[j] = p, q
            d = self._point("target_detection", i, now, DETECTION_TIMEOUT)
            if d is not None:
                px[j] = d.x, d.y
            e = self._point("follower/target_estimate", i, now, self.timer_period())
            if e is not None:
                est[j] = e.x, e.y, e.z
        target = np.full(3, np.nan)
        msg = self._decoded("target", 0, Odometry)
        if msg is not None:
            p = msg.pose.pose.position
            target[:] = p.x, p.y, p.z
        avoided = np.array([i + 1 in self.avoided for i in range(n)])
        self.avoided.clear()
        self.session.builder.add(now - self.start_time, target, pos, quat, alive, px, est,
                                 avoided)
        if now - self.last_push >= self.push_period or now < self.last_push:
            self.last_push = now
            events, self.events = self.events, []
            self.session.stream.push(events)

    def timer_period(self) -> float:
        """Seconds between two rows."""
        return self.timer.timer_period_ns * 1e-9

    def close(self) -> None:
        """Send what is left and finish the recording (the ``rrd`` file is complete)."""
        self.session.stream.push(self.events)
        self.session.close()


def main(args: list[str] | None = None) -> int:
    """Console script ``viewer``."""
    try:
        from ..viewer.serve import require_rerun

        require_rerun()
    except ViewerUnavailableError:
        print(f"viewer: {INSTALL_HINT}")
        return 2
    argv = list(sys.argv if args is None else args)
    return run_nodes(lambda: [ViewerNode()], argv, "viewer",
                     on_exit=lambda nodes: [n.close() for n in nodes])


if __name__ == "__main__":
    raise SystemExit(main())
