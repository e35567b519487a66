"""The detector's result record: one detected WhyCon-style pattern.

``Detection`` is what ``WhyconDetector.detect`` returns and what the role rules
(``roles.py``) and the detector pipeline (``loop.py``) consume. Pixels (u right, v down)
of the raw (distorted) image; 3-D in the optical frame (z forward, x right, y down),
metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Detection"]


@dataclass(frozen=True)
class Detection:
    """One detected pattern.

    Attributes
    ----------
    u, v : float
        Pixel of the pattern's centre in the raw (distorted) image.
    position : np.ndarray, shape (3,)
        Centre in the optical frame, metres.
    normal : np.ndarray, shape (3,)
        Unit normal of the pattern plane in the optical frame, towards the camera.
    id : int or None
        Decoded ID (None: no ID pattern or not readable).
    area_px : int
        Pixels of the whole pattern (ring and what it encloses) in the raw image.
    major_px, minor_px : float
        Full axes of the pattern's moment ellipse in the raw image, pixels.
    roundness : float
        minor_px / major_px.
    bbox : tuple of int
        (x0, y0, x1, y1) of the pattern in the raw image, end exclusive.
    """

    u: float
    v: float
    position: np.ndarray
    normal: np.ndarray
    id: int | None
    area_px: int
    major_px: float
    minor_px: float
    roundness: float
    bbox: tuple[int, int, int, int]
