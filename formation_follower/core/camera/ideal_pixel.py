"""The original law's zero error at the formation centre (``pixelTarget``, an extension of
(1) and (3)-(6)). Heading frame ``h``; raw-image pixels (u, v), origin top-left."""

from __future__ import annotations

from .model import CameraModel

Vec2 = tuple[float, float]

_LEVEL = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))  # R_wb of a level UAV, yaw 0


def ideal_pixel(camera: CameraModel, h: float, radius: float, distort: bool) -> Vec2 | None:
    """The pixel (u, v) at which a level UAV ``h`` metres above the target plane sees a point
    ``radius`` metres straight ahead (raw with ``distort``); None outside the image."""
    return camera.project_point((radius, 0.0, -h), (0.0, 0.0, 0.0), _LEVEL, distort=distort)
