"""What the viewer shows, whatever the source: the fixed scene (:class:`ViewSetup`) and
the run as arrays over the control ticks (:class:`ViewTrack`). World frame ENU, metres;
seconds; raw-image pixels (origin top-left).
"""

from __future__ import annotations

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
    """The fixed parts of a scene: ``names`` (``uav<i>``, ring order), each UAV's camera
    (mount and intrinsics), the terrain, the target's ``path`` (P, 3) m, the side a (m),
    the planned ``duration`` (s; 0: a live flight), scenario ``kills`` (index -> s) and
    ``blackouts`` ((start, duration) s), ``render`` (camera images rendered)."""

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
    """A run at T ticks for N UAVs (NaN where unknown): ``t`` (T,) s, ``target`` (T, 3)
    m, ``positions`` (T, N, 3) m, ``quats`` (T, N, 4) body -> world (x, y, z, w),
    ``alive``, the detection in use ``pixels`` (T, N, 2), each follower's target
    ``estimates`` (T, N, 3) m, ``avoided``; ``attitude_known`` False where the quats were
    approximated (:func:`heading_quats`)."""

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
    """Collects a :class:`ViewTrack` of ``size`` UAVs one tick at a time."""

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
    """Level attitudes (T, N, 4) heading from each position to ``aim`` (T, 3) or
    (T, N, 3); identity where undefined. For a log without attitudes: the yaw rules of
    (20)-(22) keep a follower turned about towards the target."""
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
    """A finished run's log as a track, attitudes approximated; ``principal_point``
    (c_x, c_y) px un-centres the log's detections."""
    aim = np.where(np.isfinite(log.target_estimate), log.target_estimate,
                   log.target[:, None, :])
    pixels = log.pixel_error + np.asarray(principal_point, dtype=float)
    pixels[~log.detected] = np.nan
    return ViewTrack(log.t.copy(), log.target.copy(), log.positions.copy(),
                     heading_quats(log.positions, aim), log.alive.copy(), pixels,
                     log.target_estimate.copy(), log.avoided.copy(), attitude_known=False)

