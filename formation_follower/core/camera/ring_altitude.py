"""The flight altitude that puts the target at the image centre of every UAV of the ring.

Not in the thesis (docs/design.md section 7). The follower commands the horizontal
plane only (its setpoint's z is 0); the tracker holds the altitude it is given above
the ground (MRS; ``formation.altitude`` of a scenario). With the camera tilted down by
the mount (36), a UAV on the ring of N UAVs of side a sees the target (the ring's
centre, R = a / (2 sin(pi / N)) away) at the depression atan(h / R), h its height
above the target. The image covers only the depressions cpitch -/+ the vertical
half-angle (14.3 to 65.9 degrees for the thesis camera, cpitch 0.7 rad): at the
thesis's 4 m above the target a ring of 12 UAVs (R = 11.6 m) sees the target 19 degrees
below the horizon, at the image's top edge, and one of 24 (a = 4 m, R = 15.3 m)
outside it; a ring of 3 (R = 3.5 m) sees it 49 degrees down, low in the image.

``ring_height`` is the height above the target plane at which the optical axis of a
level UAV meets that plane at the distance R ahead: the target then sits at the
principal point when the ring is even, with the whole vertical half-angle of margin
both ways. It is the inverse of ``CameraModel.ideal_point`` (which is affine in the
height), so the mount's offsets (36) are counted: for the thesis mount
h = -cz + (R - cx) tan(cpitch).
"""

from __future__ import annotations

from ..checks import positive
from ..laws.formation import circumradius
from .model import CameraModel

__all__ = ["ring_altitude", "ring_height"]


def ring_height(camera: CameraModel, radius: float) -> float:
    """Height above the target plane that centres a target ``radius`` ahead in the image.

    Parameters
    ----------
    camera : CameraModel
        The UAV's camera (the mount (36) tilted down).
    radius : float
        Horizontal distance from the UAV to the target, metres (> 0; the ring's
        circumradius).

    Returns
    -------
    float
        h, metres above the target plane, with the UAV level.

    Raises
    ------
    ValueError
        If the optical axis does not meet the plane ahead at ``radius`` (a camera not
        tilted down, or ``radius`` nearer than the camera's own offset).
    """
    r = positive("ring radius", radius)
    # ideal_point(h)[0] = x0 + (h - h0) / tan(depression): affine in h; two heights give it
    h0, h1 = 1.0, 2.0
    x0, x1 = camera.ideal_point(h0)[0], camera.ideal_point(h1)[0]
    h = h0 + (r - x0) * (h1 - h0) / (x1 - x0)
    if not h > 0.0:
        raise ValueError(f"ring radius {radius}: the optical axis meets the target plane "
                         f"only farther ahead (at {x0 - h0 * (x1 - x0):.3f} m and beyond)")
    return h


def ring_altitude(camera: CameraModel, n: int, side: float, target_height: float) -> float:
    """Altitude above the ground for a ring of ``n`` UAVs of side ``side`` (``ring_height``).

    Parameters
    ----------
    camera : CameraModel
        The UAVs' camera.
    n : int
        Formation size N, >= 2.
    side : float
        a, metres between ring neighbours.
    target_height : float
        The target's height above the ground, metres (``supposedInitialHeight``).

    Returns
    -------
    float
        target_height + ring_height(camera, circumradius(n, side)), metres.
    """
    return target_height + ring_height(camera, circumradius(n, side))
