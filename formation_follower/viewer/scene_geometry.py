"""The drawn geometry of a scene, computed from a :class:`~.track.ViewTrack`: camera
frusta and their footprints on the ground, the formation ring and the bearing gaps,
the ground mesh, and the per-tick series (separation, gap, visibility, speed).

No Rerun here: plain arrays, shared by the Rerun scene and the video. World frame ENU,
metres; angles degrees where named so.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.camera.model import CameraModel
from ..core.geometry import quat_to_matrix
from ..core.laws.formation import circumradius
from ..sim.analysis.bearings import bearing_gaps, bearings
from ..sim.world.terrain import Terrain
from .track import ViewSetup, ViewTrack

#: A corner ray that does not meet the ground within this many metres ends there.
MAX_RAY = 25.0
#: Secant steps of a ray onto a curved terrain (exact after one on a plane).
RAY_STEPS = 3


def corner_rays(camera: CameraModel) -> np.ndarray:
    """Rays (4, 3) through the image corners, optical frame, depth 1 (pinhole K; the
    lens distortion widens the real corners a little)."""
    ins = camera.intrinsics
    corners = np.array([[0.0, 0.0, 1.0], [ins.width, 0.0, 1.0],
                        [ins.width, ins.height, 1.0], [0.0, ins.height, 1.0]])
    return corners @ np.linalg.inv(ins.K).T


def ground_hits(origin: np.ndarray, rays: np.ndarray, terrain: Terrain,
                max_range: float = MAX_RAY) -> np.ndarray:
    """Where rays from ``origin`` (M, 3) along ``rays`` (M, 3) meet the ground (M, 3).

    The root of f(s) = o_z + s d_z - h(o_xy + s d_xy) by secant steps (exact after one
    on a plane). A ray that climbs, or meets the ground farther than ``max_range``
    metres, ends at ``max_range``.
    """
    d = rays / np.linalg.norm(rays, axis=1, keepdims=True)
    s = np.full(len(d), max_range)
    down = d[:, 2] < -1e-6
    if down.any():
        o, dd = origin[down], d[down]

        def f(sk: np.ndarray) -> np.ndarray:
            return o[:, 2] + sk * dd[:, 2] - terrain.heights(o[:, :2] + sk[:, None] * dd[:, :2])

        s0 = np.zeros(len(o))
        f0 = f(s0)
        s1 = f0 / -dd[:, 2]  # the hit on a level ground at the height below the origin
        for _ in range(RAY_STEPS):
            f1 = f(s1)
            slope = np.where(np.abs(f1 - f0) > 1e-12, (s1 - s0) / (f1 - f0 + 1e-300), 0.0)
            s0, f0, s1 = s1, f1, s1 - f1 * slope
        s[down] = np.clip(s1, 0.0, max_range)
    return origin + s[:, None] * d


def camera_frusta(track: ViewTrack, setup: ViewSetup, max_range: float = MAX_RAY
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Optical centres (T, N, 3) and footprint corners (T, N, 4, 3) on the ground of
    every camera, each at most ``max_range`` m away (NaN where the UAV is not live or
    its pose unknown)."""
    T, N = track.ticks, track.size
    centres = np.full((T, N, 3), np.nan)
    feet = np.full((T, N, 4, 3), np.nan)
    for j in range(N):
        cam = setup.cameras[j]
        rays_cv = corner_rays(cam)
        ok = track.alive[:, j] & np.all(np.isfinite(track.positions[:, j]), axis=1)
        ks = np.flatnonzero(ok)
        if not len(ks):
            continue
        origins, rays = np.empty((len(ks), 3)), np.empty((len(ks), 4, 3))
        for m, k in enumerate(ks):
            R_wb = quat_to_matrix(*track.quats[k, j])
            p_c, R_w_cv = cam.camera_pose(track.positions[k, j], R_wb)
            origins[m], rays[m] = p_c, rays_cv @ R_w_cv.T
        hits = ground_hits(np.repeat(origins, 4, axis=0), rays.reshape(-1, 3), setup.terrain,
                           max_range)
        centres[ks, j] = origins
        feet[ks, j] = hits.reshape(-1, 4, 3)
    return centres, feet


def frustum_strips(centre: np.ndarray, feet: np.ndarray) -> np.ndarray:
    """One line strip (10, 3) drawing a frustum: the footprint and its four edges."""
    c, (a, b, d, e) = centre, feet
    return np.array([a, b, d, e, a, c, b, d, c, e])


def ring_circle(centre: np.ndarray, radius: float, points: int = 48) -> np.ndarray:
    """A horizontal circle (points + 1, 3) about ``centre``, closed."""
    ang = np.linspace(0.0, 2.0 * math.pi, points + 1)
    return np.column_stack([centre[0] + radius * np.cos(ang), centre[1] + radius * np.sin(ang),
                            np.full(points + 1, centre[2])])


def ring_radius(setup: ViewSetup) -> float:
    """The ideal ring's radius R_N = a / (2 sin(pi / N)), metres (a single UAV: a)."""
    return circumradius(setup.size, setup.side) if setup.size >= 2 else setup.side


