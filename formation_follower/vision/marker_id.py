"""Reading the ID necklace of a detected pattern (docs/vision.md, Detector step 7)."""

from __future__ import annotations

from collections.abc import Collection

import cv2
import numpy as np

from .pattern import WhyconPattern, canonical_rotation
from .render import project_points

__all__ = ["decode_necklace"]


def decode_necklace(
    img: np.ndarray,
    K: np.ndarray,
    D: np.ndarray | None,
    C: np.ndarray,
    nrm: np.ndarray,
    contrast: float,
    pattern: WhyconPattern,
    samples_per_bit: int,
    min_margin: float,
    valid: Collection[int],
) -> int | None:
    """The canonical ID of a pattern's necklace, None when no valid one is read.

    Three circles of the sector annulus are projected with the pose (``C``, ``nrm`` in the
    optical frame, m) and sampled; the phase whose sectors differ most is taken and the
    sector means are split at their largest gap, which must reach ``min_margin * contrast``
    (paper minus ink, grey levels).
    """
    bits = pattern.id_bits
    S = samples_per_bit
    lo, hi = pattern.id_band
    ro = pattern.outer_radius
    e1 = np.cross(nrm, [0.0, 1.0, 0.0] if abs(nrm[1]) < 0.9 else [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(nrm, e1)  # e1 x e2 = n: counter-clockwise seen from the front
    phi = 2.0 * np.pi * (np.arange(bits * S) + 0.5) / (bits * S)
    radii = ro * (lo + (hi - lo) * np.array([0.35, 0.5, 0.65]))
    circ = np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2  # (N, 3)
    P = C[None, None, :] + radii[:, None, None] * circ[None, :, :]
    uv = project_points(K, D, P.reshape(-1, 3)).astype(np.float32)
    vals = cv2.remap(img, uv[:, 0].reshape(1, -1), uv[:, 1].reshape(1, -1),
                     cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    grey = vals.reshape(3, -1).astype(float).mean(axis=0)  # (bits * S,)
    g = max(1, S // 6)
    j = (np.arange(S)[:, None, None] + S * np.arange(bits)[None, :, None]
         + np.arange(g, S - g)[None, None, :]) % (bits * S)
    seg = grey[j].mean(axis=2)
    best = seg[int(np.argmax(seg.var(axis=1)))]
    order = np.sort(best)
    gaps = np.diff(order)
    kgap = int(np.argmax(gaps))
    if gaps[kgap] < min_margin * contrast:
        return None
    black = best < 0.5 * (order[kgap] + order[kgap + 1])
    code = int(np.sum(black.astype(np.int64) << np.arange(bits)))
    ident = canonical_rotation(code, bits)
    return ident if ident in valid else None
