"""A WhyCon-style detector of circular patterns: candidate search, tests, search windows.

After Krajnik et al.'s WhyCon (the thesis' WhyCon detector); the steps and the modules that
hold them are in docs/vision.md. Pixels (u right, v down) of the raw image; 3-D in the
optical frame, metres.
"""

from __future__ import annotations

import cv2
import numpy as np

from .conic_pose import circle_image_centre, circle_poses
from .detection import Detection
from .detector_config import WhyconConfig
from .ellipse import (
    conic_from_moments,
    ellipse_axes,
    ellipse_coords,
    off_ellipse,
    pixel_moments,
    weighted_moments,
)
from .marker_id import decode_necklace
from .pattern import WhyconPattern, valid_ids
from .render import check_camera, project_points, undistortion_grid
from .roles import RoleAreas, assign_by_id, assign_roles, pixel_rays_level
from .segmentation import fill_outline, flood, local_dark

__all__ = [
    "Detection",
    "RoleAreas",
    "WhyconConfig",
    "WhyconDetector",
    "assign_by_id",
    "assign_roles",
    "circle_image_centre",
    "circle_poses",
    "conic_from_moments",
    "pixel_rays_level",
]



class _RejectError(Exception):
    """A candidate failed a check; the message is the reason."""

class WhyconDetector:
    """Detects WhyCon-style patterns in mono8 images of one camera.

    ``K`` in pixels, ``D`` plumb_bob; diameters in metres (``inner_diameter`` None: WhyCon's
    50/122); ``id_bits`` 0: plain patterns; ``id_band`` as in ``WhyconPattern``.
    """

    def __init__(
        self,
        K: np.ndarray,
        D: np.ndarray | None,
        width: int,
        height: int,
        outer_diameter: float = 0.4,
        inner_diameter: float | None = None,
        id_bits: int = 0,
        *,
        id_band: tuple[float, float] = (0.6, 0.8),
        config: WhyconConfig | None = None,
    ) -> None:
        self.K, self.D = check_camera(K, D, width, height)
        self.width, self.height = int(width), int(height)
        geo = WhyconPattern(outer_diameter, inner_diameter, id_bits,
                            valid_ids(id_bits)[0] if id_bits else None, id_band)
        self.pattern = geo
        self.config = config if config is not None else WhyconConfig()
        self.grid = undistortion_grid(self.K, self.D, self.width, self.height)
        self._valid = frozenset(valid_ids(id_bits)) if id_bits else frozenset()
        self._windows: list[tuple[int, int, int, int]] = []
        self._calls = 0
        #: set to a list to collect (reason, candidate box) of rejected candidates
        self.rejections: list[tuple[str, tuple[int, ...]]] | None = None
        #: how the last call searched: "full", "window" or "fallback" (window, then full)
        self.last_search = "full"

    @classmethod
    def from_pattern(cls, K, D, width, height, pattern: WhyconPattern,
                     config: WhyconConfig | None = None) -> WhyconDetector:
        """A detector for the geometry of ``pattern`` (its ``id`` is ignored)."""
        return cls(K, D, width, height, pattern.outer_diameter, pattern.inner_diameter,
                   pattern.id_bits, id_band=pattern.id_band, config=config)

    def reset(self) -> None:
        """Forget the search windows: the next call searches the full frame."""
        self._windows = []
        self._calls = 0

    def detect(self, image: np.ndarray) -> list[Detection]:
        """The patterns in one raw (H, W) uint8 frame, largest first.

        The windows around them are searched first on the next call (docs/vision.md, step 8).
        """
        img = np.asarray(image)
        if img.dtype != np.uint8 or img.shape != (self.height, self.width):
            raise ValueError(
                f"image must be uint8 ({self.height}, {self.width}), "
                f"got {img.dtype} {img.shape}")
        self._calls += 1
        cfg = self.config
        dets: list[Detection] = []
        periodic = cfg.full_frame_period and self._calls % cfg.full_frame_period == 0
        self.last_search = "full"
        if self._windows and not periodic:
            self.last_search = "window"
            for win in self._windows:
                dets.extend(self._detect_region(img, win))
            dets = _dedupe(dets)
        if not dets:
            if self.last_search == "window":
                self.last_search = "fallback"
            dets = self._detect_region(img, (0, 0, self.width, self.height))
        self._windows = [self._window(d) for d in dets]
        return dets

    def _window(self, d: Detection) -> tuple[int, int, int, int]:
        cfg = self.config
        x0, y0, x1, y1 = d.bbox
        cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        half = cfg.window_scale * 0.5 * max(x1 - x0, y1 - y0) + cfg.window_margin_px
        return (max(0, int(cx - half)), max(0, int(cy - half)),
                min(self.width, int(np.ceil(cx + half))),
                min(self.height, int(np.ceil(cy + half))))

    def _detect_region(self, img: np.ndarray, win: tuple[int, int, int, int]) -> list[Detection]:
        """Candidates (dark regions with a hole) of one searched region, verified."""
        cfg = self.config
        x0, y0, x1, y1 = win
        sub = img[y0:y1, x0:x1]
        if min(sub.shape) < 4:
            return []
        dark = local_dark(sub, cfg.local_window_px, cfg.min_contrast)
        contours, hier = cv2.findContours(dark, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_SIMPLE)
        if hier is None:
            return []
        hier = hier[0]
        cands = []
        for i in np.flatnonzero((hier[:, 3] < 0) & (hier[:, 2] >= 0)):
            bx, by, bw, bh = cv2.boundingRect(contours[i])
            if max(bw, bh) < cfg.min_diameter_px or min(bw, bh) < cfg.min_minor_px:
                continue
            if bx == 0 or by == 0 or bx + bw == sub.shape[1] or by + bh == sub.shape[0]:
                continue  # cut by the searched region's border
            # an ellipse fills >= 0.43 of its box up to a 0.3 axis ratio; the largest
            # hole (the centre) is about area_ratio of the outline (contour polygons)
            outline = cv2.contourArea(contours[i])
            if outline < 0.35 * bw * bh:
                continue
            hole, j = 0.0, int(hier[i, 2])
            while j >= 0:
                hole = max(hole, cv2.contourArea(contours[j]))
                j = int(hier[j, 0])
            if not 0.25 * self.pattern.area_ratio * outline <= hole <= 0.6 * outline:
                continue
            seed = contours[i][0, 0]
            cands.append((bw * bh, (bx, by, bw, bh), (int(seed[0]), int(seed[1]))))
        cands.sort(key=lambda c: -c[0])
        out = []
        for _, rect, seed in cands[: cfg.max_candidates]:
            d = self._verify(img, dark, rect, seed, (x0, y0))
            if d is not None:
                out.append(d)
        return _dedupe(out)

    def _verify(self, img: np.ndarray, dark_region: np.ndarray, rect: tuple[int, ...],
                seed: tuple[int, int], origin: tuple[int, int]) -> Detection | None:
        """Verify one dark region (``rect``, ``seed`` in the searched region at ``origin``)."""
        ox, oy = origin
        bx, by, bw, bh = rect
        st = (bx + ox, by + oy, bw, bh)
        try:
            roi, rx0, ry0, ring0 = self._candidate_box(img, dark_region, rect, seed, origin)
            B, Wp = self._grey_levels(roi, ring0)
            ring, filled, (A, mu, a, b), s_out = self._outer_ellipse(roi, ring0,
                                                                     0.5 * (B + Wp))
            disc = self._bright_centre(ring, A, mu, a, b)
            self._no_stray_brightness(filled & ~ring & ~disc, s_out, A)
        except _RejectError as why:
            return self._reject(str(why), st)
        return self._measure(img, roi, rx0, ry0, filled, disc, (A, a, b), Wp - B, st)

    def _candidate_box(self, img: np.ndarray, dark_region: np.ndarray, rect: tuple[int, ...],
                       seed: tuple[int, int], origin: tuple[int, int]
                       ) -> tuple[np.ndarray, int, int, np.ndarray]:
        """The candidate's padded box: (roi, its x, y in the image, its dark component)."""
        ox, oy = origin
        bx, by, bw, bh = rect
        m = max(3, int(0.15 * max(bw, bh)) + 2)
        lx0, ly0 = max(0, bx - m), max(0, by - m)
        lx1 = min(dark_region.shape[1], bx + bw + m)
        ly1 = min(dark_region.shape[0], by + bh + m)
        rx0, ry0 = lx0 + ox, ly0 + oy  # the box in the image
        roi = img[ry0:ry0 + (ly1 - ly0), rx0:rx0 + (lx1 - lx0)]
        ring0 = flood(dark_region[ly0:ly1, lx0:lx1], (seed[0] - lx0, seed[1] - ly0), 8)
        return roi, rx0, ry0, ring0

    def _grey_levels(self, roi: np.ndarray, ring0: np.ndarray) -> tuple[float, float]:
        """Ink and paper grey levels, off the blurred edges (ring core; paper 2-3 px out)."""
        r8 = ring0.view(np.uint8)
        core = cv2.erode(r8, np.ones((3, 3), np.uint8)).view(bool)
        B = float(np.median(roi[core] if np.count_nonzero(core) >= 8 else roi[ring0]))
        near = cv2.dilate(r8, np.ones((7, 7), np.uint8)).view(bool)
        near &= ~cv2.dilate(r8, np.ones((3, 3), np.uint8)).view(bool) & ~fill_outline(ring0)
        if np.count_nonzero(near) < 8:
            raise _RejectError("no paper around the ring")
        Wp = float(np.median(roi[near]))
        if Wp - B < self.config.min_contrast:
            raise _RejectError("contrast too low")
        return B, Wp

    def _outer_ellipse(self, roi: np.ndarray, ring0: np.ndarray, T: float):
        """Re-threshold at ``T``: (ring, filled, (A, mu, a, b), ellipse radius), shape-checked."""
        cfg = self.config
        dark = (roi < T).view(np.uint8)
        flat = np.where(ring0, roi, 255).argmin()
        ring = flood(dark, (int(flat % roi.shape[1]), int(flat // roi.shape[1])), 8)
        if ring[0].any() or ring[-1].any() or ring[:, 0].any() or ring[:, -1].any():
            raise _RejectError("ring reaches the box edge (merged or cut)")
        filled = fill_outline(ring)
        A, mu, cov = pixel_moments(filled)
        a, b = ellipse_axes(cov)
        if 2 * a < cfg.min_diameter_px or 2 * b < cfg.min_minor_px:
            raise _RejectError("too small")
        if abs(A / (np.pi * a * b) - 1.0) > cfg.ellipse_tolerance:
            raise _RejectError("pattern area is not its ellipse's")
        s_out, gap_out = ellipse_coords(filled.shape, mu, cov)
        if off_ellipse(filled, gap_out, cfg.band_px) > cfg.shape_tolerance * A:
            raise _RejectError("pattern is not an ellipse")
        return ring, filled, (A, mu, a, b), s_out

    def _bright_centre(self, ring: np.ndarray, A: float, mu: np.ndarray, a: float,
                       b: float) -> np.ndarray:
        """The bright disc inside the ring, checked against the pattern's ellipse."""
        cfg = self.config
        ci, cj = int(round(mu[1])), int(round(mu[0]))
        if ring[ci, cj]:
            raise _RejectError("no bright centre")
        disc = flood((~ring).view(np.uint8), (cj, ci), 4)
        if disc[0].any() or disc[-1].any() or disc[:, 0].any() or disc[:, -1].any():
            raise _RejectError("centre open to the outside")
        Ad, mud, covd = pixel_moments(disc)
        if abs(Ad / A / self.pattern.area_ratio - 1.0) > cfg.ratio_tolerance:
            raise _RejectError("wrong centre/pattern area ratio")
        if np.hypot(*(mud - mu)) > cfg.concentricity * a:
            raise _RejectError("centre not concentric")
        ad, bd = ellipse_axes(covd)
        if bd <= 0.0 or abs(Ad / (np.pi * ad * bd) - 1.0) > cfg.centre_ellipse_tolerance:
            raise _RejectError("centre area is not its ellipse's")
        if abs(bd / ad - b / a) > cfg.roundness_tolerance:
            raise _RejectError("centre and pattern differ in roundness")
        _, gap_in = ellipse_coords(disc.shape, mud, covd)
        if off_ellipse(disc, gap_in, cfg.band_px) > cfg.shape_tolerance * Ad + 1.0:
            raise _RejectError("centre is not an ellipse")
        return disc

    def _no_stray_brightness(self, rest: np.ndarray, s_out: np.ndarray, A: float) -> None:
        """Reject bright pixels inside besides the disc (bar an ID's white sectors)."""
        if self.pattern.id_bits:
            lo, hi = self.pattern.id_band
            stray = rest & ((s_out < lo - 0.15) | (s_out > hi + 0.15))
            if np.count_nonzero(stray) > 0.01 * A + 2.0:
                raise _RejectError("bright parts outside the necklace")
        elif np.count_nonzero(rest) > 0.02 * A + 2.0:
            raise _RejectError("bright parts in the ring")

    def _measure(self, img: np.ndarray, roi: np.ndarray, rx0: int, ry0: int,
                 filled: np.ndarray, disc: np.ndarray, shape: tuple[float, float, float],
                 contrast: float, st) -> Detection | None:
        """Undistorted moments -> conics -> pose (K (57), D (58)) of a verified pattern."""
        A, a, b = shape
        sl = (slice(ry0, ry0 + roi.shape[0]), slice(rx0, rx0 + roi.shape[1]))
        g = self.grid
        xs, ys, jac = g.x_n[sl], g.y_n[sl], g.jac[sl]
        Q = conic_from_moments(weighted_moments(filled, xs, ys, jac))
        mdi = weighted_moments(disc, xs, ys, jac)
        poses = circle_poses(Q, self.pattern.outer_radius)
        if not poses:
            return self._reject("conic is not a circle's image", st)
        ri = self.pattern.inner_radius
        errs = [np.hypot(*(circle_image_centre(C, nrm, ri) - mdi[1:3])) for C, nrm in poses]
        C, nrm = poses[int(np.argmin(errs))]
        uv = project_points(self.K, self.D, C[None, :])[0]
        ident = self._decode(img, C, nrm, contrast) if self.pattern.id_bits else None
        fx, fy, fw, fh = cv2.boundingRect(filled.view(np.uint8))
        bbox = (fx + rx0, fy + ry0, fx + rx0 + fw, fy + ry0 + fh)
        return Detection(float(uv[0]), float(uv[1]), C, nrm, ident, int(A),
                         2.0 * a, 2.0 * b, b / a, bbox)

    def _reject(self, reason: str, st) -> None:
        if self.rejections is not None:
            self.rejections.append((reason, tuple(int(x) for x in st[:4])))
        return None

    def _decode(self, img: np.ndarray, C: np.ndarray, nrm: np.ndarray,
                contrast: float) -> int | None:
        """The canonical ID read from the necklace, or None."""
        return decode_necklace(img, self.K, self.D, C, nrm, contrast, self.pattern,
                               self.config.id_samples_per_bit, self.config.id_min_margin,
                               self._valid)


def _dedupe(dets: list[Detection]) -> list[Detection]:
    """Drop detections whose centre lies within another (larger) one's minor semi-axis."""
    dets = sorted(dets, key=lambda d: -d.area_px)
    out: list[Detection] = []
    for d in dets:
        if all(np.hypot(d.u - o.u, d.v - o.v) > 0.5 * o.minor_px for o in out):
            out.append(d)
    return out
