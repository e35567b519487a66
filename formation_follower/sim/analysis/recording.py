"""Stamped message streams of a run, and the one way they become a ``RunLog``.

Every mode records the same streams; ``to_runlog`` samples them at each control tick t,
so every mode's metrics come from one computation: position = the newest odometry stamped
<= t; alive = one within ``alive_timeout``; detected = one stamped in
(t - ``detection_timeout``, t) (one stamped t is not yet delivered); setpoint, estimate
and avoided = the samples stamped t.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from .metrics import RunLog

KINDS = ("odometry", "detection", "reference", "estimate", "velocity", "avoided")


class StreamRecorder:
    """Stamped samples per (kind, UAV index 1..N); the target under index 0."""

    def __init__(self, size: int) -> None:
        self.size = size
        self.streams: dict[tuple[str, int], list[tuple]] = defaultdict(list)
        self.blocks: dict[tuple[str, int], list[np.ndarray]] = defaultdict(list)
        # per kind: (stamp, UAV indices, values (k, width)) of add_frame, not split up yet
        self.frames: dict[str, list[tuple[float, tuple[int, ...], np.ndarray]]] = \
            defaultdict(list)
        self.target: list[tuple] = []
        self.more_targets: dict[int, list[tuple]] = defaultdict(list)  # formations 1, 2, ..

    def add(self, kind: str, uav: int, stamp: float, *values: float) -> None:
        """Record one sample (``uav`` 1..N) of ``kind`` (see KINDS)."""
        self.streams[(kind, uav)].append((stamp, *values))

    def add_block(self, kind: str, uav: int, rows: np.ndarray) -> None:
        """Record many samples at once: ``rows`` (M, 1 + values), stamp first."""
        self.blocks[(kind, uav)].append(np.asarray(rows, dtype=float))

    def add_frame(self, kind: str, uavs: tuple[int, ...], stamp: float,
                  values: np.ndarray) -> None:
        """Record one sample of each UAV of ``uavs`` at ``stamp``: row k of ``values``
        (len(uavs), width) is UAV ``uavs[k]``'s; the array must not change afterwards."""
        self.frames[kind].append((stamp, uavs, values))

    def _split_frames(self) -> None:
        """The frames as blocks, one per UAV and run of frames of the same UAVs."""
        for kind, frames in self.frames.items():
            start = 0
            for end in range(1, len(frames) + 1):
                if end < len(frames) and frames[end][1] == frames[start][1]:
                    continue
                run = frames[start:end]
                stamps = np.array([f[0] for f in run], dtype=float)
                values = np.stack([f[2] for f in run])  # (frames, UAVs, width)
                for k, uav in enumerate(run[0][1]):
                    self.blocks[(kind, uav)].append(np.column_stack((stamps, values[:, k])))
                start = end
        self.frames.clear()

    def rows(self, kind: str, uav: int, width: int) -> np.ndarray:
        """Every sample of a stream as one (M, 1 + width) array, unsorted."""
        if self.frames:
            self._split_frames()
        parts = list(self.blocks.get((kind, uav), ()))
        rows = self.streams.get((kind, uav))
        if rows:
            parts.append(np.asarray(rows, dtype=float).reshape(len(rows), -1))
        if not parts:
            return np.empty((0, width + 1))
        return parts[0] if len(parts) == 1 else np.concatenate(parts)

    def add_target(self, stamp: float, x: float, y: float, z: float, group: int = 0) -> None:
        """Record one target position (world, metres) of formation ``group``."""
        (self.target if group == 0 else self.more_targets[group]).append((stamp, x, y, z))

    def _array(self, kind: str, uav: int, width: int) -> np.ndarray:
        a = self.rows(kind, uav, width)
        if len(a) == 0:
            return a
        return a[np.argsort(a[:, 0], kind="stable")]

    def to_runlog(self, ticks: np.ndarray, side: float, principal_point: tuple[float, float],
                  detection_timeout: float = 0.1, alive_timeout: float = 0.5,
                  rejected: dict | None = None, sim_time: float = 0.0,
                  wall_time: float = 0.0) -> RunLog:
        """Sample every stream at the control ``ticks`` (s).

        ``side``: a, m; ``principal_point``: c_x, c_y, px (for the centred pixel error).
        """
        T, N = len(ticks), self.size
        dt = float(ticks[1] - ticks[0]) if T > 1 else 0.04
        log = RunLog.empty(T, N, side=side, dt=dt)
        log.t = np.asarray(ticks, dtype=float)
        eps = 1e-6
        log.target = _sampled(self.target, ticks, eps, log.target)
        if self.more_targets:
            k_max = max(self.more_targets)
            log.targets = np.stack([log.target] + [
                _sampled(self.more_targets.get(k, []), ticks, eps, log.target * np.nan)
                for k in range(1, k_max + 1)])
        for j in range(N):
            odo = self._array("odometry", j + 1, 3)
            if len(odo):
                k = np.searchsorted(odo[:, 0], ticks + eps, side="right") - 1
                ok = k >= 0
                log.positions[:, j] = np.where(ok[:, None], odo[np.maximum(k, 0), 1:4], np.nan)
                age = ticks - odo[np.maximum(k, 0), 0]
                log.alive[:, j] = ok & (age <= alive_timeout)
            else:
                log.alive[:, j] = False
            det = self._array("detection", j + 1, 2)
            if len(det):
                k = np.searchsorted(det[:, 0], ticks - eps, side="right") - 1
                ok = (k >= 0) & (ticks - det[np.maximum(k, 0), 0] <= detection_timeout + eps)
                ok &= log.alive[:, j]
                uv = det[np.maximum(k, 0), 1:3] - np.asarray(principal_point)
                log.detected[:, j] = ok
                log.pixel_error[:, j] = np.where(ok[:, None], uv, np.nan)
            for kind, field, width in (("reference", "setpoint", 3),
                                       ("estimate", "target_estimate", 3)):
                a = self._array(kind, j + 1, width)
                if len(a):
                    k = np.searchsorted(a[:, 0], ticks + eps, side="right") - 1
                    ok = (k >= 0) & (np.abs(ticks - a[np.maximum(k, 0), 0]) <= eps)
                    getattr(log, field)[:, j] = np.where(ok[:, None],
                                                         a[np.maximum(k, 0), 1:1 + width], np.nan)
            av = self._array("avoided", j + 1, 1)
            if len(av):
                k = np.searchsorted(av[:, 0], ticks + eps, side="right") - 1
                log.avoided[:, j] = (k >= 0) & (np.abs(ticks - av[np.maximum(k, 0), 0]) <= eps)
        log.rejected = dict(rejected or {})
        log.sim_time, log.wall_time = sim_time, wall_time
        return log

    def shifted(self, offset: float) -> StreamRecorder:
        """A copy with every stamp moved by ``offset`` seconds (``stamp + offset``)."""
        out = StreamRecorder(self.size)
        self._split_frames()
        for key, rows in self.streams.items():
            out.streams[key] = [(r[0] + offset, *r[1:]) for r in rows]
        for key, blocks in self.blocks.items():
            for b in blocks:
                moved = b.copy()
                moved[:, 0] += offset
                out.blocks[key].append(moved)
        out.target = [(r[0] + offset, *r[1:]) for r in self.target]
        for k, rows in self.more_targets.items():
            out.more_targets[k] = [(r[0] + offset, *r[1:]) for r in rows]
        return out

    def save(self, path) -> None:
        """Write the streams to a ``.npz`` file (no pickles); see :meth:`load`."""
        arrays = {"size": np.array(self.size), "target": np.asarray(self.target,
                                                                    dtype=float).reshape(-1, 4)}
        for k, rows in self.more_targets.items():
            arrays[f"target{k}"] = np.asarray(rows, dtype=float).reshape(-1, 4)
        self._split_frames()
        for kind, uav in dict.fromkeys([*self.streams, *self.blocks]):
            a = self.rows(kind, uav, 0)
            if len(a):
                arrays[f"{kind}.{uav}"] = a
        with open(path, "wb") as fh:
            np.savez(fh, **arrays)

    @classmethod
    def load(cls, path) -> StreamRecorder:
        """Read streams written by :meth:`save`."""
        with np.load(path, allow_pickle=False) as data:
            out = cls(int(data["size"]))
            out.target = [tuple(r) for r in data["target"].tolist()]
            for name in data.files:
                if name.startswith("target") and name[6:].isdigit():
                    out.more_targets[int(name[6:])] = [tuple(r) for r in data[name].tolist()]
                elif "." in name:
                    kind, uav = name.rsplit(".", 1)
                    out.streams[(kind, int(uav))] = [tuple(r) for r in data[name].tolist()]
        return out


def _sampled(rows: list[tuple], ticks: np.ndarray, eps: float, empty: np.ndarray) -> np.ndarray:
    """A target stream (stamp, x, y, z) at the ticks: the newest sample at or before each."""
    tgt = np.asarray(rows, dtype=float).reshape(-1, 4)
    if not len(tgt):
        return empty
    tgt = tgt[np.argsort(tgt[:, 0], kind="stable")]
    k = np.searchsorted(tgt[:, 0], ticks + eps, side="right") - 1
    return np.where(k[:, None] >= 0, tgt[np.maximum(k, 0), 1:4], np.nan)
