"""``formation-launch SCENARIO --out DIR``: the real nodes, one OS process per UAV, real time.


Writes the parameter files, starts one ``uav_stack`` per UAV (or K), the targets and the
recorder, waits for discovery and the wall-clock start time (t = 0, given to the target
node), runs ``duration`` s, stops every process and writes what ``formation-sim`` writes
plus the bag and the late ticks. ``--only LIST``: some processes here, the rest elsewhere
on the domain (without the recorder it joins; start those first). ``--sros2-policy FILE``:
the policy, nothing run. No child outlives the launcher. Docs: docs/running.md.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from ..core.params.specs import ParameterError
from ..runners.launch_plan import parse_only
from ..runners.multiprocess import PROG, LaunchError, run_members, run_multiprocess
from ..runners.processes import DEFAULT_EXECUTOR
from ..sim.analysis.metrics_airspace import run_metrics
from ..sim.analysis.metrics_io import write_metrics
from ..sim.scenario.checks import ScenarioError
from ..sim.scenario.load import Scenario, load_scenario
from ..sim.scenario.world import World, build_world
from .formation_sim import plots
from .formation_view import RunViewer, add_view_arguments

SUMMARY_KEYS = ("target_visible_any", "centroid_error_rms", "formation_error_rms",
                "min_separation")


def parser() -> argparse.ArgumentParser:
    """The command line of ``formation-launch``."""
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    ap.add_argument("scenario", help="scenario YAML (docs/running.md)")
    ap.add_argument("--out", default=None, help="output folder (required to run)")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                    help="dotted scenario key, e.g. formation.size=6 (repeatable)")
    ap.add_argument("--domain-id", type=int, default=None,
                    help="ROS_DOMAIN_ID of the processes, 0..101 (default: the "
                         "environment's, else derived from the pid)")
    ap.add_argument("--uavs-per-process", type=int, default=1, metavar="K",
                    help="UAVs per uav_stack process (default 1)")
    ap.add_argument("--startup-lead", type=float, default=None, metavar="S",
                    help="seconds from the launch to the scenario's t = 0")
    ap.add_argument("--only", default=None, metavar="LIST",
                    help="start only these processes: uav<i> (or uav<i>-<j>), target, "
                         "recorder, comma-separated; the rest run elsewhere on the same "
                         "domain. Without the recorder this launcher joins a run started "
                         "elsewhere and keeps its UAVs running until SIGINT / SIGTERM")
    ap.add_argument("--member-timeout", type=float, default=None, metavar="S",
                    help="with --only and no recorder: stop after S seconds at the latest")
    ap.add_argument("--executor", choices=("events", "single"), default=None,
                    help="the processes' rclpy executor (default: $FF_EXECUTOR, else "
                         f"{DEFAULT_EXECUTOR})")
    ap.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    ap.add_argument("--sros2-policy", type=Path, default=None, metavar="FILE",
                    help="write the SROS2 policy of this launch's processes (one enclave "
                         "each; docs/security.md) to FILE and exit without running")
    add_view_arguments(ap)
    return ap


def write_sros2_policy(path: Path, world: World, per_process: int) -> int:
    """``--sros2-policy FILE``: the policy of the processes this launch would start."""
    from ..runners.sros2_policy import write_policy

    write_policy(path, world, per_process)
    print(f"{PROG}: SROS2 policy of {world.size} UAVs, {per_process} per process -> {path}")
    return 0


def print_processes(processes: dict) -> None:
    """One line per process: exit code, CPU share of the run, peak RSS."""
    for name, p in processes.items():
        cpu, rss = p["run_cpu_percent"], p["peak_rss_mb"]
        print(f"  {name:10s} exit {p['exit_code']}, CPU "
              f"{'-' if cpu is None else f'{cpu:.0f}%'}, peak RSS "
              f"{'-' if rss is None else f'{rss:.0f} MB'}")


def join(args: argparse.Namespace, world: World, only: set[str]) -> int:
    """A member run: this launcher's UAV processes of a run started elsewhere."""
    try:
        info = run_members(world, Path(args.out), only, domain_id=args.domain_id,
                           uavs_per_process=args.uavs_per_process,
                           timeout=args.member_timeout, executor=args.executor)
    except ValueError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return 2
    print(f"{PROG}: member run of {', '.join(sorted(only))} ended -> {args.out}/member.json")
    print_processes(info["processes"])
    return 1 if info["died_early"] else 0


def launch(args: argparse.Namespace, scenario: Scenario, world: World,
           only: set[str] | None, viewer: RunViewer, title: str) -> int:
    """The whole run (with the recorder): metrics, log, plots, viewer outputs, a summary."""
    out = Path(args.out)

    def progress(t: float) -> None:
        if sys.stderr.isatty():
            print(f"\r{PROG}: {t:5.1f} / {world.duration:g} s", end="", file=sys.stderr)

    domain = args.domain_id
    if domain is None:  # as the children's (child_env): the viewer joins their domain
        domain = int(os.environ.get("ROS_DOMAIN_ID") or 1 + os.getpid() % 100)
    try:
        viewer.start(out, domain)
        log, info = run_multiprocess(world, out, domain_id=domain, progress=progress,
                                     uavs_per_process=args.uavs_per_process,
                                     startup_lead=args.startup_lead, only=only,
                                     executor=args.executor)
    except KeyboardInterrupt:
        viewer.close()
        print(f"\n{PROG}: interrupted", file=sys.stderr)
        return 130
    except LaunchError as e:
        viewer.close()
        print(f"\n{PROG}: {e}", file=sys.stderr)
        return 1
    except BaseException:
        viewer.close()
        raise
    if sys.stderr.isatty():
        print(file=sys.stderr)
    metrics = run_metrics(log, world)
    log.save(out / "log.npz")
    write_metrics(out / "metrics.json", metrics,
                  extra={"scenario": scenario.to_dict(), "run": info})
    if not args.no_plots:
        plots(log, world, out, title)
    print(f"{PROG}: {world.duration:g} s run in {info['wall_time']:.1f} s wall, "
          f"{len(info['processes'])} processes -> {out}/metrics.json")
    print_processes(info["processes"])
    print("  " + ", ".join(f"{k} {metrics[k]:.3g}" if isinstance(metrics[k], float) else
                           f"{k} {metrics[k]}" for k in SUMMARY_KEYS))
    viewer.finish(out, log)
    return 1 if info["died_early"] else 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``formation-launch``."""
    ap = parser()
    args = ap.parse_args(argv)
    if args.out is None and args.sros2_policy is None:
        ap.error("the following arguments are required: --out (unless --sros2-policy)")
    try:
        scenario = load_scenario(args.scenario, args.sets)
        world = build_world(scenario)
        title = (f"{Path(args.scenario).stem} ({world.uavs[0].params.law}, "
                 f"N={world.size}, multiprocess)")
        only = parse_only(args.only, world) if args.only is not None else None
        if args.uavs_per_process < 1:
            raise ValueError(f"--uavs-per-process {args.uavs_per_process}: must be >= 1")
        if args.domain_id is not None and not 0 <= args.domain_id <= 101:
            raise ValueError(f"--domain-id {args.domain_id}: must be in 0..101")
        viewer = RunViewer(PROG, args, scenario, world, title, "multiprocess")
    except (ScenarioError, ParameterError, FileNotFoundError, ValueError) as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return 2
    if args.sros2_policy is not None:
        return write_sros2_policy(args.sros2_policy, world, args.uavs_per_process)
    if only is not None and "recorder" not in only:
        return join(args, world, only)
    return launch(args, scenario, world, only, viewer, title)


if __name__ == "__main__":
    sys.exit(main())
