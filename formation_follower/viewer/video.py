"""An MP4 of a run: the formation's top view beside one UAV's camera image and the run's
numbers, drawn and written (``mp4v``) with OpenCV; no Rerun, no display. ENU, metres."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .camera_view import blank, camera_view, projected_target
from .events import track_events
from .rerun_scene import TARGET_COLOUR, uav_colours
from .scene_geometry import camera_frusta, ring_circle, ring_radius, tick_series
from .track import ViewSetup, ViewTrack

SIZE = (1280, 720)  # pixels of a frame
TOP = 720  # the top view is TOP x TOP, on the left
GROUND = (38, 58, 40)
PANEL = (24, 24, 24)
TRAIL = 15.0  # s
#: Footprints are cut this far from the camera, m (near the horizon one sees much farther).
FOOTPRINT_RANGE = 25.0


class TopView:
    """World (x, y) metres -> top-view pixels, north up: a square of ``half`` metres
    about ``centre``."""

    def __init__(self, centre, half: float, size: int = TOP) -> None:
        self.scale = size / (2.0 * half)
        self.cx, self.cy, self.size, self.half = float(centre[0]), float(centre[1]), size, half

    def px(self, xy) -> np.ndarray:
        """Pixels (..., 2) of world points (..., 2 or 3), int32."""
        xy = np.asarray(xy, dtype=float)[..., :2]
        u = self.size / 2 + (xy[..., 0] - self.cx) * self.scale
        v = self.size / 2 - (xy[..., 1] - self.cy) * self.scale
        return np.stack([u, v], axis=-1).round().astype(np.int32)


def _bgr(rgb) -> tuple[int, int, int]:
    r, g, b = (int(c) for c in rgb)
    return b, g, r


class VideoRenderer:
    """Draws the frames of one track (the camera of ``camera_uav``, 1-based); the top view
    follows the target."""

    def __init__(self, track: ViewTrack, setup: ViewSetup, camera_uav: int = 1) -> None:
        if not 1 <= camera_uav <= setup.size:
            raise ValueError(f"camera UAV {camera_uav}: must be 1..{setup.size}")
        self.track, self.setup, self.cam = track, setup, camera_uav - 1
        self.colours = [_bgr(c) for c in uav_colours(setup.size)]
        _, self.feet = camera_frusta(track, setup, max_range=FOOTPRINT_RANGE)
        self.series = tick_series(track)
        self.events = track_events(track, setup)
        self.radius = ring_radius(setup)
        self.half = max(15.0, 2.5 * self.radius + 8.0)
        self.centre = np.zeros(2)

    def _view(self, k: int) -> TopView:
        """The window about the target (or the live UAVs), moved only when it nears an
        edge, so the grid does not swim."""
        tr = self.track
        g = tr.target[k, :2]
        if not np.all(np.isfinite(g)):
            live = tr.positions[k][tr.alive[k]]
            g = np.nanmean(live[:, :2], axis=0) if len(live) else self.centre
        if k == 0 or np.max(np.abs(g - self.centre)) > 0.3 * self.half:
            self.centre = np.asarray(g, dtype=float).copy()
        return TopView(self.centre, self.half)

    def _ground(self, v: TopView) -> np.ndarray:
        import cv2

        img = blank(TOP, TOP, GROUND).copy()
        for axis in (0, 1):
            lo = (v.cx, v.cy)[axis] - v.half
            for c in np.arange(np.ceil(lo / 10) * 10, lo + 2 * v.half, 10.0):
                a = v.px([c, c])[axis]
                p0, p1 = ((a, 0), (a, TOP)) if axis == 0 else ((0, a), (TOP, a))
                cv2.line(img, tuple(map(int, p0)), tuple(map(int, p1)), (52, 74, 54), 1)
        if len(self.setup.path):
            cv2.polylines(img, [v.px(self.setup.path)], False, _bgr((150, 80, 140)), 1,
                          cv2.LINE_AA)
        cv2.putText(img, "10 m grid, north up", (8, TOP - 10), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                    (150, 170, 150), 1, cv2.LINE_AA)
        return img

    def frame(self, k: int) -> np.ndarray:
        """The BGR frame (720, 1280, 3) of tick ``k``."""
        import cv2

        tr = self.track
        v = self._view(k)
        top = self._ground(v)
        live = tr.alive[k] & np.all(np.isfinite(tr.positions[k]), axis=1)
        g = tr.target[k]
        if np.all(np.isfinite(g)) and live.any():
            cv2.polylines(top, [v.px(ring_circle(g, self.radius))], True, (150, 150, 150), 1,
                          cv2.LINE_AA)
            js = np.flatnonzero(live)
            if len(js) >= 2:
                cv2.polylines(top, [v.px(tr.positions[k, js])], True, (60, 200, 240), 1,
                              cv2.LINE_AA)
        first = int(np.searchsorted(tr.t, tr.t[k] - TRAIL))
        for j in range(tr.size):
            self._uav(top, v, k, j, first, bool(live[j]))
        if np.all(np.isfinite(g)):
            cv2.circle(top, tuple(int(c) for c in v.px(g)), 7, _bgr(TARGET_COLOUR), -1,
                       cv2.LINE_AA)
        panel = blank(SIZE[0] - TOP, SIZE[1], PANEL).copy()
        self._panel(panel, k)
        return np.concatenate([top, panel], axis=1)

    def _uav(self, img, v: TopView, k: int, j: int, first: int, live: bool) -> None:
        import cv2

        tr, colour = self.track, self.colours[j]
        hist = tr.positions[first:k + 1, j][tr.alive[first:k + 1, j]]
        if len(hist) >= 2:
            cv2.polylines(img, [v.px(hist[::3])], False, colour, 1, cv2.LINE_AA)
        if not live:
            return
        if np.all(np.isfinite(self.feet[k, j])):
            cv2.polylines(img, [v.px(self.feet[k, j])], True, colour, 1, cv2.LINE_AA)
        p = tuple(int(c) for c in v.px(tr.positions[k, j]))
        if tr.avoided[k, j]:
            cv2.circle(img, p, 11, (0, 140, 255), 2, cv2.LINE_AA)
        cv2.circle(img, p, 6, colour, -1, cv2.LINE_AA)
        cv2.putText(img, str(j + 1), (p[0] + 7, p[1] - 7), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                    (235, 235, 235), 1, cv2.LINE_AA)
        e = tr.estimates[k, j]
        if np.all(np.isfinite(e)):
            cv2.circle(img, tuple(int(c) for c in v.px(e)), 3, colour, 1, cv2.LINE_AA)

    def _panel(self, img: np.ndarray, k: int) -> None:
        import cv2

        tr, j = self.track, self.cam
        cam = self.setup.cameras[j]
        scale = (SIZE[0] - TOP - 20) / cam.intrinsics.width
        truth = projected_target(cam, tr.positions[k, j], tr.quats[k, j], tr.target[k]) \
            if tr.alive[k, j] else None
        view = camera_view(cam, tr.pixels[k, j], truth, scale,
                           label=f"{self.setup.names[j]} camera")
        img[10:10 + view.shape[0], 10:10 + view.shape[1]] = view[..., ::-1]
        s = self.series
        lines = [f"{self.setup.title}", f"t = {tr.t[k]:6.2f} s",
                 f"closest pair  {_num(s['separation'][k], 'm')}",
                 f"largest gap   {_num(s['gap'][k], 'deg', 0)}",
                 f"cameras on the target  {int(s['visible'][k])} of {int(tr.alive[k].sum())}",
                 f"target speed  {_num(s['speed_target'][k], 'm/s')}"]
        lines += [f"{e.t:6.1f} s  {e.text}" for e in self.events if e.t <= tr.t[k]][-5:]
        y = 30 + view.shape[0]
        for n, text in enumerate(lines):
            colour = (235, 235, 235) if n < 6 else (120, 170, 255)
            cv2.putText(img, text[:60], (12, y + 24 * n), cv2.FONT_HERSHEY_SIMPLEX, 0.55,
                        colour, 1, cv2.LINE_AA)


def _num(x: float, unit: str, digits: int = 2) -> str:
    return "-" if not np.isfinite(x) else f"{x:.{digits}f} {unit}"


def write_video(path: str | Path, track: ViewTrack, setup: ViewSetup, camera_uav: int = 1,
                fps: float = 25.0, every: int = 1) -> int:
    """Write the MP4 (``camera_uav`` 1-based; a frame every ``every`` ticks: at 25 Hz and
    25 fps, 1 plays in real time, 2 twice as fast); returns the number of frames."""
    import cv2

    if track.ticks == 0:
        raise ValueError("the run has no ticks: nothing to draw")
    r = VideoRenderer(track, setup, camera_uav)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, SIZE)
    if not writer.isOpened():
        raise OSError(f"{path}: OpenCV cannot write an mp4v video here")
    frames = 0
    try:
        for k in range(0, track.ticks, max(1, every)):
            writer.write(r.frame(k))
            frames += 1
    finally:
        writer.release()
    return frames
