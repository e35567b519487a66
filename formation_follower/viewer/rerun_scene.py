"""The scene in Rerun, logged in columns (one ``send_columns`` per entity and chunk of
ticks: a row-by-row ``log`` per tick is too slow for a large formation).

Timeline ``sim`` [s], ENU metres. Entities: ``world/`` ground, target/path, target, uavs,
trails, frusta, estimates, ring/ideal, ring/live, gaps/spokes, gaps/largest, avoiding,
events; ``cameras/<uav>/image``, ``/detection``; ``plots/`` separation, gap, visibility,
speed, events/<kind>; ``events`` (the text log).
"""

from __future__ import annotations

import numpy as np

from .camera_view import DETECTION_RGB, camera_view, projected_target
from .events import EVENT_KINDS, ViewEvent
from .scene_geometry import (
    camera_frusta,
    frustum_strips,
    gap_arc,
    ground_mesh,
    largest_gap,
    ring_circle,
    ring_radius,
    tick_series,
)
from .serve import require_rerun
from .track import ViewSetup, ViewTrack

TIMELINE = "sim"
PALETTE = np.array([(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40),
                    (148, 103, 189), (140, 86, 75), (227, 119, 194), (127, 127, 127),
                    (188, 189, 34), (23, 190, 207)], dtype=np.uint8)
TARGET_COLOUR = (230, 40, 200)
#: series entity -> (name, colour)
SERIES = {
    "separation/closest": ("closest pair", (31, 119, 180)),
    "separation/limit": ("collision radius", (214, 39, 40)),
    "gap/largest": ("largest gap", (255, 127, 14)),
    "gap/even": ("even ring 360/N", (44, 160, 44)),
    "visibility/cameras": ("cameras on the target", (44, 160, 44)),
    "visibility/live": ("live UAVs", (127, 127, 127)),
    "speed/target": ("target", TARGET_COLOUR),
    "speed/uav_max": ("fastest UAV", (31, 119, 180)),
}
COLLISION_RADIUS = 2.0  # m, drawn on the separation plot (collisionRadius)


def uav_colours(n: int) -> np.ndarray:
    """(n, 3) RGB, one per UAV."""
    return PALETTE[np.arange(n) % len(PALETTE)]


