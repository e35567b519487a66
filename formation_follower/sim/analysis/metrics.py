"""Run logs and their metrics (docs/running.md), shared by every mode: 25 Hz ticks, ENU
metres, seconds. Every metric looks at live UAVs only; undefined values are None.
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

#: The smallest distance two UAVs should keep, metres (collisionRadius).
COLLISION_RADIUS = 2.0

#: The keys of ``metrics.json``, in order.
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
    """What a run records at each control tick (T ticks, N UAVs; m, s, ENU).

    ``positions``, ``target_estimate``, ``setpoint`` (T, N, 3), the setpoint in
    ``uav<i>/relative``; ``pixel_error`` (T, N, 2) centred px; ``target`` (T, 3); NaN where
    none. ``alive``, ``detected``, ``avoided`` (T, N). ``groups`` (N,) with several
    formations: then ``targets`` (K, T, 3) and ``sides`` their a.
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
        """A log to fill in: ``t = k dt`` s, every UAV alive, nothing detected, the rest NaN."""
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
    """The :data:`METRIC_KEYS` of a run log (docs/running.md), JSON-safe.

    ``window`` (t0, t1) s selects ticks (``rejected`` and the times stay the whole run's);
    ``radius`` m of ``radius_entries``; ``constraints`` give ``v_lim`` (None: no v_lim).
    Ring neighbours are consecutive live UAVs (the survivors' ring closes, the ideal stays
    a); a tick without live UAVs is not visible; with no tick selected ratios are None.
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
