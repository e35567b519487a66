"""What the viewer shows, as arrays over the control ticks, whatever the source.

:class:`ViewSetup` holds the fixed parts of a scene (UAV names, their cameras, the
terrain, the target's path, the formation's side), :class:`ViewTrack` the run: per tick
the target and per UAV position, attitude, liveness, detection, target estimate and
whether collision avoidance changed its setpoint. :class:`TrackBuilder` collects one row
per tick (the lockstep simulator's tick hook, the viewer node); :func:`track_from_runlog`
turns a finished run's log into a track. World frame ENU, metres; times seconds; pixels
raw-image (origin top-left).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..core.camera.intrinsics import CameraIntrinsics
from ..core.camera.model import CameraModel
from ..core.follower import default_camera
from ..core.geometry import quat_from_euler
from ..sim.analysis.metrics import RunLog
from ..sim.scenario.world import World
from ..sim.world.terrain import FlatTerrain, Terrain

#: A detection is shown this long after its stamp (the follower's detection timeout), s.
DETECTION_TIMEOUT = 0.1
#: A UAV is live while its newest odometry is at most this old, s (as the metrics).
ALIVE_TIMEOUT = 0.5


@dataclass(frozen=True)
class ViewSetup:
    """The fixed parts of a scene.

    Attributes
    ----------
    names : tuple of str
        ``uav<i>`` in ring order.
    cameras : tuple of CameraModel
        Each UAV's camera (mount and intrinsics).
    terrain : Terrain
        The ground height field.
    path : numpy.ndarray, shape (P, 3)
        The target's path over the run, metres (may be empty).
    side : float
        The ideal neighbour distance a, metres.
    duration : float
        Planned length of the run, seconds (0: open-ended, a live flight).
    title : str
        Shown as the recording's name.
    kills : dict of int to float
        Scenario kills: UAV index -> time, seconds.
    blackouts : tuple of (float, float)
        Scenario blackouts: (start, duration), seconds.
    render : bool
        The scenario renders camera images (vision in the loop).
    """

    names: tuple[str, ...]
    cameras: tuple[CameraModel, ...]
    terrain: Terrain = field(default_factory=FlatTerrain)
    path: np.ndarray = field(default_factory=lambda: np.empty((0, 3)))
    side: float = 6.0
    duration: float = 0.0
    title: str = "formation"
    kills: dict = field(default_factory=dict)
    blackouts: tuple = ()
    render: bool = False

    @property
    def size(self) -> int:
        """N."""
        return len(self.names)


def setup_from_world(world: World, title: str = "formation", path_step: float = 0.2
                     ) -> ViewSetup:
    """The scene of a built scenario; the target path sampled every ``path_step`` s."""
    w = world
    times = np.arange(0.0, w.duration + 1e-9, path_step)
    path = np.array([w.target_at(float(t)) for t in times]).reshape(-1, 3)
    cameras = tuple(default_camera(u.params, w.intrinsics) for u in w.uavs)
    return ViewSetup(names=tuple(u.name for u in w.uavs), cameras=cameras,
                     terrain=w.terrain, path=path, side=float(w.side),
                     duration=float(w.duration), title=title,
                     kills={int(u): float(t) for u, t in w.faults.kill},
                     blackouts=tuple((float(a), float(b)) for a, b in w.faults.blackout),
                     render=bool(w.camera.render))


def default_setup(size: int, intrinsics: CameraIntrinsics | None = None,
                  title: str = "formation") -> ViewSetup:
    """A scene known only by its size: the thesis camera mount, flat ground (a bag or a
    flight without its scenario)."""
    from ..core.params.follower_params import make_params

    cam = default_camera(make_params({}), intrinsics)
    return ViewSetup(names=tuple(f"uav{i}" for i in range(1, size + 1)),
                     cameras=(cam,) * size, title=title)


@dataclass
class ViewTrack:
    """A run at T ticks for N UAVs (NaN where unknown).

    Attributes
    ----------
    t : (T,) seconds; target : (T, 3) metres; positions : (T, N, 3) metres;
    quats : (T, N, 4) body -> world (x, y, z, w); alive : (T, N) bool;
    pixels : (T, N, 2) the detection in use, raw pixels; estimates : (T, N, 3) each
    follower's target estimate, metres; avoided : (T, N) bool.
    attitude_known : bool
        False when ``quats`` were approximated (a log without attitudes: level, heading
        to the target).
    """

    t: np.ndarray
    target: np.ndarray
    positions: np.ndarray
    quats: np.ndarray
    alive: np.ndarray
    pixels: np.ndarray
    estimates: np.ndarray
    avoided: np.ndarray
    attitude_known: bool = True

    @property
    def ticks(self) -> int:
        """T."""
        return int(self.t.shape[0])

    @property
    def size(self) -> int:
        """N."""
        return int(self.positions.shape[1])

    def rows(self, k0: int, k1: int | None = None) -> ViewTrack:
        """Ticks ``k0 .. k1 - 1`` as a track of their own."""
        s = slice(k0, k1)
        return ViewTrack(self.t[s], self.target[s], self.positions[s], self.quats[s],
                         self.alive[s], self.pixels[s], self.estimates[s], self.avoided[s],
                         self.attitude_known)

    @property
    def detected(self) -> np.ndarray:
        """(T, N) bool: a live UAV with a detection in use."""
        return self.alive & np.isfinite(self.pixels[..., 0])


class TrackBuilder:
    """Collects a :class:`ViewTrack` one tick at a time.

    Parameters
    ----------
    size : int
        N.
    """

    def __init__(self, size: int) -> None:
        self.size = size
        self._rows: list[tuple] = []

    def __len__(self) -> int:
        return len(self._rows)

    def add(self, t: float, target, positions, quats, alive, pixels, estimates, avoided
            ) -> None:
        """One tick: ``target`` (3,) and per UAV values as in :class:`ViewTrack` (nested
        sequences or arrays of (N, 3), (N, 4), (N,), (N, 2), (N, 3), (N,)); converted
        when the track is read (one conversion per chunk costs less than one per tick)."""
        self._rows.append((t, target, positions, quats, alive, pixels, estimates, avoided))

    def track(self, k0: int = 0) -> ViewTrack:
        """The ticks from ``k0`` on."""
        rows = self._rows[k0:]
        n, T = self.size, len(rows)
        cols = list(zip(*rows, strict=True)) if rows else [()] * 8
        shapes = ((T,), (T, 3), (T, n, 3), (T, n, 4), (T, n), (T, n, 2), (T, n, 3), (T, n))
        out = [np.asarray(c, dtype=bool if k in (4, 7) else float).reshape(shape)
               for k, (c, shape) in enumerate(zip(cols, shapes, strict=True))]
        return ViewTrack(*out)


def heading_quats(positions: np.ndarray, aim: np.ndarray) -> np.ndarray:
    """Level attitudes heading from each position to ``aim`` (T, 3) or (T, N, 3).

    Where a log has no attitude: a follower turns towards the target (the yaw rules of
    (20)-(22) and their extensions keep it near), so the camera is drawn looking there.
    Returns (T, N, 4) quaternions (x, y, z, w); identity where the bearing is undefined.
    """
    aim = np.asarray(aim, dtype=float)
    if aim.ndim == 2:
        aim = np.broadcast_to(aim[:, None, :], positions.shape)
    d = aim[..., :2] - positions[..., :2]
    yaw = np.arctan2(d[..., 1], d[..., 0])
    out = np.zeros(positions.shape[:2] + (4,))
    out[..., 3] = 1.0
    for idx in zip(*np.nonzero(np.isfinite(yaw)), strict=True):
        out[idx] = quat_from_euler(0.0, 0.0, float(yaw[idx]))
    return out


def track_from_runlog(log: RunLog, principal_point: tuple[float, float]) -> ViewTrack:
    """A finished run's log as a track (attitudes approximated, see :func:`heading_quats`).

    ``principal_point``: (c_x, c_y) of the camera, pixels (the log keeps the detections
    centred on it).
    """
    aim = np.where(np.isfinite(log.target_estimate), log.target_estimate,
                   log.target[:, None, :])
    pixels = log.pixel_error + np.asarray(principal_point, dtype=float)
    pixels[~log.detected] = np.nan
    return ViewTrack(log.t.copy(), log.target.copy(), log.positions.copy(),
                     heading_quats(log.positions, aim), log.alive.copy(), pixels,
                     log.target_estimate.copy(), log.avoided.copy(), attitude_known=False)


def finite_or_nan(values, width: int) -> np.ndarray:
    """``values`` as a float array of ``width``, or NaNs when it is None."""
    if values is None:
        return np.full(width, math.nan)
    return np.asarray(values, dtype=float).reshape(width)
