"""``formation-sim``: run a scenario (lockstep, ros or multiprocess) and write its metrics.

Writes ``DIR/metrics.json``, the plots, ``DIR/log.npz`` and in the ROS modes the bag
(``DIR/run.mcap``). A wrong scenario is refused before anything runs, one line naming the
key (exit status 2). ``--view``, ``--rrd``, ``--video``: docs/viewer.md.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from ..core.params.specs import ParameterError
from ..sim.analysis.metrics_airspace import formation_log, run_metrics
from ..sim.analysis.metrics_io import write_metrics
from ..sim.scenario.checks import ScenarioError
from ..sim.scenario.load import load_scenario
from ..sim.scenario.world import build_world
from .formation_view import RunViewer, add_view_arguments

MODES = ("lockstep", "ros", "multiprocess")


class Progress:
    """A one-line progress bar on stderr; silent when stderr is not a terminal.

    Parameters
    ----------
    total : float
        Simulated seconds of the run.
    stream : file, optional
        Where to draw (stderr).
    min_wall : float
        Nothing is drawn during the first ``min_wall`` wall seconds (short runs stay quiet).
    """

    def __init__(self, total: float, stream=None, min_wall: float = 2.0) -> None:
        self.total = total
        self.stream = stream or sys.stderr
        self.enabled = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = time.perf_counter()
        self.min_wall = min_wall
        self.drawn = False

    def __call__(self, t: float) -> None:
        if not self.enabled:
            return
        wall = time.perf_counter() - self.t0
        if wall < self.min_wall:
            return
        frac = min(1.0, t / self.total) if self.total > 0 else 1.0
        n = int(30 * frac)
        eta = wall / frac - wall if frac > 0 else 0.0
        self.stream.write(f"\r[{'#' * n}{'.' * (30 - n)}] {self.describe(t, wall, eta)} ")
        self.stream.flush()
        self.drawn = True

    def describe(self, t: float, wall: float, eta: float) -> str:
        """The text after the bar: progress ``t`` of :attr:`total`, wall and remaining s."""
        return f"{t:6.1f}/{self.total:.0f} s sim, {wall:5.1f} s wall, eta {eta:4.0f} s"

    def close(self) -> None:
        """End the line."""
        if self.drawn:
            self.stream.write("\n")
            self.stream.flush()


def run_scenario(scenario, out: Path, mode: str = "lockstep", progress=None,
                 domain_id: int | None = None, on_tick=None):
    """Run ``scenario`` in ``mode``; return (metrics dict, RunLog, extra info).

    ``on_tick``: lockstep only, the simulator's tick hook (the viewer's).
    """
    world = build_world(scenario)
    info: dict = {"mode": mode}
    if mode == "lockstep":
        if world.camera.render:
            from ..runners.rendered import RenderedLockstepSim

            log = RenderedLockstepSim(world).run(progress, on_tick)
        else:
            from ..runners.lockstep import LockstepSim

            log = LockstepSim(world).run(progress, on_tick)
    elif mode == "ros":
        from ..runners.inprocess import InProcessRun

        run = InProcessRun(world, out_dir=out, domain_id=domain_id)
        try:
            log = run.run(progress)
        finally:
            bag = run.close()
        info["bag"] = str(bag) if bag else None
        info["callbacks"] = run.callbacks
    elif mode == "multiprocess":
        from ..runners.multiprocess import run_multiprocess

        log, mp_info = run_multiprocess(world, out, domain_id=domain_id, progress=progress)
        info.update(mp_info)
    else:
        raise ValueError(f"--mode {mode!r}: must be one of {', '.join(MODES)}")
    return run_metrics(log, world), log, info


def plots(log, world, out: Path, title: str) -> None:
    """The PNG plots of a run into ``out`` (of several formations: one folder each)."""
    from ..sim.analysis.plots import write_plots

    if log.groups is None:
        write_plots(log, out, title=title)
        return
    for k, g in enumerate(world.groups):
        write_plots(formation_log(log, k), out / g.prefix, title=f"{title}, {g.prefix}")


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``formation-sim``."""
    ap = argparse.ArgumentParser(prog="formation-sim", description=__doc__.splitlines()[0])
    ap.add_argument("scenario", help="scenario YAML (docs/running.md)")
    ap.add_argument("--out", required=True, help="output folder")
    ap.add_argument("--mode", default="lockstep", choices=MODES)
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                    help="dotted scenario key, e.g. formation.size=6 (repeatable)")
    ap.add_argument("--domain-id", type=int, default=None,
                    help="ROS_DOMAIN_ID for the ROS modes (0..101)")
    ap.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    add_view_arguments(ap)
    args = ap.parse_args(argv)
    try:
        scenario = load_scenario(args.scenario, args.sets)
        world = build_world(scenario)  # validates the follower file and overrides first
        law = world.uavs[0].params.law
        title = f"{Path(args.scenario).stem} ({law}, N={world.size})"
        viewer = RunViewer("formation-sim", args, scenario, world, title, args.mode)
    except (ScenarioError, ParameterError, FileNotFoundError, ValueError) as e:
        print(f"formation-sim: {e}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    domain = args.domain_id
    if domain is None and args.mode != "lockstep":
        domain = int(os.environ.get("ROS_DOMAIN_ID", 1 + os.getpid() % 100))
    bar = Progress(scenario.duration)
    try:
        viewer.start(out, domain)
        metrics, log, info = run_scenario(scenario, out, args.mode, bar, domain,
                                          viewer.on_tick)
    except KeyboardInterrupt:
        bar.close()
        viewer.close()
        print("formation-sim: interrupted", file=sys.stderr)
        return 130
    except BaseException:
        viewer.close()
        raise
    finally:
        bar.close()
    log.save(out / "log.npz")
    write_metrics(out / "metrics.json", metrics,
                  extra={"scenario": scenario.to_dict(), "run": info})
    if not args.no_plots:
        plots(log, world, out, title)
    print(f"formation-sim: {args.mode} run of {scenario.duration:g} s in "
          f"{metrics['wall_time']:.1f} s wall -> {out}/metrics.json")
    keys = ("target_visible_any", "centroid_error_rms", "formation_error_rms", "min_separation")
    print("  " + ", ".join(f"{k} {metrics[k]:.3g}" if isinstance(metrics[k], float) else
                           f"{k} {metrics[k]}" for k in keys))
    viewer.finish(out, log)
    return 0


if __name__ == "__main__":
    sys.exit(main())
