"""A recorded bag (the recorder's rosbag2 MCAP, read with ``rosbags``) as a track.

Reads, for uav1..uavN, ``odometry`` (position and attitude), ``target_detection``,
``follower/target_estimate``, ``follower/avoided`` and ``camera_info``, plus
``/target/odometry`` and ``/diagnostics`` (its ERROR statuses become events,
:class:`~.events.DiagnosticWatch`). The streams are sampled at the control ticks the
way every run's metrics are (``StreamRecorder.to_runlog``); the attitude at a tick is
that of the newest odometry.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.camera.intrinsics import CameraIntrinsics
from ..sim.analysis.metrics import CONTROL_RATE
from ..sim.analysis.recording import StreamRecorder
from .events import DiagnosticWatch, ViewEvent
from .track import ALIVE_TIMEOUT, DETECTION_TIMEOUT, ViewTrack, track_from_runlog

UAV_TOPIC = re.compile(r"^/uav(\d+)/(odometry|target_detection|follower/target_estimate|"
                       r"follower/avoided|camera_info)$")


@dataclass
class BagRun:
    """What a bag holds: the track, its events, its size and camera (None: no
    camera_info in the bag)."""

    track: ViewTrack
    events: list[ViewEvent]
    size: int
    intrinsics: CameraIntrinsics | None


def bag_folder(path: Path) -> Path:
    """The bag to open for ``path``: a rosbag2 folder, or the ``.mcap`` inside one (the
    recorder's ``run.mcap`` beside ``run/`` is the same file)."""
    path = Path(path)
    if path.is_dir():
        return path
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such bag")
    twin = path.with_suffix("")
    if (twin / "metadata.yaml").exists():
        return twin
    return path


def read_bag(path: Path, start_time: float | None = None, rate: float = CONTROL_RATE
             ) -> BagRun:
    """Read the bag at ``path``.

    ``start_time``: the run's t = 0 on the bag's stamps (s; a multiprocess run's
    ``start_time`` of metrics.json), default the first target odometry (else the first
    message). Ticks every ``1 / rate`` s from there to the last message.
    """
    from rosbags.highlevel import AnyReader

    rec, diags, intrinsics, size = StreamRecorder(0), [], None, 0
    with AnyReader([bag_folder(path)]) as reader:
        conns = [c for c in reader.connections
                 if UAV_TOPIC.match(c.topic) or c.topic in ("/target/odometry", "/diagnostics")]
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == "/diagnostics":
                diags.append(msg)
                continue
            if conn.topic == "/target/odometry":
                p = msg.pose.pose.position
                rec.add_target(_stamp(msg.header.stamp), p.x, p.y, p.z)
                continue
            m = UAV_TOPIC.match(conn.topic)
            i, what = int(m.group(1)), m.group(2)
            size = max(size, i)
            if what == "camera_info":
                intrinsics = intrinsics or CameraIntrinsics.from_camera_info(
                    msg.width, msg.height, msg.k, msg.d)
            else:
                _add(rec, what, i, msg)
    rec.size = size
    return _sampled(rec, diags, intrinsics, start_time, rate)


def _stamp(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def _add(rec: StreamRecorder, what: str, i: int, msg) -> None:
    if what == "odometry":
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        t = _stamp(msg.header.stamp)
        rec.add("odometry", i, t, p.x, p.y, p.z)
        rec.add("attitude", i, t, q.x, q.y, q.z, q.w)
    elif what == "target_detection":
        rec.add("detection", i, _stamp(msg.header.stamp), msg.point.x, msg.point.y)
    elif what == "follower/target_estimate":
        p = msg.point
        rec.add("estimate", i, _stamp(msg.header.stamp), p.x, p.y, p.z)
    else:  # follower/avoided: a Header
        rec.add("avoided", i, _stamp(msg.stamp), 1.0)


def _sampled(rec: StreamRecorder, diags: list, intrinsics, start_time, rate) -> BagRun:
    stamps = [r[0] for r in rec.target] or [
        r[0] for rows in rec.streams.values() for r in rows[:1]]
    if not stamps:
        raise ValueError("the bag has no odometry of the target or of a UAV")
    t0 = float(start_time) if start_time is not None else min(stamps)
    t1 = max(max(r[0] for r in rows) for rows in [rec.target, *rec.streams.values()] if rows)
    rec = rec.shifted(-t0)
    ticks = np.arange(1, int((t1 - t0) * rate) + 1) / rate
    cx, cy = (intrinsics.cx, intrinsics.cy) if intrinsics is not None else (0.0, 0.0)
    log = rec.to_runlog(ticks, 1.0, (cx, cy), DETECTION_TIMEOUT, ALIVE_TIMEOUT)
    track = track_from_runlog(log, (cx, cy))
    for j in range(rec.size):
        # the newest attitude; estimates and avoidance within a tick (a flight's follower
        # ticks are not on this lattice)
        for kind, width, out, within in (("attitude", 4, track.quats, np.inf),
                                         ("estimate", 3, track.estimates, 1.0 / rate),
                                         ("avoided", 1, None, 1.0 / rate)):
            rows = _newest(rec.rows(kind, j + 1, width), ticks, within)
            if out is not None:
                ok = np.isfinite(rows[:, 0])
                out[ok, j] = rows[ok]
            else:
                track.avoided[:, j] = np.isfinite(rows[:, 0])
    track.attitude_known = True
    return BagRun(track, _diagnostic_events(diags, t0), rec.size, intrinsics)


def _newest(rows: np.ndarray, ticks: np.ndarray, within: float) -> np.ndarray:
    """The values of the newest row stamped in (tick - within, tick] at each tick (NaN:
    none); ``rows`` (M, 1 + width), stamp first."""
    out = np.full((len(ticks), rows.shape[1] - 1), np.nan)
    if not len(rows):
        return out
    rows = rows[np.argsort(rows[:, 0], kind="stable")]
    k = np.searchsorted(rows[:, 0], ticks + 1e-6, side="right") - 1
    ok = (k >= 0) & (ticks - rows[np.maximum(k, 0), 0] < within)
    out[ok] = rows[k[ok], 1:]
    return out


def _diagnostic_events(diags: list, t0: float) -> list[ViewEvent]:
    watch, out = DiagnosticWatch(), []
    for arr in diags:
        t = _stamp(arr.header.stamp) - t0
        for st in arr.status:
            level = st.level if isinstance(st.level, int) else ord(st.level)
            ev = watch.update(t, level, st.name, st.message,
                              {kv.key: kv.value for kv in st.values})
            if ev is not None:
                out.append(ev)
    return out
