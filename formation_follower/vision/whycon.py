"""A WhyCon-style detector of circular patterns and the role rules of thesis 2.6.

Method (after Krajnik et al.'s WhyCon, thesis 2.6 / 4.4 / 4.5; details in docs/vision.md):

1. Threshold: darker than the middle of the local grey range (Bernsen, 81 px), and the
   outer contours of dark regions with a hole of a fair size (``cv2.findContours``).
2. For each candidate, re-threshold its box at the midpoint between the ring's ink
   and the paper around it (WhyCon's rule); take the ring, the pixels it encloses (the
   filled pattern) and the bright centre component.
3. Tests: contrast; the filled region is an ellipse (its area against ``pi a b`` of its
   second moments, and the pixels off a one-pixel band around that ellipse); the
   centre disc is an ellipse of the same roundness, concentric within a fraction of the
   size, and its area over the filled area is the pattern's ``(D_i / D_o)**2``.
4. The moments of the filled region and of the centre disc are taken in the undistorted
   normalised image plane (every raw pixel weighted by its undistorted area,
   ``cv2.undistortPoints`` on the pixel grid, section 4.4), giving the two conics of the
   projected circles exactly (up to pixelisation).
5. Pose of the outer circle from its conic (the WhyCon eigen-decomposition: the distance
   follows from the known outer diameter, two solutions for the plane); the inner
   circle's centre picks the solution. The centre pixel is the projection of the 3-D
   centre with ``K`` and ``D`` (not the ellipse's centroid, which is off the projected
   centre by up to several pixels for a large tilted pattern).
6. With ``id_bits`` the necklace is sampled on three circles of the sector annulus
   (projected with the pose), read at the phase that separates the sectors best and
   turned into the rotation-invariant ID.

Search windows around the last detections are tried first, the full frame when they
find nothing (and every ``full_frame_period`` calls). All coordinates: pixels (u right,
v down) of the raw image; 3-D in the optical frame (z forward, x right, y down), metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .pattern import WhyconPattern, canonical_rotation, valid_ids
from .render import check_camera, project_points, undistortion_grid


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


def conic_from_moments(m: np.ndarray) -> np.ndarray:
    """Conic of the ellipse with the moments of a filled region.

    Parameters
    ----------
    m : np.ndarray, shape (6,)
        (area, mean x, mean y, var x, cov xy, var y) of the region (any plane units).

    Returns
    -------
    np.ndarray, shape (3, 3)
        Q with ``[x, y, 1] Q [x, y, 1]^T = 0`` on the ellipse and < 0 inside; a uniform
        ellipse with semi-axes a, b has covariance eigenvalues a**2 / 4, b**2 / 4.
    """
    mu = m[1:3]
    S = np.linalg.inv(4.0 * np.array([[m[3], m[4]], [m[4], m[5]]]))
    Q = np.empty((3, 3))
    Q[:2, :2] = S
    Q[:2, 2] = Q[2, :2] = -S @ mu
    Q[2, 2] = float(mu @ S @ mu) - 1.0
    return Q


def circle_poses(Q: np.ndarray, radius: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """The two circles of known radius whose image is a conic (WhyCon's method).

    Parameters
    ----------
    Q : np.ndarray, shape (3, 3)
        Image conic in normalised (undistorted) coordinates of the optical frame.
    radius : float
        Circle radius, metres.

    Returns
    -------
    list of (centre, normal)
        centre (3,) in the optical frame, metres, z > 0; unit normal (3,) towards the
        camera. Empty when Q is not the image of a circle in front of the camera.

    Notes
    -----
    With the eigenvalues ``l1 >= l2 > 0 > l3`` of the cone ``X^T Q X = 0`` and
    eigenvectors V, ``Q - l2 I`` splits into two planes, so every plane parallel to
    them cuts a circle: normal ``n' = (+-sqrt((l1 - l2)/(l1 - l3)), 0,
    sqrt((l2 - l3)/(l1 - l3)))`` in the eigenbasis, distance
    ``d = r l2 / sqrt(-l1 l3)`` and centre ``S' + d (l1 + l3) / (2 l2) n'`` with the
    sphere centre ``S' = -sqrt(l1 - l3) d m' / (2 l2)``,
    ``m' = (+-sqrt(l1 - l2), 0, -sqrt(l2 - l3))``.
    """
    lam, V = np.linalg.eigh(Q)
    if np.sum(lam > 0) == 1:
        lam = -lam
    order = np.argsort(-lam)
    l1, l2, l3 = lam[order]
    V = V[:, order]
    if not (l2 > 0.0 > l3):
        return []
    d = radius * l2 / np.sqrt(-l1 * l3)
    g = np.sqrt(max(l1 - l2, 0.0))
    h = np.sqrt(l2 - l3)
    k = np.sqrt(l1 - l3)
    out = []
    for s1 in ((1.0, -1.0) if g > 0.0 else (1.0,)):
        n_e = np.array([s1 * g, 0.0, h]) / k
        m_e = np.array([s1 * g, 0.0, -h])
        S_e = -k * d * m_e / (2.0 * l2)
        C = V @ (S_e + d * (l1 + l3) / (2.0 * l2) * n_e)
        n = V @ n_e
        if C[2] < 0.0:
            C, n = -C, -n
        if float(n @ C) > 0.0:
            n = -n
        out.append((C, n))
    return out


def circle_image_centre(C: np.ndarray, n: np.ndarray, radius: float) -> np.ndarray:
    """Centre of the image ellipse of a circle (normalised undistorted coordinates).

    Parameters
    ----------
    C : np.ndarray, shape (3,)
        Circle centre, optical frame, metres.
    n : np.ndarray, shape (3,)
        Unit normal.
    radius : float
        Radius, metres.

    Returns
    -------
    np.ndarray, shape (2,)
    """
    e1 = np.cross(n, [0.0, 1.0, 0.0] if abs(n[1]) < 0.9 else [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    H = np.stack([radius * e1, radius * e2, C], axis=1)  # plane (a, b, 1) -> ray
    Hi = np.linalg.inv(H)
    Qi = Hi.T @ np.diag([1.0, 1.0, -1.0]) @ Hi
    return -np.linalg.solve(Qi[:2, :2], Qi[:2, 2])


def _ellipse_axes(cov: np.ndarray) -> tuple[float, float]:
    """Semi-axes (a >= b) of the uniform ellipse with covariance ``cov`` (2, 2)."""
    ev = np.linalg.eigvalsh(cov)
    return 2.0 * float(np.sqrt(max(ev[1], 0.0))), 2.0 * float(np.sqrt(max(ev[0], 0.0)))


def _pixel_moments(mask: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Area (pixels), centroid (2,) (x, y in mask pixels) and covariance (2, 2) of a mask."""
    M = cv2.moments(mask.view(np.uint8), binaryImage=True)
    a = M["m00"]
    if a <= 0:
        return 0.0, np.zeros(2), np.zeros((2, 2))
    mu = np.array([M["m10"] / a, M["m01"] / a])
    cov = np.array([[M["mu20"], M["mu11"]], [M["mu11"], M["mu02"]]]) / a
    return float(a), mu, cov