class RerunScene:
    """Logs a :class:`ViewSetup` and chunks of a :class:`ViewTrack` to the recording ``rec``
    (camera images at ``image_scale`` of the camera's size)."""

    def __init__(self, rec, setup: ViewSetup, image_scale: float = 0.25,
                  geometry_period: float = 0.2) -> None:
        self.rr = require_rerun()
        self.rec, self.setup, self.scale = rec, setup, image_scale
        self.geometry_period = geometry_period
        self.next_geometry = 0.0
        self.colours = uav_colours(setup.size)
        self.radius = ring_radius(setup)

    def _send(self, path: str, t: np.ndarray, columns) -> None:
        rr = self.rr
        rr.send_columns(path, indexes=[rr.TimeColumn(TIMELINE, duration=np.asarray(t))],
                        columns=columns, recording=self.rec)

    def _static(self, path: str, archetype) -> None:
        self.rr.log(path, archetype, static=True, recording=self.rec)

    # -- fixed parts ---------------------------------------------------------------------
    def log_static(self, extent: tuple[float, float, float, float]) -> None:
        """The ground over ``extent`` (x0, x1, y0, y1), the target's path, plot styles."""
        rr, s = self.rr, self.setup
        self._static("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP)
        verts, tri = ground_mesh(s, extent)
        z = verts[:, 2]
        shade = (z - z.min()) / max(1e-6, float(np.ptp(z)))
        colours = np.column_stack([110 + 40 * shade, 140 + 30 * shade, 100 + 20 * shade])
        self._static("world/ground", rr.Mesh3D(vertex_positions=verts, triangle_indices=tri,
                                               vertex_colors=colours.astype(np.uint8)))
        if len(s.path):
            self._static("world/target/path", rr.LineStrips3D(
                [s.path + [0.0, 0.0, 0.02]], colors=[(170, 90, 160)], radii=0.04))
        for path, (name, colour) in SERIES.items():
            self._static(f"plots/{path}", rr.SeriesLines(colors=[colour], names=name))
        for k, kind in enumerate(EVENT_KINDS):
            colour = PALETTE[k % len(PALETTE)]
            self._static(f"plots/events/{kind}", rr.SeriesPoints(
                colors=[colour], names=kind, markers="diamond", marker_sizes=6.0))
        if s.duration > 0:
            self._send("plots/separation/limit", [0.0, s.duration],
                       rr.Scalars.columns(scalars=[COLLISION_RADIUS] * 2))

    # -- a chunk of ticks ----------------------------------------------------------------
    def send(self, track: ViewTrack, prev: ViewTrack | None = None) -> None:
        """Every per-tick entity for the ticks of ``track``; ``prev`` (the tick before,
        if any) gives the first tick's speeds."""
        if not track.ticks:
            return
        self._send_bodies(track)
        due = []
        for k, t in enumerate(track.t):
            if t + 1e-9 >= self.next_geometry:
                self.next_geometry = float(t) + self.geometry_period
                due.append(k)
        if due:
            some = _picked(track, due)
            self._send_frusta(some)
            self._send_ring(some)
        self._send_cameras(track)
        self._send_series(track, prev)

    def _points(self, path: str, t, mask: np.ndarray, pts: np.ndarray, radius: float,
                labels: bool = False) -> None:
        """Per tick the points ``pts[k, mask[k]]`` (T, N, 3) in their UAVs' colours."""
        rr = self.rr
        lengths = mask.sum(axis=1)
        _, j = np.nonzero(mask)
        cols = rr.Points3D.columns(
            positions=pts[mask], colors=self.colours[j], radii=np.full(len(j), radius),
            labels=[self.setup.names[i] for i in j] if labels else None)
        self._send(path, t, cols.partition(lengths))

    def _send_bodies(self, tr: ViewTrack) -> None:
        rr, t = self.rr, tr.t
        live = tr.alive & np.all(np.isfinite(tr.positions), axis=2)
        self._send("world/target", t, rr.Points3D.columns(
            positions=tr.target, colors=np.tile(TARGET_COLOUR, (tr.ticks, 1)),
            radii=np.full(tr.ticks, 0.6)))
        self._points("world/uavs", t, live, tr.positions, 0.35, labels=True)
        est = live & np.all(np.isfinite(tr.estimates), axis=2)
        self._points("world/estimates", t, est, tr.estimates, 0.18)
        self._points("world/avoiding", t, live & tr.avoided, tr.positions, 1.0)

    def send_strips(self, path: str, t, strips: list[list[np.ndarray]], colours, labels=None,
                    radius: float = 0.03) -> None:
        """Per tick a list of line strips (``strips[k]``), ``colours`` per strip, flat; padded
        to one length with their last point (Rerun converts an array in one pass)."""
        rr = self.rr
        flat = [s for tick in strips for s in tick]
        if flat:
            width = max(len(s) for s in flat)
            pts = np.stack([s if len(s) == width else np.vstack([s, np.repeat(s[-1:], width -
                                                                           len(s), axis=0)])
                            for s in flat]).astype(np.float32)
        else:
            pts = np.empty((0, 2, 3), np.float32)
        cols = rr.LineStrips3D.columns(strips=pts, colors=np.asarray(colours, np.uint8)
                                       .reshape(-1, 3), radii=np.full(len(flat), radius),
                                       labels=labels)
        self._send(path, t, cols.partition([len(tick) for tick in strips]))

    def _send_frusta(self, tr: ViewTrack) -> None:
        centres, feet = camera_frusta(tr, self.setup)
        ok = np.all(np.isfinite(feet), axis=(2, 3))
        strips = [[frustum_strips(centres[k, j], feet[k, j]) for j in np.flatnonzero(ok[k])]
                  for k in range(tr.ticks)]
        self.send_strips("world/frusta", tr.t, strips, self.colours[np.nonzero(ok)[1]], radius=0.02)

    def _send_ring(self, tr: ViewTrack) -> None:
        live = tr.alive & np.all(np.isfinite(tr.positions), axis=2)
        ideal, ring, spokes, gaps = [], [], [], []
        spoke_colours, labels = [], []
        for k in range(tr.ticks):
            p, g = tr.positions[k], tr.target[k]
            js = np.flatnonzero(live[k])
            if not len(js) or not np.all(np.isfinite(g)):
                for lists in (ideal, ring, spokes, gaps):
                    lists.append([])
                continue
            z = float(np.mean(p[js, 2]))
            c = np.array([g[0], g[1], z])
            ideal.append([ring_circle(c, self.radius)])
            ring.append([np.vstack([p[js], p[js[:1]]])] if len(js) >= 2 else [])
            spokes.append([np.vstack([c, p[j]]) for j in js])
            spoke_colours += [self.colours[j] for j in js]
            gap = largest_gap(p, live[k], g)
            gaps.append([gap_arc(c, gap[0], gap[1], 0.6 * self.radius)] if gap else [])
            if gap:
                labels.append(f"largest gap {gap[1]:.0f} deg")
        grey = [(200, 200, 200)] * sum(map(len, ideal))
        self.send_strips("world/ring/ideal", tr.t, ideal, grey, radius=0.02)
        self.send_strips("world/ring/live", tr.t, ring, [(240, 200, 60)] * sum(map(len, ring)),
                     radius=0.04)
        self.send_strips("world/gaps/spokes", tr.t, spokes, spoke_colours, radius=0.015)
        self.send_strips("world/gaps/largest", tr.t, gaps, [(255, 127, 14)] * len(labels),
                     labels=labels, radius=0.05)

    def _send_cameras(self, tr: ViewTrack) -> None:
        """Each camera's detection in use, every tick (the images come less often)."""
        rr = self.rr
        for j, name in enumerate(self.setup.names):
            px = tr.pixels[:, j]
            ok = tr.alive[:, j] & np.all(np.isfinite(px), axis=1)
            n = int(ok.sum())
            cols = rr.Points2D.columns(positions=px[ok] * self.scale, radii=np.full(n, 4.0),
                                       colors=np.tile(DETECTION_RGB, (n, 1)))
            self._send(f"cameras/{name}/detection", tr.t, cols.partition(ok.astype(int)))

    def _send_series(self, tr: ViewTrack, prev: ViewTrack | None) -> None:
        rr = self.rr
        both = tr if prev is None or not prev.ticks else _joined(prev.rows(-1), tr)
        s = {k: v[both.ticks - tr.ticks:] for k, v in tick_series(both).items()}
        live = tr.alive.sum(axis=1).astype(float)
        for path, values in (("separation/closest", s["separation"]), ("gap/largest", s["gap"]),
                             ("gap/even", s["gap_even"]), ("visibility/cameras", s["visible"]),
                             ("visibility/live", live), ("speed/target", s["speed_target"]),
                             ("speed/uav_max", s["speed_uav_max"])):
            ok = np.isfinite(values)
            if ok.any():
                self._send(f"plots/{path}", tr.t[ok], rr.Scalars.columns(scalars=values[ok]))

    # -- images and events -----------------------------------------------------------------
    def send_images(self, t: np.ndarray, j: int, images: list[np.ndarray]) -> None:
        """Drawn camera images (RGB) of UAV ``j`` (0-based) at times ``t``, as JPEG."""
        import cv2

        blobs = [cv2.imencode(".jpg", cv2.cvtColor(im, cv2.COLOR_RGB2BGR),
                              [cv2.IMWRITE_JPEG_QUALITY, 80])[1].tobytes() for im in images]
        self._send(f"cameras/{self.setup.names[j]}/image", t, self.rr.EncodedImage.columns(
            blob=blobs, media_type=["image/jpeg"] * len(blobs)))

    def draw_image(self, tr: ViewTrack, k: int, j: int, background=None) -> np.ndarray:
        """The camera image of UAV ``j`` at tick ``k`` of ``tr``."""
        cam = self.setup.cameras[j]
        truth = projected_target(cam, tr.positions[k, j], tr.quats[k, j], tr.target[k])
        return camera_view(cam, tr.pixels[k, j], truth, self.scale, background,
                           f"{self.setup.names[j]}  t = {tr.t[k]:.1f} s")

    def send_events(self, events: list[ViewEvent], where: dict[int, np.ndarray]) -> None:
        """The events: text log, markers on the events plot, and a labelled point at the
        UAV's position (``where``: UAV index -> position) in the 3-D scene."""
        if not events:
            return
        rr = self.rr
        ev = sorted(events, key=lambda e: e.t)
        t = np.array([e.t for e in ev])
        self._send("events", t, rr.TextLog.columns(text=[e.text for e in ev],
                                                     level=[e.level for e in ev]))
        for kind in {e.kind for e in ev}:
            ts = [e.t for e in ev if e.kind == kind]
            self._send(f"plots/events/{kind}", ts, rr.Scalars.columns(
                scalars=[float(EVENT_KINDS.index(kind) + 1)] * len(ts)))
        placed = [e for e in ev if e.uav in where]
        if placed:
            self._send("world/events", [e.t for e in placed], rr.Points3D.columns(
                positions=[where[e.uav] for e in placed], radii=[0.8] * len(placed),
                colors=[(255, 40, 40)] * len(placed),
                labels=[f"{e.kind} {self.setup.names[e.uav - 1]}" for e in placed]))


def _picked(tr: ViewTrack, ks: list[int]) -> ViewTrack:
    """The ticks ``ks`` of a track."""
    return ViewTrack(*(getattr(tr, f)[ks] for f in FIELDS), tr.attitude_known)


FIELDS = ("t", "target", "positions", "quats", "alive", "pixels", "estimates", "avoided")


def _joined(a: ViewTrack, b: ViewTrack) -> ViewTrack:
    """Two tracks one after the other."""
    return ViewTrack(*(np.concatenate([getattr(a, f), getattr(b, f)]) for f in FIELDS),
                     b.attitude_known)
