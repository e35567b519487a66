"""The flight altitude that puts the target at the principal point of every UAV of an even
ring (not in the thesis: the follower commands the horizontal plane only)."""

from __future__ import annotations

from ..checks import positive
from ..laws.formation import circumradius
from .model import CameraModel

__all__ = ["ring_altitude", "ring_height"]


def ring_height(camera: CameraModel, radius: float) -> float:
    """The height (metres above the target plane, UAV level) at which the optical axis meets
    the plane ``radius`` metres ahead; ValueError when it cannot meet it there."""
    r = positive("ring radius", radius)
    # ideal_point(h)[0] is affine in h: two heights give it
    h0, h1 = 1.0, 2.0
    x0, x1 = camera.ideal_point(h0)[0], camera.ideal_point(h1)[0]
    h = h0 + (r - x0) * (h1 - h0) / (x1 - x0)
    if not h > 0.0:
        raise ValueError(f"ring radius {radius}: the optical axis meets the target plane "
                         f"only farther ahead (at {x0 - h0 * (x1 - x0):.3f} m and beyond)")
    return h


def ring_altitude(camera: CameraModel, n: int, side: float, target_height: float) -> float:
    """``target_height + ring_height`` at the circumradius of ``n`` UAVs ``side`` apart:
    the altitude above the ground, metres."""
    return target_height + ring_height(camera, circumradius(n, side))
