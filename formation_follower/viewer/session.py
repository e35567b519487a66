"""One viewing of a run: the recording (served, a ``.rrd``, or both), its scene and the
stream that feeds it."""

from __future__ import annotations

from pathlib import Path

from .blueprint import make_blueprint
from .camera_view import RenderedViews
from .events import ViewEvent
from .rerun_scene import RerunScene
from .scene_geometry import scene_extent
from .serve import Served, open_recording
from .stream import LockstepTap, SceneStream
from .track import TrackBuilder, ViewSetup, ViewTrack

#: Ticks sent per chunk when a whole track is replayed.
REPLAY_CHUNK = 500


class ViewSession:
    """A recording of one run of ``setup``, served and/or written to ``rrd``; a camera image
    every ``image_period`` s; the ground over ``extent`` (x0, x1, y0, y1) m (default: the
    target's path with a margin)."""

    def __init__(self, setup: ViewSetup, *, serve: bool = False, port: int | None = None,
                 rrd: str | Path | None = None, image_period: float = 1.0, seed: int = 0,
                 extent: tuple[float, float, float, float] | None = None) -> None:
        self.setup = setup
        self.rec, self.served = open_recording(setup.title, serve=serve, port=port, rrd=rrd,
                                               blueprint=make_blueprint(setup))
        self.served: Served | None
        self.scene = RerunScene(self.rec, setup)
        self.scene.log_static(extent or scene_extent(setup))
        self.builder = TrackBuilder(setup.size)
        rendered = RenderedViews(setup.cameras, seed) if setup.render else None
        self.stream = SceneStream(self.scene, self.builder, image_period, rendered=rendered)

    def tap(self, live: bool = True, speed: float = 1.0) -> LockstepTap:
        """The lockstep simulator's tick hook (see :class:`~.stream.LockstepTap`)."""
        return LockstepTap(self.builder, self.stream, live, speed)

    def replay(self, track: ViewTrack, events: list[ViewEvent] = ()) -> None:
        """Send a whole track (a finished run), in chunks, and ``events`` besides."""
        for k0 in range(0, max(track.ticks, 1), REPLAY_CHUNK):
            self.stream.send_chunk(track.rows(k0, k0 + REPLAY_CHUNK),
                                   list(events) if k0 == 0 else [])

    def flush(self) -> None:
        """Everything logged reaches the sinks."""
        self.rec.flush()

    def close(self) -> None:
        """Flush and close the sinks (the ``.rrd`` file is complete; the server stops)."""
        self.rec.flush()
        self.rec.disconnect()
