"""Tunables of the WhyCon-style detector (``WhyconConfig``, used by ``whycon.py``).

Sizes in pixels of the raw image, grey levels of the mono8 image (0-255), shape
tolerances as fractions; the defaults were measured on rendered frames (docs/vision.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["WhyconConfig"]


@dataclass(frozen=True)
class WhyconConfig:
    """Tunables of the detector (all have defaults measured on rendered frames).

    Parameters
    ----------
    min_diameter_px : float
        Smallest outer major axis accepted, pixels.
    min_minor_px : float
        Smallest outer minor axis accepted, pixels.
    min_contrast : float
        Smallest paper-minus-ink grey level difference (and the smallest local grey
        range in which the first threshold marks anything dark).
    ellipse_tolerance : float
        Largest ``|area / (pi a b) - 1|`` of the whole pattern (a rounded square gives
        about -0.02, rendered patterns >= 20 px within 0.002).
    centre_ellipse_tolerance : float
        The same for the centre disc (pixelised more coarsely: within 0.021).
    shape_tolerance : float
        Largest fraction of the filled area found outside a band of ``band_px`` around
        its moment ellipse (either side).
    band_px : float
        Half width of that band, pixels.
    ratio_tolerance : float
        Largest relative deviation of area(disc) / area(filled) from ``(D_i / D_o)**2``
        (0.4 accepts diameter ratios of about 0.32-0.49 for WhyCon's 0.41).
    concentricity : float
        Largest distance of the disc's centroid from the pattern's, in outer semi-major axes.
    roundness_tolerance : float
        Largest difference of minor/major between the disc and the whole pattern.
    max_candidates : int
        Dark regions verified per searched region, largest first.
    window_scale : float
        Search window half size in outer semi-major axes of the last detection.
    window_margin_px : int
        Added to the search window on every side, pixels.
    local_window_px : int
        Side of the neighbourhood of the first (Bernsen) threshold, pixels; larger
        than the widest ring expected (a 200 px pattern has a 59 px ring).
    full_frame_period : int
        Search the full frame every this many calls even when a window finds patterns,
        so that a pattern entering the view is found while others are tracked
        (0 = only when the windows find nothing).
    id_samples_per_bit : int
        Necklace samples per sector on each of the three sampling circles.
    id_min_margin : float
        Smallest gap between the grey levels of the black and the white sectors, in
        paper-minus-ink contrasts, for the ID to count as read.
    """

    min_diameter_px: float = 10.0
    min_minor_px: float = 6.0
    min_contrast: float = 30.0
    ellipse_tolerance: float = 0.01
    centre_ellipse_tolerance: float = 0.03
    shape_tolerance: float = 0.04
    band_px: float = 1.0
    ratio_tolerance: float = 0.4
    concentricity: float = 0.15
    roundness_tolerance: float = 0.15
    max_candidates: int = 64
    window_scale: float = 2.0
    window_margin_px: int = 16
    full_frame_period: int = 10
    local_window_px: int = 81
    id_samples_per_bit: int = 12
    id_min_margin: float = 0.2

    def __post_init__(self) -> None:
        for name in ("min_diameter_px", "min_minor_px", "ellipse_tolerance",
                     "centre_ellipse_tolerance", "shape_tolerance",
                     "band_px", "ratio_tolerance", "concentricity", "roundness_tolerance",
                     "window_scale"):
            v = getattr(self, name)
            if not np.isfinite(v) or v <= 0.0:
                raise ValueError(f"WhyconConfig.{name} {v} must be > 0")
        if self.max_candidates < 1 or self.id_samples_per_bit < 4 or self.local_window_px < 3:
            raise ValueError("WhyconConfig: max_candidates >= 1, id_samples_per_bit >= 4, "
                             "local_window_px >= 3 required")
        if self.full_frame_period < 0 or self.window_margin_px < 0:
            raise ValueError("WhyconConfig.full_frame_period, window_margin_px must be >= 0")

