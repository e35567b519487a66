"""A recorded CSV track (``t,x,y[,z]``, s and m ENU; ``#`` lines skipped) as the target's
path; ``z`` is a rise above ``target.height`` since the first sample. With a finite
``max_accel`` the target lags the record by its braking and starting.
"""

from __future__ import annotations

import math
import os

import numpy as np

from ...core.checks import finite
from ..vehicle.mpc_settings import CONSTRAINT_SETS
from .path_geometry import rounded_polyline
from .speed_profile import ProfiledPath, SpeedProfile
from .target_path import TargetPath

__all__ = ["MAX_TRACK_SPEED", "Track", "TrackError", "TrackPath", "read_track", "track_path"]

#: Fastest step between two samples, m/s (the fast constraint set's: no UAV follows more).
MAX_TRACK_SPEED = max(v for v, *_ in CONSTRAINT_SETS.values())
_COLUMNS = (("t", "x", "y"), ("t", "x", "y", "z"))


class TrackError(ValueError):
    """A track file that cannot be used: ``"<path> line <n>: <reason>"`` (one line)."""


class Track:
    """Samples: ``t`` (n,) s from 0; ``xy`` (n, 2) and ``z`` (n,) or None, metres."""

    def __init__(self, t: np.ndarray, xy: np.ndarray, z: np.ndarray | None) -> None:
        self.t, self.xy, self.z = t, xy, z


def _number(text: str, name: str, where: str) -> float:
    try:
        return finite(name, text)
    except ValueError:
        reason = "is not finite" if _is_number(text) else "is not a number"
        raise TrackError(f"{where}: {name} {reason} ({text.strip()!r})") from None


def _rows(path: str) -> list[tuple[int, list[str]]]:
    """(line number, fields) of every line that is not blank or a comment."""
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except FileNotFoundError:
        raise TrackError(f"{path}: file not found") from None
    except (OSError, UnicodeDecodeError) as err:
        raise TrackError(f"{path}: cannot read ({getattr(err, 'strerror', None) or err})") from None
    return [(n, [f.strip() for f in line.split(",")])
            for n, line in enumerate(text.splitlines(), start=1)
            if line.strip() and not line.lstrip().startswith("#")]


def read_track(path: str | os.PathLike[str]) -> Track:
    """Read and check a track file; TrackError names the file, line and reason."""
    name = os.fspath(path)
    rows = _rows(name)
    if not rows:
        raise TrackError(f"{name}: empty (a header t,x,y[,z] and two samples or more)")
    n, header = rows[0]
    cols = tuple(h.lower() for h in header)
    if cols not in _COLUMNS:
        what = "no header" if all(_is_number(h) for h in header) else f"header {','.join(header)!r}"
        raise TrackError(f"{name} line {n}: {what}, expected t,x,y or t,x,y,z")
    samples = []
    for n, fields in rows[1:]:
        where = f"{name} line {n}"
        if len(fields) != len(cols):
            raise TrackError(f"{where}: {len(fields)} values, the header has {len(cols)}")
        row = [_number(f, c, where) for f, c in zip(fields, cols, strict=True)]
        if samples:
            dt = row[0] - samples[-1][0]
            if dt < 0.0:
                raise TrackError(f"{where}: times go backwards (t = {row[0]:g} after "
                                 f"{samples[-1][0]:g})")
            if dt == 0.0:
                raise TrackError(f"{where}: t = {row[0]:g} repeats the previous time")
            speed = math.dist(row[1:3], samples[-1][1:3]) / dt
            if speed > MAX_TRACK_SPEED:
                raise TrackError(f"{where}: a jump at {speed:.3g} m/s from the previous "
                                 f"sample, faster than any vehicle here "
                                 f"({MAX_TRACK_SPEED:g} m/s, the fast constraint set)")
        samples.append(row)
    if len(samples) < 2:
        raise TrackError(f"{name}: {'one sample only' if samples else 'no samples'}, "
                         f"a track needs two or more")
    a = np.asarray(samples, dtype=float)
    return Track(a[:, 0] - a[0, 0], a[:, 1:3], a[:, 3] - a[0, 3] if a.shape[1] == 4 else None)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


