"""Binary-mask steps of the detector: the local (Bernsen) threshold, flood fill, filling.

``local_dark`` marks the dark pixels of a searched region (step 1 of the method in
``whycon.py``); ``flood`` and ``fill_outline`` take the ring, the pattern it encloses
and the centre disc out of a re-thresholded candidate box (step 2). All on pixel grids
of the raw image: (x, y) = (column, row), masks of shape (h, w).
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["fill_outline", "flood", "local_dark"]


def local_dark(img: np.ndarray, window: int, min_contrast: float) -> np.ndarray:
    """Pixels darker than the middle of their neighbourhood's grey range (Bernsen); the
    range is taken on the image smoothed by a 3 x 3 box, so noise alone is flat, and on
    4 x 4 blocks (max / min pooled) for speed.

    Parameters
    ----------
    img : np.ndarray, shape (h, w), uint8
    window : int
        Side of the square neighbourhood, pixels (larger than a ring's width).
    min_contrast : float
        Neighbourhoods with a smaller max - min grey range count as flat (not dark).

    Returns
    -------
    np.ndarray, shape (h, w), uint8
        255 where dark, else 0.
    """
    sm = cv2.blur(img, (3, 3))  # the grey range of sensor noise alone stays small
    h, w = img.shape
    f = 4 if window >= 32 and min(h, w) >= 32 else 1
    # max / min over f x f blocks, then over window / f blocks, back to full size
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
    """The connected region of a binary mask that holds ``seed``.

    Parameters
    ----------
    mask : np.ndarray, shape (h, w), uint8
        Binary (0 / nonzero).
    seed : tuple of int
        (x, y) pixel.
    connectivity : int
        4 or 8.

    Returns
    -------
    np.ndarray, shape (h, w), bool
        The region (empty when the seed is 0 in ``mask``).
    """
    h, w = mask.shape
    out = np.zeros((h + 2, w + 2), np.uint8)
    if mask[seed[1], seed[0]]:
        src = np.ascontiguousarray(mask)
        cv2.floodFill(src, out, seed, 0, 0, 0,
                      connectivity | cv2.FLOODFILL_MASK_ONLY | (1 << 8))
    return out[1:-1, 1:-1].view(bool)


def fill_outline(region: np.ndarray) -> np.ndarray:
    """A region with everything it encloses (its outer contours filled).

    Parameters
    ----------
    region : np.ndarray, shape (h, w), bool

    Returns
    -------
    np.ndarray, shape (h, w), bool
    """
    contours, _ = cv2.findContours(region.view(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_NONE)
    out = np.zeros(region.shape, np.uint8)
    cv2.drawContours(out, contours, -1, 1, thickness=cv2.FILLED)
    return out.view(bool) | region