def gap_arc(centre: np.ndarray, start_deg: float, width_deg: float, radius: float,
            points: int = 16) -> np.ndarray:
    """The arc (points + 2, 3) of a bearing gap, from the centre and back to it."""
    ang = np.radians(start_deg + np.linspace(0.0, width_deg, points))
    arc = np.column_stack([centre[0] + radius * np.cos(ang), centre[1] + radius * np.sin(ang),
                           np.full(points, centre[2])])
    return np.vstack([centre, arc, centre])


def largest_gap(positions: np.ndarray, alive: np.ndarray, target: np.ndarray
                ) -> tuple[float, float] | None:
    """(start bearing, width) of the largest gap between live UAVs seen from the target,
    degrees, counter-clockwise from east; None with fewer than two live UAVs."""
    b = np.sort(bearings(positions[None], target[None])[0][alive])
    if b.size < 2:
        return None
    widths = np.diff(np.append(b, b[0] + 360.0))
    k = int(np.argmax(widths))
    return float(b[k]), float(widths[k])


def closest_pair(positions: np.ndarray, live: np.ndarray) -> np.ndarray:
    """The distance of the closest live pair at each tick (T,), metres; NaN with fewer
    than two live UAVs (``metrics_pairs.separation`` is its minimum over the ticks)."""
    i, j = np.triu_indices(positions.shape[1], 1)
    d = np.linalg.norm(positions[:, i] - positions[:, j], axis=2)
    d[~(live[:, i] & live[:, j])] = np.inf
    out = d.min(axis=1, initial=np.inf)
    out[~np.isfinite(out)] = np.nan
    return out


def tick_series(track: ViewTrack) -> dict[str, np.ndarray]:
    """Per-tick series (T,): ``separation`` (closest live pair, m), ``gap`` (largest
    bearing gap, degrees), ``gap_even`` (360 / N_live), ``visible`` (cameras with the
    target), ``visible_fraction`` (of the live UAVs), ``speed_target`` and
    ``speed_uav_max`` (m/s, backward differences; NaN at the first tick)."""
    T = track.ticks
    live = track.alive & np.all(np.isfinite(track.positions), axis=2)
    n_live = live.sum(axis=1)
    sep = closest_pair(track.positions, live)
    with np.errstate(invalid="ignore", divide="ignore"):
        gap = np.where(n_live >= 2, bearing_gaps(track.positions, live, track.target), np.nan)
        even = np.where(n_live >= 2, 360.0 / n_live, np.nan)
        visible = track.detected.sum(axis=1).astype(float)
        fraction = np.where(n_live > 0, visible / n_live, np.nan)
        dt = np.diff(track.t)[:, None]
        v_t = np.full(T, np.nan)
        v_u = np.full(T, np.nan)
        if T > 1:
            v_t[1:] = np.linalg.norm(np.diff(track.target, axis=0), axis=1) / dt[:, 0]
            v = np.linalg.norm(np.diff(track.positions, axis=0), axis=2) / dt
            v[~(live[1:] & live[:-1])] = np.nan
            v_u[1:] = np.where(np.isfinite(v).any(axis=1), np.nanmax(
                np.where(np.isfinite(v), v, -np.inf), axis=1), np.nan)
    return {"separation": sep, "gap": gap, "gap_even": even, "visible": visible,
            "visible_fraction": fraction, "speed_target": v_t, "speed_uav_max": v_u}


def ground_mesh(setup: ViewSetup, extent: tuple[float, float, float, float],
                cells: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """A grid over ``extent`` (x0, x1, y0, y1) on the terrain: vertices (V, 3), triangles
    (F, 3) as vertex indices."""
    x0, x1, y0, y1 = extent
    gx, gy = np.meshgrid(np.linspace(x0, x1, cells + 1), np.linspace(y0, y1, cells + 1))
    xy = np.column_stack([gx.ravel(), gy.ravel()])
    verts = np.column_stack([xy, setup.terrain.heights(xy)])
    i, j = np.meshgrid(np.arange(cells), np.arange(cells))
    a = (j * (cells + 1) + i).ravel()
    tri = np.vstack([np.column_stack([a, a + 1, a + cells + 2]),
                     np.column_stack([a, a + cells + 2, a + cells + 1])])
    return verts, tri


def scene_extent(setup: ViewSetup, track: ViewTrack | None = None, margin: float = MAX_RAY
                 ) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1): the target's path and the UAVs seen so far, with ``margin`` m."""
    pts = [setup.path[:, :2]] if len(setup.path) else []
    if track is not None and track.ticks:
        pts.append(track.positions[..., :2].reshape(-1, 2))
        pts.append(track.target[:, :2])
    xy = np.vstack(pts) if pts else np.zeros((1, 2))
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    if not len(xy):
        xy = np.zeros((1, 2))
    lo, hi = xy.min(axis=0) - margin, xy.max(axis=0) + margin
    return float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])
