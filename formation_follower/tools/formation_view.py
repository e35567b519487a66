"""``formation-view``: replay a run folder or a bag in the Rerun web viewer (or to .rrd, MP4).

A run folder's ``log.npz`` keeps no attitudes (cameras drawn level); a bag gives them and
the ``/diagnostics`` events. Also :class:`RunViewer`, the ``--view``, ``--rrd``, ``--video``
of ``formation-sim`` and ``formation-launch`` (docs/viewer.md).
"""

from __future__ import annotations

import argparse
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import yaml

from ..runners.processes import child_env
from ..sim.analysis.metrics import RunLog
from ..sim.scenario.load import Scenario
from ..sim.scenario.world import World, build_world
from ..viewer.bag import read_bag
from ..viewer.serve import INSTALL_HINT, ViewerUnavailableError, require_rerun
from ..viewer.track import (
    TrackBuilder,
    ViewSetup,
    ViewTrack,
    default_setup,
    setup_from_world,
    track_from_runlog,
)

PROG = "formation-view"
#: Seconds to wait for a viewer node to serve.
NODE_START_TIMEOUT = 60.0


def add_view_arguments(ap: argparse.ArgumentParser, video: bool = True) -> None:
    """``--view``, ``--port``, ``--view-speed``, ``--rrd`` (and ``--video``, ``--video-uav``)."""
    g = ap.add_argument_group("watching (docs/viewer.md)")
    g.add_argument("--view", action="store_true",
                   help="serve a live Rerun web viewer on 127.0.0.1 (the URL is printed); "
                        "after the run it serves until Ctrl-C")
    g.add_argument("--port", type=int, default=None, help="the web viewer's port "
                   "(default 9090 when free)")
    g.add_argument("--view-speed", type=float, default=1.0, metavar="X",
                   help="lockstep with --view: hold the run to X times real time (0: as "
                        "fast as it goes; default 1)")
    g.add_argument("--rrd", default=None, metavar="FILE", help="write a Rerun recording")
    if video:
        g.add_argument("--video", default=None, metavar="FILE.mp4",
                       help="render an MP4: the top view and one UAV's camera")
        g.add_argument("--video-uav", type=int, default=1, metavar="I",
                       help="whose camera the video shows (default 1)")


def wait_for_interrupt(prog: str, url: str) -> None:
    """Serve until Ctrl-C (SIGINT) or SIGTERM (also when the shell started us with SIGINT
    ignored, as it does for a background job)."""
    print(f"{prog}: serving the viewer at {url} until Ctrl-C", flush=True)
    stop: list[int] = []
    old = {sig: signal.signal(sig, lambda signum, frame: stop.append(signum))
           for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        while not stop:
            time.sleep(0.2)
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)


