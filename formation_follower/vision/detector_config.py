"""Tunables of the WhyCon-style detector (``WhyconConfig``).

Sizes in raw-image pixels, grey levels of mono8 (0-255), shape tolerances as fractions;
the defaults were measured on rendered frames (docs/vision.md, Detector step 3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["WhyconConfig"]


@dataclass(frozen=True)
class WhyconConfig:
    """Tunables of the detector.

    ``min_diameter_px`` / ``min_minor_px``: smallest outer axes; ``min_contrast``: smallest
    paper-minus-ink (and local grey range of the first threshold); ``ellipse_tolerance`` /
    ``centre_ellipse_tolerance``: largest ``|area / (pi a b) - 1|`` of the pattern / disc;
    ``shape_tolerance``: largest area fraction outside a ``band_px`` band around the moment
    ellipse; ``ratio_tolerance``: relative deviation of area(disc) / area(pattern) from
    ``(D_i / D_o)**2``; ``concentricity`` in outer semi-major axes; ``window_scale`` and
    ``window_margin_px`` size the search windows; ``local_window_px`` (> the widest ring)
    is the Bernsen neighbourhood; ``full_frame_period`` 0 = full frame only when the windows
    find nothing; ``id_min_margin`` in paper-minus-ink contrasts.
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

