"""One UAV's camera image as the viewer draws it (RGB uint8, scaled down): a blank frame
of the camera's size or the rendered frame, the true target's projection (green ring),
the detection in use (red cross), the principal point. Raw-image pixels before scaling.
"""

from __future__ import annotations

import functools

import numpy as np

from ..core.camera.model import CameraModel
from ..core.geometry import quat_to_rows

BACKGROUND = (46, 52, 58)
TARGET_RGB = (60, 220, 90)
DETECTION_RGB = (240, 60, 50)


def projected_target(camera: CameraModel, pos, quat, target) -> tuple[float, float] | None:
    """The raw-image pixel of the true target from this pose, or None when outside."""
    if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(target))):
        return None
    return camera.project_point(tuple(float(c) for c in target),
                                tuple(float(c) for c in pos), quat_to_rows(*quat))


def camera_view(camera: CameraModel, pixel, truth, scale: float = 0.25,
                background: np.ndarray | None = None, label: str = "") -> np.ndarray:
    """The drawn image (round(H scale), round(W scale), 3): the detection ``pixel`` and the
    true projection ``truth`` [raw px, None: none] on ``background`` (a mono8 frame) or blank."""
    import cv2

    ins = camera.intrinsics
    w, h = max(1, round(ins.width * scale)), max(1, round(ins.height * scale))
    if background is not None:
        img = cv2.cvtColor(cv2.resize(background, (w, h), interpolation=cv2.INTER_AREA),
                           cv2.COLOR_GRAY2RGB)
    else:
        img = blank(w, h, BACKGROUND).copy()
    c = (round(ins.cx * scale), round(ins.cy * scale))
    cv2.drawMarker(img, c, (150, 150, 150), cv2.MARKER_CROSS, 10, 1)
    r = max(3, round(12 * scale * 4) // 4)
    if truth is not None:
        cv2.circle(img, (round(truth[0] * scale), round(truth[1] * scale)), r, TARGET_RGB, 2)
    seen = pixel is not None and np.all(np.isfinite(pixel))
    if seen:
        cv2.drawMarker(img, (round(pixel[0] * scale), round(pixel[1] * scale)), DETECTION_RGB,
                       cv2.MARKER_TILTED_CROSS, 2 * r + 4, 2)
    text = label + ("" if seen else "  no detection")
    if text:
        cv2.putText(img, text, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (230, 230, 230), 1,
                    cv2.LINE_AA)
    return img


@functools.cache
def blank(w: int, h: int, colour: tuple[int, int, int]) -> np.ndarray:
    """A (h, w, 3) image of one colour, made once (copy it: cheaper than filling per frame)."""
    img = np.empty((h, w, 3), np.uint8)
    img[:] = colour
    img.flags.writeable = False
    return img


class RenderedViews:
    """The rendered frames of ``camera.render`` scenarios, drawn again for the viewer with
    generators of their own: watching does not change the run."""

    def __init__(self, cameras, seed: int = 0) -> None:
        from ..vision.pipeline import RenderConfig, RenderedCamera

        cfg = RenderConfig()
        self.cams = [RenderedCamera(c, cfg, np.random.default_rng(seed + 7919 * (j + 1)))
                     for j, c in enumerate(cameras)]

    def frame(self, j: int, pos, quat, target, others) -> np.ndarray:
        """The mono8 frame of UAV ``j`` (0-based) from this pose."""
        return self.cams[j].frame(pos, quat, target, others)