class ViewerProcess:
    """A ``viewer`` node in its own process on the run's domain (``nice -n 10``: no part of
    the control loops), for the ROS modes; its scene and log in ``folder``."""

    def __init__(self, scenario: Scenario, folder: Path, domain_id: int,
                 port: int | None = None, use_sim_time: bool = False) -> None:
        folder.mkdir(parents=True, exist_ok=True)
        size = scenario.formation.size
        scenario_file = folder / "scenario.yaml"
        scenario_file.write_text(yaml.safe_dump(scenario.to_dict(), sort_keys=False))
        self.url_file = folder / "url.txt"
        self.url_file.unlink(missing_ok=True)
        env, _ = child_env(domain_id, folder)
        argv = ["nice", "-n", "10", sys.executable, "-m", "formation_follower.nodes.viewer_node",
                "--ros-args", "-p", f"formationSize:={size}", "-p",
                f"scenario:={scenario_file}", "-p", f"url_file:={self.url_file}",
                "-p", f"use_sim_time:={'true' if use_sim_time else 'false'}"]
        if port:
            argv += ["-p", f"port:={port}"]
        self.log = folder / "viewer.log"
        with open(self.log, "w") as fh:
            self.proc = subprocess.Popen(argv, env=env, stdout=fh, stderr=subprocess.STDOUT,
                                         start_new_session=True)

    def url(self, timeout: float = NODE_START_TIMEOUT) -> str:
        """The URL, once the node serves (RuntimeError if it died or took too long)."""
        t0 = time.time()
        while time.time() - t0 < timeout:
            if self.url_file.exists() and self.url_file.read_text().strip():
                return self.url_file.read_text().strip()
            if self.proc.poll() is not None:
                break
            time.sleep(0.1)
        tail = self.log.read_text()[-1500:] if self.log.exists() else ""
        raise RuntimeError(f"the viewer node did not start (exit {self.proc.poll()}):\n{tail}")

    def stop(self) -> int | None:
        """SIGINT, then SIGKILL after 10 s; the exit status."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(10.0)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        return self.proc.returncode


class RunViewer:
    """What ``--view``, ``--rrd`` and ``--video`` add to a run of ``prog``.

    Lockstep: :attr:`on_tick` is the simulator's tick hook (a live session, a recording,
    the video's track). ROS modes: :meth:`start` starts a viewer node before the run;
    the recording and the video are made afterwards from the run's bag.
    """

    def __init__(self, prog: str, args: argparse.Namespace, scenario: Scenario, world: World,
                 title: str, mode: str) -> None:
        self.prog, self.scenario, self.world, self.mode = prog, scenario, world, mode
        self.view, self.rrd = bool(args.view), args.rrd
        self.video, self.video_uav = getattr(args, "video", None), getattr(args, "video_uav", 1)
        self.port, self.speed = args.port, args.view_speed
        self.setup = setup_from_world(world, title)
        self.session = self.tap = self.node = None
        self.builder: TrackBuilder | None = None
        if self.video and not 1 <= self.video_uav <= world.size:
            raise ValueError(f"--video-uav {self.video_uav}: must be 1..{world.size}")
        if (self.view or self.rrd) and not _have_rerun():
            print(f"{prog}: {INSTALL_HINT}", file=sys.stderr)
            self.view, self.rrd = False, None
        if mode == "lockstep":
            self._lockstep()

    def _lockstep(self) -> None:
        from ..viewer.session import ViewSession
        from ..viewer.stream import LockstepTap

        if self.view or self.rrd:
            self.session = ViewSession(self.setup, serve=self.view, port=self.port,
                                       rrd=self.rrd, seed=self.world.seed)
            if self.session.served:
                print(f"{self.prog}: viewer at {self.session.served.url}", flush=True)
            self.tap = self.session.tap(live=self.view, speed=self.speed)
        elif self.video:
            self.builder = TrackBuilder(self.world.size)
            self.tap = LockstepTap(self.builder)

    @property
    def on_tick(self):
        """The lockstep simulator's tick hook, or None."""
        return self.tap

    def start(self, out: Path, domain_id: int) -> None:
        """ROS modes: the viewer node, before the run."""
        if self.view and self.mode != "lockstep":
            self.node = ViewerProcess(self.scenario, out / "view", domain_id, self.port,
                                      use_sim_time=self.mode == "ros")
            print(f"{self.prog}: viewer at {self.node.url()}", flush=True)

    def finish(self, out: Path, log: RunLog) -> None:
        """After the run: the recording and the video; then, with ``--view``, serve until
        Ctrl-C."""
        try:
            if not (self.rrd or self.video or self.view):
                return
            track = self._track(out, log)
            if self.rrd and self.session is None:
                from ..viewer.session import ViewSession

                s = ViewSession(self.setup, rrd=self.rrd, seed=self.world.seed)
                s.replay(track)
                s.close()
            if self.rrd:
                print(f"{self.prog}: recording -> {self.rrd}")
            if self.video:
                from ..viewer.video import write_video

                n = write_video(self.video, track, self.setup, self.video_uav)
                print(f"{self.prog}: video of {n} frames -> {self.video}")
            if self.view:
                url = self.session.served.url if self.session else self.node.url()
                wait_for_interrupt(self.prog, url)
        finally:
            self.close()

    def _track(self, out: Path, log: RunLog) -> ViewTrack:
        if self.tap is not None:
            self.tap.finish()
            return self.tap.builder.track()
        bag = out / "run.mcap"
        if bag.exists():
            return read_bag(bag, _start_time(out)).track
        return track_from_runlog(log, (self.world.intrinsics.cx, self.world.intrinsics.cy))

    def close(self) -> None:
        """Stop the node, close the recording."""
        if self.node is not None:
            self.node.stop()
            self.node = None
        if self.session is not None:
            self.session.close()
            self.session = None


