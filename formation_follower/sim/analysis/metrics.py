"""Run logs and the metrics of docs/design.md section 5, shared by every simulation mode.

Every mode (lockstep, ros, multiprocess) fills one :class:`RunLog` sampled at the
25 Hz control ticks and calls :func:`compute_metrics`;
:func:`~formation_follower.sim.analysis.metrics_io.write_metrics` writes ``metrics.json``.
Positions are in the world frame (ENU, metres), times in seconds.

A UAV is *live* at a tick while ``alive`` is true (a killed UAV, ``faults.kill``,
stops publishing). Every metric looks at live UAVs only. Undefined values (no
detection at all, fewer than two live UAVs, ...) are ``None`` in the output.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .bearings import bearing_gap_max
from .metrics_io import json_safe
from .metrics_pairs import avoided_ticks, radius_entries, ring_side_errors, separation
from .metrics_speed import speed_limit, speed_metrics

if TYPE_CHECKING:
    from ..vehicle.mpc_settings import Constraints

__all__ = [
    "CONTROL_RATE",
    "METRIC_KEYS",
    "RunLog",
    "compute_metrics",
]

#: Control tick rate of the followers, Hz.
CONTROL_RATE = 25.0

#: The smallest distance two UAVs should keep, metres (issue 16; collisionRadius).
COLLISION_RADIUS = 2.0

#: The keys of ``metrics.json`` (docs/design.md section 5), in order.
METRIC_KEYS = (
    "target_visible_any",
    "target_visible_all",
    "lost_time_max",
    "pixel_error_rms",
    "centroid_error_rms",
    "centroid_error_max",
    "formation_error_rms",
    "min_separation",
    "radius_entries",
    "bearing_gap_max",
    "avoided_ticks",
    "target_estimate_error_rms",
    "setpoint_jerk_rms",
    "target_speed_max",
    "target_speed_mean",
    "rho_min",
    "v_lim",
    "v_lim_fraction",
    "rejected",
    "sim_time",
    "wall_time",
    "realtime_factor",
)

_ARRAYS = (
    "t",
    "positions",
    "alive",
    "detected",
    "pixel_error",
    "target",
    "target_estimate",
    "setpoint",
)


@dataclass
class RunLog:
    """What a run records at each control tick (T ticks, N UAVs).

    Attributes
    ----------
    t : numpy.ndarray, shape (T,)
        Simulated time of each tick, seconds.
    positions : numpy.ndarray, shape (T, N, 3)
        True UAV positions, metres, world frame.
    alive : numpy.ndarray of bool, shape (T, N)
        True while the UAV is live (not killed).
    detected : numpy.ndarray of bool, shape (T, N)
        True where the UAV's follower had a target detection at that tick.
    pixel_error : numpy.ndarray, shape (T, N, 2)
        Centred pixel error ``(u - cx, v - cy)`` of the detection, pixels; NaN where
        not detected.
    target : numpy.ndarray, shape (T, 3)
        True target position, metres, world frame.
    target_estimate : numpy.ndarray, shape (T, N, 3)
        The follower's reprojected target position, metres, world frame; NaN where
        it has none (the original law).
    setpoint : numpy.ndarray, shape (T, N, 3)
        The relative setpoint sent (frame ``uav<i>/relative``), metres; NaN where
        none was sent.
    side : float
        Ideal neighbour distance a, metres.
    size : int
        Formation size N.
    rejected : dict of str to int
        Input messages dropped as invalid, by kind.
    sim_time : float
        Simulated duration of the run, seconds.
    wall_time : float
        Wall-clock duration of the run, seconds.
    dt : float
        Tick period, seconds (1/25).
    avoided : numpy.ndarray of bool, shape (T, N), optional
        True where collision avoidance changed the UAV's setpoint (default: nowhere).
    groups : numpy.ndarray of int, shape (N,), optional
        Several formations: each UAV's (``sim.analysis.metrics_airspace``); then
        ``targets`` (K, T, 3) holds each formation's target (``target`` the first's) and
        ``sides`` their a. None: one formation.
    """

    t: np.ndarray
    positions: np.ndarray
    alive: np.ndarray
    detected: np.ndarray
    pixel_error: np.ndarray
    target: np.ndarray
    target_estimate: np.ndarray
    setpoint: np.ndarray
    side: float
    size: int
    rejected: dict[str, int] = field(default_factory=dict)
    sim_time: float = 0.0
    wall_time: float = 0.0
    dt: float = 1.0 / CONTROL_RATE
    avoided: np.ndarray | None = None
    groups: np.ndarray | None = None
    targets: np.ndarray | None = None
    sides: list[float] | None = None

    def __post_init__(self) -> None:
        self.t = np.asarray(self.t, dtype=float)
        self.positions = np.asarray(self.positions, dtype=float)
        self.alive = np.asarray(self.alive, dtype=bool)
        self.detected = np.asarray(self.detected, dtype=bool)
        self.pixel_error = np.asarray(self.pixel_error, dtype=float)
        self.target = np.asarray(self.target, dtype=float)
        self.target_estimate = np.asarray(self.target_estimate, dtype=float)
        self.setpoint = np.asarray(self.setpoint, dtype=float)
        self.size = int(self.size)
        T, N = self.t.shape[0], self.size
        self.avoided = (np.zeros((T, N), dtype=bool) if self.avoided is None
                        else np.asarray(self.avoided, dtype=bool))
        shapes = {
            "t": (T,),
            "positions": (T, N, 3),
            "alive": (T, N),
            "detected": (T, N),
            "pixel_error": (T, N, 2),
            "target": (T, 3),
            "target_estimate": (T, N, 3),
            "setpoint": (T, N, 3),
            "avoided": (T, N),
        }
        for name, shape in shapes.items():
            got = getattr(self, name).shape
            if got != shape:
                raise ValueError(f"RunLog.{name} shape = {got}: must be {shape} (T={T}, N={N})")
        if not self.dt > 0.0:
            raise ValueError(f"RunLog.dt = {self.dt!r}: must be > 0")

    @property
    def ticks(self) -> int:
        """Number of ticks T."""
        return int(self.t.shape[0])

    @classmethod
    def empty(cls, T: int, N: int, side: float = 6.0, dt: float = 1.0 / CONTROL_RATE) -> RunLog:
        """A log to fill in: ``t = k dt``, every UAV alive, nothing detected, the rest NaN.

        Parameters
        ----------
        T : int
            Number of ticks.
        N : int
            Number of UAVs.
        side : float, optional
            Ideal neighbour distance a, metres.
        dt : float, optional
            Tick period, seconds.
        """
        nan = np.nan
        return cls(
            t=np.arange(T, dtype=float) * dt,
            positions=np.full((T, N, 3), nan),
            alive=np.ones((T, N), dtype=bool),
            detected=np.zeros((T, N), dtype=bool),
            pixel_error=np.full((T, N, 2), nan),
            target=np.full((T, 3), nan),
            target_estimate=np.full((T, N, 3), nan),
            setpoint=np.full((T, N, 3), nan),
            side=float(side),
            size=int(N),
            dt=float(dt),
        )

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the log to a compressed ``.npz`` file (no pickles); returns the path."""
        p = Path(path)
        if p.parent and not p.parent.exists():
            p.parent.mkdir(parents=True, exist_ok=True)
        meta = {
            "side": float(self.side),
            "size": int(self.size),
            "rejected": {str(k): int(v) for k, v in self.rejected.items()},
            "sim_time": float(self.sim_time),
            "wall_time": float(self.wall_time),
            "dt": float(self.dt),
        }
        more = {} if self.groups is None else {"groups": self.groups, "targets": self.targets}
        if self.sides is not None:
            meta["sides"] = [float(a) for a in self.sides]
        with open(p, "wb") as fh:
            np.savez_compressed(fh, meta=np.array(json.dumps(meta)), avoided=self.avoided,
                                **{k: getattr(self, k) for k in _ARRAYS}, **more)
        return p

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> RunLog:
        """Read a log written by :meth:`save`."""
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            arrays = {k: data[k] for k in _ARRAYS}
            avoided = data["avoided"] if "avoided" in data.files else None  # older logs
            more = {k: data[k] for k in ("groups", "targets") if k in data.files}
        return cls(**arrays, side=meta["side"], size=meta["size"], rejected=meta["rejected"],
                   sim_time=meta["sim_time"], wall_time=meta["wall_time"], dt=meta["dt"],
                   avoided=avoided, sides=meta.get("sides"), **more)


