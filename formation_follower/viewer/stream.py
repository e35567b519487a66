"""A growing run streamed into a scene (:class:`SceneStream`), and the lockstep
simulator's tick hook that feeds it (:class:`LockstepTap`; it only reads the simulator,
so watching does not change the run).
"""
from __future__ import annotations

import math
import time

import numpy as np

from .camera_view import RenderedViews
from .events import EventWatch, ViewEvent
from .rerun_scene import RerunScene
from .track import ALIVE_TIMEOUT, DETECTION_TIMEOUT, TrackBuilder


class SceneStream:
    """Pushes the ticks a ``builder`` gains into a ``scene``, with the trails (``trail`` s,
    a point every ``trail_period`` s), a camera image every ``image_period`` s (on the
    ``rendered`` frames, if any) and the events that fall due."""

    def __init__(self, scene: RerunScene, builder: TrackBuilder, image_period: float = 1.0,
                 trail: float = 15.0, trail_period: float = 0.2,
                 rendered: RenderedViews | None = None) -> None:
        self.scene, self.builder = scene, builder
        self.image_period, self.trail, self.trail_period = image_period, trail, trail_period
        self.rendered = rendered
        self.watch = EventWatch(scene.setup)
        self.sent = 0
        self.next_image = 0.0
        self.next_trail = 0.0
        self.history: list[tuple[float, np.ndarray, np.ndarray]] = []  # trail samples
        self.prev = None
        self.events: list[ViewEvent] = []

    def push(self, extra_events: list[ViewEvent] = ()) -> int:
        """Send the builder's new ticks (and ``extra_events``, e.g. from ``/diagnostics``);
        returns how many ticks were sent."""
        chunk = self.builder.track(self.sent)
        self.sent += chunk.ticks
        return self.send_chunk(chunk, extra_events)

    def send_chunk(self, chunk, extra_events: list[ViewEvent] = ()) -> int:
        """Send ``chunk`` (the ticks after those sent before) as :meth:`push` does."""
        events = list(extra_events)
        if chunk.ticks:
            self.scene.send(chunk, self.prev)
            self._trails(chunk)
            self._images(chunk)
            events += self.watch.update(chunk)
            self.prev = chunk.rows(-1)
        if events:
            where = {} if self.prev is None else {
                j + 1: self.prev.positions[0, j] for j in range(self.prev.size)}
            self.scene.send_events(events, where)
            self.events += events
        return chunk.ticks

    def _trails(self, chunk) -> None:
        t_out, strips, colours = [], [], []
        for k in range(chunk.ticks):
            t = float(chunk.t[k])
            if t + 1e-9 < self.next_trail:
                continue
            self.next_trail = t + self.trail_period
            self.history.append((t, chunk.positions[k], chunk.alive[k]))
            while self.history and self.history[0][0] < t - self.trail:
                self.history.pop(0)
            pos = np.array([h[1] for h in self.history])
            alive = np.array([h[2] for h in self.history])
            tick = []
            for j in range(chunk.size):
                p = pos[alive[:, j], j]
                if len(p) >= 2:
                    tick.append(p)
                    colours.append(self.scene.colours[j])
            t_out.append(t)
            strips.append(tick)
        if t_out:
            self.scene.send_strips("world/trails", np.array(t_out), strips, colours, radius=0.04)

    def _images(self, chunk) -> None:
        due = []
        for k in range(chunk.ticks):
            if chunk.t[k] + 1e-9 >= self.next_image:
                self.next_image = float(chunk.t[k]) + self.image_period
                due.append(k)
        for j in range(chunk.size):
            ks = [k for k in due if chunk.alive[k, j]]
            if not ks:
                continue
            images = [self.scene.draw_image(chunk, k, j, self._background(chunk, k, j))
                      for k in ks]
            self.scene.send_images(chunk.t[ks], j, images)

    def _background(self, chunk, k: int, j: int):
        if self.rendered is None:
            return None
        others = [chunk.positions[k, i] for i in range(chunk.size) if i != j
                  and chunk.alive[k, i]]
        return self.rendered.frame(j, chunk.positions[k, j], chunk.quats[k, j],
                                   chunk.target[k], others)


class LockstepTap:
    """The lockstep simulator's ``on_tick`` hook: one track row per follower tick.

    Reads, at tick ``t``, each agent's newest odometry (position, attitude; live while
    at most :data:`~.track.ALIVE_TIMEOUT` old), the newest detection delivered (in use
    for :data:`~.track.DETECTION_TIMEOUT`), and the estimate and avoidance flag its
    follower recorded at this tick.

    Parameters
    ----------
    builder : TrackBuilder
        Where the rows go.
    stream : SceneStream, optional
        Pushes them to a scene (None: only collect, e.g. for a video).
    live : bool
        True: the run is held to ``speed`` x real time (0: as fast as it goes) and pushed
        every ``push_period`` wall seconds (someone is watching); False: pushed every
        ``chunk`` ticks (a recording).
    """

    def __init__(self, builder: TrackBuilder, stream: SceneStream | None = None,
                 live: bool = False, speed: float = 1.0, push_period: float = 0.1,
                 chunk: int = 500) -> None:
        self.builder = builder
        self.stream, self.live, self.speed = stream, live and stream is not None, speed
        self.push_period, self.chunk = push_period, chunk
        self.wall0: float | None = None
        self.last_push = 0.0

    def __call__(self, t: float, sim) -> None:
        nan3 = (math.nan,) * 3
        pos, quat, alive, px, est, avoided = [], [], [], [], [], []
        streams = sim.recorder.streams
        for a in sim.agents:
            if a.last_odometry is not None:
                p, q, stamp = a.last_odometry
                pos.append(p)
                quat.append(q)
                alive.append(t - stamp <= ALIVE_TIMEOUT + 1e-9)
            else:
                pos.append(nan3)
                quat.append((0.0, 0.0, 0.0, 1.0))
                alive.append(False)
            det = streams.get(("detection", a.index))
            px.append(det[-1][1:3] if det and t - det[-1][0] <= DETECTION_TIMEOUT + 1e-9
                      else (math.nan, math.nan))
            e = streams.get(("estimate", a.index))
            est.append(e[-1][1:4] if e and abs(e[-1][0] - t) < 1e-6 else nan3)
            av = streams.get(("avoided", a.index))
            avoided.append(bool(av) and abs(av[-1][0] - t) < 1e-6)
        first = sim.target_pos[0]  # the first formation's target
        target = first if first is not None else nan3
        self.builder.add(t, target, pos, quat, alive, px, est, avoided)
        if self.live:
            self._pace(t)
        elif self.stream is not None and len(self.builder) - self.stream.sent >= self.chunk:
            self.stream.push()

    def _pace(self, t: float) -> None:
        now = time.perf_counter()
        if self.wall0 is None:
            self.wall0 = now - (t / self.speed if self.speed > 0 else 0.0)
        if self.speed > 0:
            ahead = self.wall0 + t / self.speed - now
            if ahead > 0:
                time.sleep(ahead)
                now += ahead
        if now - self.last_push >= self.push_period:
            self.last_push = now
            self.stream.push()

    def finish(self) -> None:
        """Push what is left."""
        if self.stream is not None:
            self.stream.push()
