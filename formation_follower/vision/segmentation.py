"""Binary-mask steps of the detector: the local (Bernsen) threshold, flood fill, filling.

Pixel grids of the raw image: (x, y) = (column, row), masks of shape (h, w).
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["fill_outline", "flood", "local_dark"]


def local_dark(img: np.ndarray, window: int, min_contrast: float) -> np.ndarray:
    """Dark pixels of ``img`` (h, w) as 255: below the middle of their neighbourhood's range.

    Bernsen's rule over ``window`` pixels; the range is taken on the 3 x 3 box-smoothed image
    (so noise alone is flat), pooled over 4 x 4 blocks; a range under ``min_contrast`` is flat.
    """
    sm = cv2.blur(img, (3, 3))
    h, w = img.shape
    f = 4 if window >= 32 and min(h, w) >= 32 else 1
    k = max(1, int(round(window / f)) | 1)
    kx = cv2.getStructuringElement(cv2.MORPH_RECT, (k, 1))
    ky = cv2.getStructuringElement(cv2.MORPH_RECT, (1, k))
    box = np.ones((f, f), np.uint8)
    o = f // 2
    pad = cv2.copyMakeBorder(sm, 0, -h % f, 0, -w % f, cv2.BORDER_REPLICATE)
    hi = cv2.dilate(cv2.dilate(cv2.dilate(pad, box)[o::f, o::f], kx), ky)
    lo = cv2.erode(cv2.erode(cv2.erode(pad, box)[o::f, o::f], kx), ky)
    if f > 1:
        hi = cv2.resize(hi, (hi.shape[1] * f, hi.shape[0] * f),
                        interpolation=cv2.INTER_NEAREST)[:h, :w]
        lo = cv2.resize(lo, (lo.shape[1] * f, lo.shape[0] * f),
                        interpolation=cv2.INTER_NEAREST)[:h, :w]
    # img < (hi + lo) / 2  <=>  img - lo < hi - img (saturating uint8 differences)
    dark = cv2.compare(cv2.subtract(img, lo), cv2.subtract(hi, img), cv2.CMP_LT)
    _, ranged = cv2.threshold(cv2.subtract(hi, lo), float(min_contrast) - 0.5, 255,
                              cv2.THRESH_BINARY)
    return cv2.bitwise_and(dark, ranged)


def flood(mask: np.ndarray, seed: tuple[int, int], connectivity: int) -> np.ndarray:
    """The region (h, w) bool of ``mask`` holding the (x, y) ``seed``; empty when the seed is 0."""
    h, w = mask.shape
    out = np.zeros((h + 2, w + 2), np.uint8)
    if mask[seed[1], seed[0]]:
        src = np.ascontiguousarray(mask)
        cv2.floodFill(src, out, seed, 0, 0, 0,
                      connectivity | cv2.FLOODFILL_MASK_ONLY | (1 << 8))
    return out[1:-1, 1:-1].view(bool)


def fill_outline(region: np.ndarray) -> np.ndarray:
    """A bool region with everything it encloses (its outer contours filled)."""
    contours, _ = cv2.findContours(region.view(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_NONE)
    out = np.zeros(region.shape, np.uint8)
    cv2.drawContours(out, contours, -1, 1, thickness=cv2.FILLED)
    return out.view(bool) | region