def _rms(values: np.ndarray) -> float | None:
    v = np.asarray(values, dtype=float).reshape(-1)
    if v.size == 0:
        return None
    return float(math.sqrt(float(np.mean(v * v))))


def _longest_run(mask: np.ndarray) -> int:
    """Length of the longest run of True in a 1-D boolean array."""
    best = run = 0
    for m in mask.tolist():
        run = run + 1 if m else 0
        best = max(best, run)
    return best


def compute_metrics(log: RunLog, window: tuple[float, float] | None = None,
                    radius: float = COLLISION_RADIUS,
                    constraints: Constraints | None = None) -> dict[str, Any]:
    """The metrics of docs/design.md section 5 from a run log.

    Parameters
    ----------
    log : RunLog
        The run, sampled at the control ticks.
    window : (t0, t1), optional
        Only the ticks with ``t0 <= t <= t1`` (seconds) count (for instance
        ``formation_error_rms`` over the last 20 s). ``sim_time``, ``wall_time``,
        ``realtime_factor`` and ``rejected`` stay those of the whole run.
    radius : float, optional
        The collision radius of ``radius_entries``, metres.
    constraints : Constraints, optional
        The tracker's constraint set (``v_h``, ``a_h``) of ``v_lim``; None: ``v_lim``
        and ``v_lim_fraction`` are None.

    Returns
    -------
    dict
        Exactly the keys of :data:`METRIC_KEYS`, JSON-safe (floats, ints, None):

        - ``target_visible_any``: fraction of ticks where at least one live UAV
          detects the target; ``target_visible_all``: where every live UAV does (a
          tick without live UAVs counts as not visible for both).
        - ``lost_time_max``: longest run of consecutive ticks without a live UAV
          detecting, times ``log.dt``, seconds.
        - ``pixel_error_rms``: RMS of the norm of the centred pixel error over every
          detection of a live UAV, pixels.
        - ``centroid_error_rms``, ``centroid_error_max``: horizontal distance between
          the centroid of the live UAVs and the target, metres.
        - ``formation_error_rms``: RMS over ticks and neighbour pairs of
          ``| |p_i - p_j| - a |`` (3-D distance), metres. Neighbours are consecutive
          live UAVs in ring order (the survivors' ring closes when UAVs are lost; the
          ideal stays the side a); two live UAVs make one pair; 0.0 when no tick has
          two live UAVs (N = 1).
        - ``min_separation``: smallest 3-D distance between two live UAVs (every pair,
          not only neighbours), metres (None with fewer than two).
        - ``radius_entries``: times a pair of live UAVs came closer than ``radius``.
        - ``bearing_gap_max``: mean over the last 20 s (of the selection) of the largest
          angle between consecutive bearings of the live UAVs seen from the target,
          degrees (an even ring of N has 360 / N; ``sim.analysis.bearings``).
        - ``avoided_ticks``: fraction of ticks at which collision avoidance changed a
          live UAV's setpoint.
        - ``target_estimate_error_rms``: RMS of the 3-D distance between a live UAV's
          target estimate and the true target, metres (None without estimates).
        - ``setpoint_jerk_rms``: RMS of the norm of ``s[k+1] - 2 s[k] + s[k-1]`` of
          each UAV's setpoint where it exists (finite, live) on three consecutive
          ticks, metres.
        - ``target_speed_max``, ``target_speed_mean``: the target's horizontal speed,
          m/s; ``rho_min``: the tightest radius of curvature of its path where it
          moves fast, metres (None: straight); ``v_lim`` = min(v_h, sqrt(a_h rho_min)) of
          ``constraints``, m/s; ``v_lim_fraction`` = top speed / ``v_lim``
          (``sim.analysis.metrics_speed``).
        - ``rejected``, ``sim_time``, ``wall_time`` (seconds) and
          ``realtime_factor`` = sim_time / wall_time (None when wall_time <= 0).

        Ratios and RMS values are None when no tick is selected.
    """
    sel = np.ones(log.ticks, dtype=bool)
    if window is not None:
        t0, t1 = float(window[0]), float(window[1])
        sel = (log.t >= t0) & (log.t <= t1)
    alive = log.alive[sel]
    pos = log.positions[sel]
    target = log.target[sel]
    T = int(alive.shape[0])
    out: dict[str, Any] = {}
    out.update(_visibility(log, sel, alive))
    out.update(_centroid_errors(pos, alive, target))
    # Ring neighbours among the live UAVs; every pair's separation (sim.metrics_pairs).
    form_err = ring_side_errors(pos, alive, log.side)
    if T == 0:
        out["formation_error_rms"] = None
    elif form_err:
        out["formation_error_rms"] = _rms(np.concatenate(form_err))
    else:
        out["formation_error_rms"] = 0.0
    out["min_separation"] = separation(pos, alive)
    out["radius_entries"] = radius_entries(pos, alive, radius)
    out["bearing_gap_max"] = (bearing_gap_max(log.t[sel], pos, alive, target) if T else None)
    out["avoided_ticks"] = avoided_ticks(log.avoided[sel], alive)
    out["target_estimate_error_rms"] = _estimate_error(log.target_estimate[sel], alive, target)
    out["setpoint_jerk_rms"] = _setpoint_jerk(log.setpoint[sel], alive)
    out.update(speed_metrics(log.t[sel], target))
    out["v_lim"] = out["v_lim_fraction"] = None
    if constraints is not None:
        out["v_lim"] = speed_limit(constraints.v_h, constraints.a_h, out["rho_min"])
        if out["target_speed_max"] is not None:
            out["v_lim_fraction"] = out["target_speed_max"] / out["v_lim"]
    out["rejected"] = {str(k): int(v) for k, v in log.rejected.items()}
    out["sim_time"] = float(log.sim_time)
    out["wall_time"] = float(log.wall_time)
    out["realtime_factor"] = (
        float(log.sim_time) / float(log.wall_time) if log.wall_time > 0.0 else None
    )
    return json_safe({k: out[k] for k in METRIC_KEYS})