class TrackPath(TargetPath):
    """The samples joined by straight lines at their own times (``max_accel: .inf``)."""

    def __init__(self, track: Track, name: str) -> None:
        self.track, self.name = track, name

    def position(self, t: float) -> tuple[float, float]:
        x, y = self.positions(np.array([t]))[0]
        return (float(x), float(y))

    def velocity(self, t: float) -> tuple[float, float]:
        vx, vy = self.velocities(np.array([t]))[0]
        return (float(vx), float(vy))

    def positions(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float).reshape(-1)
        ts, xy = self.track.t, self.track.xy
        return np.stack([np.interp(t, ts, xy[:, 0]), np.interp(t, ts, xy[:, 1])], axis=1)

    def velocities(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float).reshape(-1)
        ts = self.track.t
        slope = np.diff(self.track.xy, axis=0) / np.diff(ts)[:, None]
        j = np.searchsorted(ts, t, side="right") - 1
        inside = (j >= 0) & (j < len(ts) - 1)
        return np.where(inside[:, None], slope[np.clip(j, 0, len(slope) - 1)], 0.0)

    def lift(self, t: float) -> tuple[float, float]:
        z = self.track.z
        if z is None:
            return (0.0, 0.0)
        ts = self.track.t
        j = int(np.searchsorted(ts, t, side="right")) - 1
        vz = (z[j + 1] - z[j]) / (ts[j + 1] - ts[j]) if 0 <= j < len(ts) - 1 else 0.0
        return (float(np.interp(t, ts, z)), float(vz))

    def __repr__(self) -> str:
        return f"TrackPath({self.name!r}, {len(self.track.t)} samples)"


class ProfiledTrack(ProfiledPath):
    """A track run acceleration-limited; ``z`` follows the distance along the samples."""

    def __init__(self, profile: SpeedProfile, description: str, track: Track,
                 breaks: tuple[np.ndarray, np.ndarray], distance: np.ndarray) -> None:
        super().__init__(profile, description)
        self.track, self.breaks, self.distance = track, breaks, distance

    def lift(self, t: float) -> tuple[float, float]:
        z = self.track.z
        if z is None:
            return (0.0, 0.0)
        s, v = self.profile.at(t)
        d = float(np.interp(s, *self.breaks))
        j = min(int(np.searchsorted(self.distance, d, side="right")) - 1, len(z) - 2)
        step = self.distance[j + 1] - self.distance[j]
        slope = (z[j + 1] - z[j]) / step if step > 0.0 else 0.0
        return (float(np.interp(d, self.distance, z)), float(slope * v))


def track_path(file: str, max_accel: float) -> TargetPath:
    """The path of a track file (relative to the working folder unless absolute)."""
    track = read_track(file)
    if math.isinf(max_accel):
        return TrackPath(track, file)
    verts: list[tuple[float, float]] = [tuple(track.xy[0])]
    index, dwell, speeds = [0], {}, []
    for k in range(1, len(track.t)):
        dt = float(track.t[k] - track.t[k - 1])
        p = (float(track.xy[k, 0]), float(track.xy[k, 1]))
        if p == verts[-1]:  # still: a stop
            dwell[len(verts) - 1] = dwell.get(len(verts) - 1, 0.0) + dt
            continue
        speeds.append(math.dist(p, verts[-1]) / dt)
        verts.append(p)
        index.append(k)
    if len(verts) < 2:
        return TrackPath(track, file)  # it never moves
    radius = [min(speeds[max(j - 1, 0)], speeds[min(j, len(speeds) - 1)]) ** 2 / max_accel
              for j in range(len(verts))]
    poly = rounded_polyline(verts, speeds, radius, dwell)
    distance = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(verts, axis=0), axis=1))])
    sub = Track(track.t[index], track.xy[index], None if track.z is None else track.z[index])
    return ProfiledTrack(SpeedProfile(poly.spline, poly.speeds, max_accel, poly.stops),
                         f"track {file!r}", sub, poly.breaks, distance)