def _have_rerun() -> bool:
    try:
        require_rerun()
    except ViewerUnavailableError:
        return False
    return True


def _start_time(folder: Path) -> float | None:
    """A multiprocess run's t = 0 (wall clock) from its metrics.json, else None."""
    m = folder / "metrics.json"
    if not m.exists():
        return None
    return json.loads(m.read_text()).get("run", {}).get("start_time")


def load_run(source: Path) -> tuple[ViewTrack, ViewSetup, list]:
    """The track, scene and events of a run folder or a bag (see the module docstring)."""
    folder = source if source.is_dir() else source.parent
    metrics = folder / "metrics.json"
    world = None
    if metrics.exists():
        world = build_world(Scenario.from_dict(json.loads(metrics.read_text())["scenario"]))
    title = folder.name if source.is_dir() else source.stem
    if source.is_dir() and (source / "log.npz").exists():
        if world is None:
            raise FileNotFoundError(f"{metrics}: missing (the scene of the run)")
        log = RunLog.load(source / "log.npz")
        track = track_from_runlog(log, (world.intrinsics.cx, world.intrinsics.cy))
        setup = setup_from_world(world, title)
        return track, setup, []
    run = read_bag(source, _start_time(folder))
    if world is not None and world.size == run.size:
        setup = setup_from_world(world, title)
    else:
        setup = default_setup(run.size, run.intrinsics, title)
    return run.track, setup, run.events


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``formation-view``."""
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    ap.add_argument("source", help="a run folder (log.npz, metrics.json) or a bag (.mcap or a "
                    "rosbag2 folder)")
    ap.add_argument("--port", type=int, default=None, help="web viewer port (default 9090 "
                    "when free)")
    ap.add_argument("--rrd", default=None, metavar="FILE", help="write a Rerun recording "
                    "(and serve only with --view)")
    ap.add_argument("--view", action="store_true", help="with --rrd or --video: serve too")
    ap.add_argument("--video", default=None, metavar="FILE.mp4", help="render an MP4")
    ap.add_argument("--video-uav", type=int, default=1, metavar="I")
    args = ap.parse_args(argv)
    source = Path(args.source)
    try:
        if not source.exists():
            raise FileNotFoundError(f"{source}: no such run folder or bag")
        track, setup, events = load_run(source)
    except (FileNotFoundError, ValueError, KeyError) as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return 2
    if args.video:
        from ..viewer.video import write_video

        n = write_video(args.video, track, setup, args.video_uav)
        print(f"{PROG}: video of {n} frames -> {args.video}")
    serve = args.view or not (args.rrd or args.video)
    if not (serve or args.rrd):
        return 0
    try:
        from ..viewer.session import ViewSession

        session = ViewSession(setup, serve=serve, port=args.port, rrd=args.rrd)
    except ViewerUnavailableError:
        print(f"{PROG}: {INSTALL_HINT}", file=sys.stderr)
        return 2
    session.replay(track, events)
    session.flush()
    if args.rrd:
        print(f"{PROG}: recording -> {args.rrd}")
    if serve:
        print(f"{PROG}: {track.ticks} ticks of {setup.size} UAVs, {len(events)} "
              "diagnostic events", flush=True)
        wait_for_interrupt(PROG, session.served.url)
    session.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