def _visibility(log: RunLog, sel: np.ndarray, alive: np.ndarray) -> dict[str, Any]:
    """target_visible_any / _all, lost_time_max and pixel_error_rms of the selected ticks."""
    detected = log.detected[sel] & alive
    T = int(alive.shape[0])
    n_live = alive.sum(axis=1)
    any_det = detected.any(axis=1)
    all_det = (detected == alive).all(axis=1) & (n_live > 0)
    pix = log.pixel_error[sel][detected]
    pix = pix[np.isfinite(pix).all(axis=1)]
    return {"target_visible_any": float(any_det.mean()) if T else None,
            "target_visible_all": float(all_det.mean()) if T else None,
            "lost_time_max": float(_longest_run(~any_det) * log.dt) if T else None,
            "pixel_error_rms": _rms(np.linalg.norm(pix, axis=1)) if pix.size else None}


def _centroid_errors(pos: np.ndarray, alive: np.ndarray, target: np.ndarray
                     ) -> dict[str, float | None]:
    """The horizontal distance of the live UAVs' centroid from the target: RMS and max."""
    has_live = alive.sum(axis=1) > 0
    if not has_live.any():
        return {"centroid_error_rms": None, "centroid_error_max": None}
    w = alive[has_live][..., None].astype(float)
    xy = np.where(w > 0, pos[has_live][..., :2], 0.0)
    centroid = (xy * w).sum(axis=1) / w.sum(axis=1)
    err = np.linalg.norm(centroid - target[has_live][:, :2], axis=1)
    return {"centroid_error_rms": _rms(err), "centroid_error_max": float(np.max(err))}


def _estimate_error(est: np.ndarray, alive: np.ndarray, target: np.ndarray) -> float | None:
    """RMS distance of the live UAVs' target estimates from the target."""
    ok = alive & np.isfinite(est).all(axis=2)
    if not ok.any():
        return None
    e = np.linalg.norm(est - target[:, None, :], axis=2)[ok]
    return _rms(e[np.isfinite(e)])


def _setpoint_jerk(sp: np.ndarray, alive: np.ndarray) -> float | None:
    """RMS of the setpoints' second difference over three consecutive existing ticks."""
    if sp.shape[0] < 3:
        return None
    exists = alive & np.isfinite(sp).all(axis=2)
    triple = exists[:-2] & exists[1:-1] & exists[2:]
    second = sp[2:] - 2.0 * sp[1:-1] + sp[:-2]
    return _rms(np.linalg.norm(second, axis=2)[triple])
