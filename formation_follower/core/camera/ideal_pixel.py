"""The original law's zero error at the formation centre: an extension of (1) and (3)-(6).

The original law (thesis 2.1) centres the target in the image: its error is the pixel
offset from the principal point (2.1.3), so every UAV settles where the optical axis
meets the target plane, about 5 m from the target with the thesis camera (36) at
h = 4 m. A ring of N UAVs of side a has the circumradius a / (2 sin(pi / N)) (11.6 m
for N = 12, a = 6 m): the two pull against each other and for large N the ring
collapses onto the target (docs/results.md section 2).

With ``pixelTarget: formation_centre`` the original law's error is measured from the
pixel at which a level UAV would see the target when it sits at the circumradius
straight ahead (the same ideal relative position as the exact and mixing laws use,
docs/design.md section 6). ``optical_axis`` keeps the printed principal point.

Frames: the heading frame ``h`` (x forward, y left, z up; origin at the UAV body
origin); pixels (u, v) of the raw image, origin top-left. No numpy, no rclpy.
"""

from __future__ import annotations

from .model import CameraModel

Vec2 = tuple[float, float]

_LEVEL = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))  # R_wb of a level UAV, yaw 0


def ideal_pixel(camera: CameraModel, h: float, radius: float, distort: bool) -> Vec2 | None:
    """Pixel of the target at ``radius`` straight ahead, seen by a level UAV.

    Parameters
    ----------
    camera : CameraModel
        The UAV's camera (intrinsics and mount (36)).
    h : float
        Height of the UAV above the target plane, metres (> 0).
    radius : float
        Horizontal distance of the ideal target position ahead of the UAV, metres (the
        formation's circumradius).
    distort : bool
        True: the raw (distorted) pixel, as the detector reports it; False: undistorted
        (``undistortTarget``).

    Returns
    -------
    (float, float) or None
        (u, v), pixels; None when that point is outside the image (then the printed
        principal point stays the zero error).
    """
    # the point (radius, 0, -h) in the heading frame, through (38)-(39)
    return camera.project_point((radius, 0.0, -h), (0.0, 0.0, 0.0), _LEVEL, distort=distort)