class WhyconDetector:
    """Detects WhyCon-style patterns in mono8 images of one camera.

    Parameters
    ----------
    K : np.ndarray, shape (3, 3)
        Camera matrix, pixels.
    D : np.ndarray, shape (5,) or None
        plumb_bob distortion.
    width, height : int
        Image size, pixels.
    outer_diameter : float
        Outer diameter of the black ring, metres.
    inner_diameter : float or None
        Diameter of the white disc, metres (None: WhyCon's 50/122 of the outer).
    id_bits : int
        Sectors of the ID necklace (0: plain patterns, no ID decoding).
    id_band : tuple of float
        Sector annulus, fractions of the outer radius (as in ``WhyconPattern``).
    config : WhyconConfig or None
        Tunables.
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
        # validates the geometry (the id is irrelevant to the detector)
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

    # ------------------------------------------------------------------ search
    def detect(self, image: np.ndarray) -> list[Detection]:
        """Detect the patterns in one frame.

        Parameters
        ----------
        image : np.ndarray, shape (H, W), uint8
            The raw mono8 image.

        Returns
        -------
        list of Detection
            Possibly empty, largest first. The windows around this call's detections
            are searched first on the next call; the full frame when they hold nothing.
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
        dark = _local_dark(sub, cfg.local_window_px, cfg.min_contrast)
        # two-level hierarchy: outer boundaries of dark regions and their holes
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

    # ------------------------------------------------------------ verification
    def _verify(self, img: np.ndarray, dark_region: np.ndarray, rect: tuple[int, ...],
                seed: tuple[int, int], origin: tuple[int, int]) -> Detection | None:
        """Verify one dark region and measure it.

        Parameters
        ----------
        img : np.ndarray, shape (H, W), uint8
            The whole raw image.
        dark_region : np.ndarray, uint8
            The dark mask of the searched region.
        rect : tuple of int
            (x, y, w, h) of the candidate in the searched region.
        seed : tuple of int
            (x, y) of a pixel of the candidate in the searched region.
        origin : tuple of int
            (x, y) of the searched region in the image.
        """
        cfg = self.config
        ox, oy = origin
        bx, by, bw, bh = rect
        st = (bx + ox, by + oy, bw, bh)
        m = max(3, int(0.15 * max(bw, bh)) + 2)
        lx0, ly0 = max(0, bx - m), max(0, by - m)
        lx1 = min(dark_region.shape[1], bx + bw + m)
        ly1 = min(dark_region.shape[0], by + bh + m)
        rx0, ry0 = lx0 + ox, ly0 + oy  # the box in the image
        roi = img[ry0:ry0 + (ly1 - ly0), rx0:rx0 + (lx1 - lx0)]
        ring0 = _flood(dark_region[ly0:ly1, lx0:lx1], (seed[0] - lx0, seed[1] - ly0), 8)
        # grey levels: the ink, and the paper just outside the ring
        # (away from the blurred edges: the ring's core, the paper 2-3 px outside it,
        # so that the midpoint threshold puts the edges where they are)
        r8 = ring0.view(np.uint8)
        core = cv2.erode(r8, np.ones((3, 3), np.uint8)).view(bool)
        B = float(np.median(roi[core] if np.count_nonzero(core) >= 8 else roi[ring0]))
        near = cv2.dilate(r8, np.ones((7, 7), np.uint8)).view(bool)
        near &= ~cv2.dilate(r8, np.ones((3, 3), np.uint8)).view(bool) & ~_fill_outline(ring0)
        if np.count_nonzero(near) < 8:
            return self._reject("no paper around the ring", st)
        Wp = float(np.median(roi[near]))
        if Wp - B < cfg.min_contrast:
            return self._reject("contrast too low", st)
        T = 0.5 * (B + Wp)
        # re-threshold at the midpoint: the ring (the component of the darkest ring
        # pixel), what it encloses (filled), the bright centre
        dark = (roi < T).view(np.uint8)
        flat = np.where(ring0, roi, 255).argmin()
        ring = _flood(dark, (int(flat % roi.shape[1]), int(flat // roi.shape[1])), 8)
        if ring[0].any() or ring[-1].any() or ring[:, 0].any() or ring[:, -1].any():
            return self._reject("ring reaches the box edge (merged or cut)", st)
        filled = _fill_outline(ring)
        A, mu, cov = _pixel_moments(filled)
        a, b = _ellipse_axes(cov)
        if 2 * a < cfg.min_diameter_px or 2 * b < cfg.min_minor_px:
            return self._reject("too small", st)
        if abs(A / (np.pi * a * b) - 1.0) > cfg.ellipse_tolerance:
            return self._reject("pattern area is not its ellipse's", st)
        s_out, gap_out = _ellipse_coords(filled.shape, mu, cov)
        if _off_ellipse(filled, gap_out, cfg.band_px) > cfg.shape_tolerance * A:
            return self._reject("pattern is not an ellipse", st)
        ci, cj = int(round(mu[1])), int(round(mu[0]))
        if ring[ci, cj]:
            return self._reject("no bright centre", st)
        disc = _flood((~ring).view(np.uint8), (cj, ci), 4)
        if disc[0].any() or disc[-1].any() or disc[:, 0].any() or disc[:, -1].any():
            return self._reject("centre open to the outside", st)
        Ad, mud, covd = _pixel_moments(disc)
        if abs(Ad / A / self.pattern.area_ratio - 1.0) > cfg.ratio_tolerance:
            return self._reject("wrong centre/pattern area ratio", st)
        if np.hypot(*(mud - mu)) > cfg.concentricity * a:
            return self._reject("centre not concentric", st)
        ad, bd = _ellipse_axes(covd)
        if bd <= 0.0 or abs(Ad / (np.pi * ad * bd) - 1.0) > cfg.centre_ellipse_tolerance:
            return self._reject("centre area is not its ellipse's", st)
        if abs(bd / ad - b / a) > cfg.roundness_tolerance:
            return self._reject("centre and pattern differ in roundness", st)
        _, gap_in = _ellipse_coords(disc.shape, mud, covd)
        if _off_ellipse(disc, gap_in, cfg.band_px) > cfg.shape_tolerance * Ad + 1.0:
            return self._reject("centre is not an ellipse", st)
        rest = filled & ~ring & ~disc  # white sectors of an ID necklace, else nothing
        if self.pattern.id_bits:
            lo, hi = self.pattern.id_band
            stray = rest & ((s_out < lo - 0.15) | (s_out > hi + 0.15))
            if np.count_nonzero(stray) > 0.01 * A + 2.0:
                return self._reject("bright parts outside the necklace", st)
        elif np.count_nonzero(rest) > 0.02 * A + 2.0:
            return self._reject("bright parts in the ring", st)
        # undistorted moments -> conics -> pose (4.4)
        sl = (slice(ry0, ry0 + roi.shape[0]), slice(rx0, rx0 + roi.shape[1]))
        g = self.grid
        xs, ys, jac = g.x_n[sl], g.y_n[sl], g.jac[sl]
        Q = conic_from_moments(_weighted_moments(filled, xs, ys, jac))
        mdi = _weighted_moments(disc, xs, ys, jac)
        poses = circle_poses(Q, self.pattern.outer_radius)
        if not poses:
            return self._reject("conic is not a circle's image", st)
        ri = self.pattern.inner_radius
        errs = [np.hypot(*(circle_image_centre(C, nrm, ri) - mdi[1:3])) for C, nrm in poses]
        C, nrm = poses[int(np.argmin(errs))]
        uv = project_points(self.K, self.D, C[None, :])[0]
        ident = self._decode(img, C, nrm, Wp - B) if self.pattern.id_bits else None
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
        """Read the necklace of a pattern.

        Three circles of the sector annulus are projected with the pose and sampled
        (bilinear); the phase whose sectors differ most (largest variance of the sector
        means) is taken, and the sector means are split at their largest gap.

        Parameters
        ----------
        img : np.ndarray, shape (H, W), uint8
        C, nrm : np.ndarray, shape (3,)
            Centre and normal (towards the camera) in the optical frame.
        contrast : float
            Paper minus ink grey level around the pattern.

        Returns
        -------
        int or None
            The canonical ID, None when no valid necklace is read.
        """
        bits = self.pattern.id_bits
        S = self.config.id_samples_per_bit
        lo, hi = self.pattern.id_band
        ro = self.pattern.outer_radius
        e1 = np.cross(nrm, [0.0, 1.0, 0.0] if abs(nrm[1]) < 0.9 else [1.0, 0.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(nrm, e1)  # e1 x e2 = n: counter-clockwise seen from the front
        phi = 2.0 * np.pi * (np.arange(bits * S) + 0.5) / (bits * S)
        radii = ro * (lo + (hi - lo) * np.array([0.35, 0.5, 0.65]))
        circ = np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2  # (N, 3)
        P = C[None, None, :] + radii[:, None, None] * circ[None, :, :]
        uv = project_points(self.K, self.D, P.reshape(-1, 3)).astype(np.float32)
        vals = cv2.remap(img, uv[:, 0].reshape(1, -1), uv[:, 1].reshape(1, -1),
                         cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        grey = vals.reshape(3, -1).astype(float).mean(axis=0)  # (bits * S,)
        g = max(1, S // 6)
        j = (np.arange(S)[:, None, None] + S * np.arange(bits)[None, :, None]
             + np.arange(g, S - g)[None, None, :]) % (bits * S)
        seg = grey[j].mean(axis=2)  # (phase, sector) mean grey level
        best = seg[int(np.argmax(seg.var(axis=1)))]
        order = np.sort(best)
        gaps = np.diff(order)
        kgap = int(np.argmax(gaps))
        if gaps[kgap] < self.config.id_min_margin * contrast:
            return None
        black = best < 0.5 * (order[kgap] + order[kgap + 1])
        code = int(np.sum(black.astype(np.int64) << np.arange(bits)))
        ident = canonical_rotation(code, bits)
        return ident if ident in self._valid else None

def _local_dark(img: np.ndarray, window: int, min_contrast: float) -> np.ndarray:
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


def _flood(mask: np.ndarray, seed: tuple[int, int], connectivity: int) -> np.ndarray:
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


def _fill_outline(region: np.ndarray) -> np.ndarray:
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


def _ellipse_coords(shape: tuple[int, int], mu: np.ndarray,
                    cov: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Elliptic radius and radial distance to a moment ellipse on a pixel grid.

    Parameters
    ----------
    shape : tuple of int
        (h, w) of the grid.
    mu : np.ndarray, shape (2,)
        Centroid (x, y), pixels of the grid.
    cov : np.ndarray, shape (2, 2)
        Covariance, pixels**2 (semi-axes 2 sqrt(eigenvalues)).

    Returns
    -------
    s : np.ndarray, shape (h, w)
        Elliptic radius (1 on the ellipse).
    gap : np.ndarray, shape (h, w)
        Distance outside the ellipse along the ray from the centre, pixels (< 0 inside).
    """
    S = np.linalg.inv(4.0 * cov).astype(np.float32)
    dx = np.arange(shape[1], dtype=np.float32)[None, :] - np.float32(mu[0])
    dy = np.arange(shape[0], dtype=np.float32)[:, None] - np.float32(mu[1])
    s = np.sqrt(S[0, 0] * dx * dx + 2.0 * S[0, 1] * dx * dy + S[1, 1] * dy * dy)
    with np.errstate(divide="ignore", invalid="ignore"):
        gap = np.hypot(dx, dy) * (1.0 - 1.0 / s)
    gap[s <= 0.0] = -np.inf
    return s, gap


def _off_ellipse(mask: np.ndarray, gap: np.ndarray, band: float) -> int:
    """Pixels of ``mask`` more than ``band`` outside its ellipse plus pixels not in it more
    than ``band`` inside (``gap`` from ``_ellipse_coords``): the shape error, pixels."""
    return int(np.count_nonzero(mask & (gap > band)) + np.count_nonzero(~mask & (gap < -band)))


def _weighted_moments(mask: np.ndarray, xs: np.ndarray, ys: np.ndarray,
                      jac: np.ndarray) -> np.ndarray:
    """Moments of a raw-image region in the undistorted normalised plane.

    Parameters
    ----------
    mask : np.ndarray, shape (h, w), bool
    xs, ys : np.ndarray, shape (h, w)
        Undistorted normalised coordinates of the pixels.
    jac : np.ndarray, shape (h, w)
        Undistorted area of each pixel.

    Returns
    -------
    np.ndarray, shape (6,)
        (area, mean x, mean y, var x, cov xy, var y).
    """
    w = jac[mask]
    x = xs[mask]
    y = ys[mask]
    s = w.sum()
    mx = (w * x).sum() / s
    my = (w * y).sum() / s
    dx, dy = x - mx, y - my
    return np.array([s, mx, my, (w * dx * dx).sum() / s, (w * dx * dy).sum() / s,
                     (w * dy * dy).sum() / s])


def _dedupe(dets: list[Detection]) -> list[Detection]:
    """Drop detections whose centre lies within another (larger) one's minor semi-axis."""
    dets = sorted(dets, key=lambda d: -d.area_px)
    out: list[Detection] = []
    for d in dets:
        if all(np.hypot(d.u - o.u, d.v - o.v) > 0.5 * o.minor_px for o in out):
            out.append(d)
    return out


# ---------------------------------------------------------------- roles (2.6)
@dataclass(frozen=True)
class RoleAreas:
    """The image areas of thesis 2.6, as angles from the horizon.

    Parameters
    ----------
    split_angle : float
        Rays more than this below the horizon are in the target area, radians.
    above_angle : float
        Neighbours may appear up to this above the horizon, radians; higher is an error.
    min_separation : float
        A neighbour closer than this (angle between the rays) to the target is an error
        (the thesis's "a neighbour is too close to the target"), radians.
    """

    split_angle: float = 0.35
    above_angle: float = 0.35
    min_separation: float = 0.05


def pixel_rays_level(
    uv: np.ndarray, K: np.ndarray, D: np.ndarray | None, tilt: float, roll: float = 0.0,
    R_level_cv: np.ndarray | None = None,
) -> np.ndarray:
    """Unit rays of raw pixels in the camera's level frame.

    Parameters
    ----------
    uv : np.ndarray, shape (N, 2)
        Raw pixels.
    K : np.ndarray, shape (3, 3)
    D : np.ndarray, shape (5,) or None
    tilt : float
        Angle of the optical axis below the horizontal, radians (camera pitch + UAV pitch).
    roll : float
        Rotation of the camera about its optical axis, radians, positive right side down.
    R_level_cv : np.ndarray, shape (3, 3) or None
        The full rotation from the optical frame to the level frame; replaces ``tilt``
        and ``roll`` when given (``R_level_cv = Rx(tilt) Rz(roll)`` otherwise).

    Returns
    -------
    np.ndarray, shape (N, 3)
        Unit rays in the level frame (x right, y down along gravity, z forward horizontal).
    """
    uv = np.asarray(uv, dtype=float).reshape(-1, 1, 2)
    D = np.zeros(5) if D is None else np.asarray(D, dtype=float)
    xy = cv2.undistortPoints(uv, np.asarray(K, float), D).reshape(-1, 2)
    ray = np.concatenate([xy, np.ones((xy.shape[0], 1))], axis=1)
    if R_level_cv is None:
        cr, sr = np.cos(roll), np.sin(roll)
        ct, st = np.cos(tilt), np.sin(tilt)
        Rz = np.array([[cr, -sr, 0.0], [sr, cr, 0.0], [0.0, 0.0, 1.0]])
        Rx = np.array([[1.0, 0.0, 0.0], [0.0, ct, st], [0.0, -st, ct]])  # z_cv -> (0, s, c)
        R_level_cv = Rx @ Rz
    R_level_cv = np.asarray(R_level_cv, dtype=float)
    if R_level_cv.shape != (3, 3):
        raise ValueError(f"R_level_cv must be (3, 3), got {R_level_cv.shape}")
    ray = ray @ R_level_cv.T
    return ray / np.linalg.norm(ray, axis=1, keepdims=True)


def assign_roles(
    detections: list[Detection],
    K: np.ndarray,
    tilt: float,
    *,
    roll: float = 0.0,
    D: np.ndarray | None = None,
    areas: RoleAreas | None = None,
    R_level_cv: np.ndarray | None = None,
) -> tuple[Detection | None, Detection | None, Detection | None, list[str]]:
    """Target, left and right neighbour among non-ID patterns by image area (thesis 2.6).

    The target is expected in the lower part of the image (more than ``split_angle``
    below the horizon), the left neighbour in the upper left and the right neighbour in
    the upper right (left / right of the vertical through the optical axis); the areas
    follow the inclination (``tilt``, ``roll``). A role with more than one candidate is
    left empty and reported; so is a pattern above the neighbour area or a neighbour
    closer than ``min_separation`` to the target.

    Parameters
    ----------
    detections : list of Detection
        Uses ``u``, ``v`` (raw pixels).
    K : np.ndarray, shape (3, 3)
        Camera matrix.
    tilt : float
        Angle of the optical axis below the horizontal, radians.
    roll : float
        Camera roll about the optical axis, radians, positive right side down.
    D : np.ndarray, shape (5,) or None
        Distortion of the raw pixels (None: none).
    areas : RoleAreas or None
    R_level_cv : np.ndarray, shape (3, 3) or None
        Rotation from the optical frame to the level frame (x right, y down along
        gravity, z forward horizontal), e.g. from the full attitude and the camera
        mount; replaces ``tilt`` and ``roll`` when given.

    Returns
    -------
    target, left, right : Detection or None
    errors : list of str
        One line each; empty when the assignment is clean.
    """
    areas = areas if areas is not None else RoleAreas()
    errors: list[str] = []
    if not detections:
        return None, None, None, errors
    uv = np.array([[d.u, d.v] for d in detections])
    ray = pixel_rays_level(uv, K, D, tilt, roll, R_level_cv)
    depression = np.arctan2(ray[:, 1], np.hypot(ray[:, 0], ray[:, 2]))
    groups: dict[str, list[int]] = {"target": [], "left": [], "right": []}
    for i, dep in enumerate(depression):
        if dep > areas.split_angle:
            groups["target"].append(i)
        elif dep < -areas.above_angle:
            errors.append(f"pattern at ({uv[i, 0]:.0f}, {uv[i, 1]:.0f}) px is above the "
                          "neighbour areas")
        else:
            groups["left" if ray[i, 0] < 0.0 else "right"].append(i)
    chosen: dict[str, int | None] = {}
    for role, idx in groups.items():
        if len(idx) > 1:
            errors.append(f"{len(idx)} patterns in the {role} area")
        chosen[role] = idx[0] if len(idx) == 1 else None
    t = chosen["target"]
    if t is not None:
        for role in ("left", "right"):
            j = chosen[role]
            if j is not None and np.arccos(np.clip(ray[j] @ ray[t], -1, 1)) < areas.min_separation:
                errors.append(f"{role} neighbour too close to the target")
                chosen[role] = None

    def pick(i):
        return None if i is None else detections[i]

    return pick(t), pick(chosen["left"]), pick(chosen["right"]), errors


def assign_by_id(
    detections: list[Detection], target_id: int | None, left_id: int | None,
    right_id: int | None,
) -> tuple[Detection | None, Detection | None, Detection | None, list[str]]:
    """Target, left and right neighbour by decoded ID.

    Parameters
    ----------
    detections : list of Detection
    target_id, left_id, right_id : int or None
        The IDs of each role (None: that role is not looked for).

    Returns
    -------
    target, left, right : Detection or None
    errors : list of str
        An ID seen more than once (its role is then left empty), patterns with an ID of
        no role or with no readable ID.
    """
    roles = {"target": target_id, "left": left_id, "right": right_id}
    wanted = {v for v in roles.values() if v is not None}
    if len(wanted) != sum(v is not None for v in roles.values()):
        raise ValueError(f"role ids {roles} must be distinct")
    errors: list[str] = []
    by_id: dict[int, list[Detection]] = {}
    for d in detections:
        if d.id is None:
            errors.append(f"pattern at ({d.u:.0f}, {d.v:.0f}) px has no readable id")
        elif d.id not in wanted:
            errors.append(f"pattern at ({d.u:.0f}, {d.v:.0f}) px has id {d.id} of no role")
        else:
            by_id.setdefault(d.id, []).append(d)
    out = []
    for role, ident in roles.items():
        found = by_id.get(ident, []) if ident is not None else []
        if len(found) > 1:
            errors.append(f"id {ident} ({role}) seen {len(found)} times")
        out.append(found[0] if len(found) == 1 else None)
    return out[0], out[1], out[2], errors
