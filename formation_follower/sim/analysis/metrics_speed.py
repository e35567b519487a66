"""How fast the target went and how fast a vehicle could follow its path (m, s, ENU).

Speed and radius from the circle through ticks ``k - m, k, k + m`` (exact on a circle and
a line). ``rho_min`` counts only fast ticks: a turn in place or a crawl round a track's
kinks is no turn a follower flies fast.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["HALF_WINDOW", "MOVING_SPEED", "speed_metrics", "speed_limit"]

#: Half the window of the speed and curvature estimates, seconds.
HALF_WINDOW = 0.2
#: Slowest speed (m/s) at which a turn counts for ``rho_min`` (and half the top speed).
MOVING_SPEED = 0.5
#: Turn (radians) over a window below which three points are collinear (rounding).
_STRAIGHT = 1e-9


def speed_limit(v_max: float, a_max: float, rho_min: float | None) -> float:
    """``min(v_max, sqrt(a_max rho_min))``, m/s, m/s^2, m; ``v_max`` when straight (None)."""
    if rho_min is None or not math.isfinite(rho_min):
        return float(v_max)
    return min(float(v_max), math.sqrt(a_max * rho_min))


def _circumradius(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, ...]:
    """Radius of the circle through rows a, b, c (inf if collinear) and the arc a-b-c, m."""
    u, w = b - a, c - b
    ab, bc = np.linalg.norm(u, axis=1), np.linalg.norm(w, axis=1)
    ca = np.linalg.norm(c - a, axis=1)
    cross = np.abs(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0])  # twice the triangle's area
    turn = np.arctan2(cross, (u * w).sum(axis=1))  # at b; the arc spans twice that
    with np.errstate(divide="ignore", invalid="ignore"):
        radius = np.where(turn > _STRAIGHT, ab * bc * ca / (2.0 * cross), np.inf)
        arc = np.where(np.isfinite(radius), 2.0 * radius * turn, ab + bc)
    return radius, arc


def speed_metrics(t: np.ndarray, target: np.ndarray) -> dict[str, float | None]:
    """``target_speed_max``, ``target_speed_mean`` m/s and ``rho_min`` m (None: straight)
    from times ``t`` (T,) s and the target (T, 3) m; non-finite rows are left out."""
    ok = np.isfinite(target).all(axis=1) & np.isfinite(t)
    ts, xy = np.asarray(t, dtype=float)[ok], np.asarray(target, dtype=float)[ok, :2]
    out: dict[str, float | None] = dict.fromkeys(
        ("target_speed_max", "target_speed_mean", "rho_min"))
    if ts.size >= 2 and ts[-1] > ts[0]:
        travelled = float(np.linalg.norm(np.diff(xy, axis=0), axis=1).sum())
        out["target_speed_mean"] = travelled / float(ts[-1] - ts[0])
    dt = float(np.median(np.diff(ts))) if ts.size >= 2 else 0.0
    m = max(1, int(round(HALF_WINDOW / dt))) if dt > 0.0 else 1
    if ts.size < 2 * m + 1:
        return out
    a, b, c = xy[:-2 * m], xy[m:-m], xy[2 * m:]
    radius, arc = _circumradius(a, b, c)
    span = ts[2 * m:] - ts[:-2 * m]
    speed = np.where(span > 0.0, arc / np.where(span > 0.0, span, 1.0), 0.0)
    out["target_speed_max"] = float(speed.max())
    moving = speed >= max(MOVING_SPEED, 0.5 * float(speed.max()))
    if moving.any() and np.isfinite(radius[moving]).any():
        out["rho_min"] = float(radius[moving].min())
    return out
