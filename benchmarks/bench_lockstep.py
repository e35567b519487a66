#!/usr/bin/env python3
"""Benchmark the lockstep simulator: simulated seconds per wall second against N.

The thesis scenario (config/scenarios/default.yaml: mixing law, 60 s, the target out
and back) with ``formation.size=N``. By default the series uses the better-conditioned
choices of docs/research/results.md section 3 (``follower.overrides.yawRule=formation_centre``,
``follower.overrides.idealTarget=formation_centre``), so the ring holds its shape at
every N; ``--default-n`` adds rows with the scenario's own settings (neighbours_midpoint,
optical_axis). Each case runs ``--repeat`` times in this process; the table gives the
median wall time of ``LockstepSim.run`` (the build of the models is timed apart), the
real-time factor (simulated / wall seconds), the median CPU time of the process (less
sensitive to other jobs on the machine), the cost relative to N = 12 of the same
settings (linear growth would be N / 12), the cost per UAV and simulated second, and how
many MPC solves needed the active-set QP (a plan that violated a limit).

Usage::

    python benchmarks/bench_lockstep.py [--sizes 3,6,12,24,48,96] [--duration 60]
                                     [--repeat 3] [--default-n 12] [--json] [--write]
    python benchmarks/bench_lockstep.py --breakdown 12

``--breakdown N`` times the parts of one run (trackers, cameras, followers, delivery, log).

``--write`` puts the table into docs/research/results.md (block ``performance_lockstep`` of
section 9; not with ``--breakdown``). ``FF_PACKAGE_ROOT=DIR`` times the package of an
unpacked older tree.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: FF_PACKAGE_ROOT=DIR times formation_follower from DIR (an unpacked ``git archive`` of
#: an older commit, for before/after numbers); the scenario stays ROOT's.
sys.path.insert(0, os.environ.get("FF_PACKAGE_ROOT") or str(ROOT))

from formation_follower.runners.lockstep import LockstepSim  # noqa: E402
from formation_follower.sim.scenario.load import load_scenario  # noqa: E402
from formation_follower.sim.scenario.world import build_world  # noqa: E402

SCENARIO = ROOT / "config" / "scenarios" / "default.yaml"
CENTRE = ("follower.overrides.yawRule=formation_centre",
          "follower.overrides.idealTarget=formation_centre")
SETTINGS = {"formation_centre": CENTRE, "default": ()}
HEADING = ("## 9. Performance: control step and lockstep (`benchmarks/bench_core.py`, "
           "`benchmarks/bench_lockstep.py`)")


def run_case(n: int, duration: float, settings: str, repeat: int,
             extra_sets: tuple[str, ...] = ()) -> dict:
    """Median timings of ``repeat`` runs of the scenario with N = ``n``."""
    sets = [f"formation.size={n}", f"duration={duration:g}", *extra_sets, *SETTINGS[settings]]
    walls, cpus, builds, qp, solves = [], [], [], 0, 0
    metrics = {}
    for _ in range(repeat):
        sc = load_scenario(SCENARIO, sets)
        t0 = time.perf_counter()
        sim = LockstepSim(build_world(sc))
        t1 = time.perf_counter()
        c1 = time.process_time()
        log = sim.run()
        t2 = time.perf_counter()
        cpus.append(time.process_time() - c1)
        builds.append(t1 - t0)
        walls.append(t2 - t1)
        # the tracker batch (``batch`` in older trees; none in the oldest)
        batch = getattr(sim, "trackers", getattr(sim, "batch", None))
        qp = getattr(batch, "constrained", -1)
        solves = getattr(batch, "solves", -1)
        metrics = {"min_separation": float(_min_separation(log)), "sim_time": log.sim_time}
    wall = statistics.median(walls)
    return {"settings": settings, "n": n, "duration": duration, "repeat": repeat,
            "wall_s": wall, "wall_min_s": min(walls), "walls_s": walls,
            "cpu_s": statistics.median(cpus),
            "build_s": statistics.median(builds), "realtime": duration / wall,
            "us_per_uav_second": 1e6 * wall / (n * duration), "qp_solves": qp,
            "mpc_solves": solves, **metrics}


def _min_separation(log) -> float:
    from formation_follower.sim.analysis.metrics import compute_metrics

    return compute_metrics(log)["min_separation"]


def table(rows: list[dict]) -> str:
    """The markdown table of ``rows`` (cost ratio against N = 12 of the same settings)."""
    ref = {r["settings"]: r["wall_s"] for r in rows if r["n"] == 12}
    out = ["| settings | N | wall s (median) | wall s (min) | CPU s (median) | sim / wall "
           "| cost / cost(N=12) | us per UAV and sim s | MPC solves with the QP | build s |",
           "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for r in rows:
        ratio = r["wall_s"] / ref[r["settings"]] if r["settings"] in ref else float("nan")
        qp = (f"{r['qp_solves']} of {r['mpc_solves']}" if r["qp_solves"] >= 0 else "n/a")
        out.append(f"| {r['settings']} | {r['n']} | {r['wall_s']:.3f} | {r['wall_min_s']:.3f} "
                   f"| {r['cpu_s']:.3f} | {r['realtime']:.1f} | {ratio:.2f} "
                   f"| {r['us_per_uav_second']:.0f} | {qp} | {r['build_s']:.3f} |")
    return "\n".join(out)


#: (label, class path, method): the parts of a lockstep run timed by ``--breakdown``
PARTS = (
    ("trackers (TrackerBatch.tick, 100 Hz)", "formation_follower.sim.vehicle.tracker.TrackerBatch",
     "tick"),
    ("  of it: active-set QPs (PointMassMPC.solve_constrained)",
     "formation_follower.sim.vehicle.mpc."
     "PointMassMPC", "solve_constrained"),
    ("cameras (LockstepSim._camera_tick)", "formation_follower.runners.lockstep.LockstepSim",
     "_camera_tick"),
    ("followers (LockstepSim._follower_tick)", "formation_follower.runners.lockstep.LockstepSim",
     "_follower_tick"),
    ("  of it: InputBuffer.assemble", "formation_follower.core.inputs.InputBuffer", "assemble"),
    ("  of it: FollowerCore.step", "formation_follower.core.follower.FollowerCore", "step"),
    ("odometry delivery (_deliver_odometry)", "formation_follower.runners.lockstep.LockstepSim",
     "_deliver_odometry"),
    ("message delivery (_deliver)", "formation_follower.runners.lockstep.LockstepSim", "_deliver"),
    ("target (World.target_at)", "formation_follower.sim.scenario.world.World", "target_at"),
    ("log (StreamRecorder.to_runlog)", "formation_follower.sim.analysis.recording.StreamRecorder",
     "to_runlog"),
)


def breakdown(n: int, duration: float) -> tuple[str, dict]:
    """Where a lockstep run of the scenario's own settings spends its time.

    Each part of ``PARTS`` is wrapped by a timer (a little time per call added, so the
    total is a little above an unwrapped run); "rest" is the loop itself.
    """
    import importlib

    acc: dict[str, list] = {}
    saved = []
    for label, path, name in PARTS:
        mod, cls_name = path.rsplit(".", 1)
        cls = getattr(importlib.import_module(mod), cls_name)
        f = cls.__dict__[name]
        saved.append((cls, name, f))

        def timed(*a, _f=f, _label=label, **k):
            t0 = time.perf_counter()
            try:
                return _f(*a, **k)
            finally:
                e = acc.setdefault(_label, [0, 0.0])
                e[0] += 1
                e[1] += time.perf_counter() - t0
        setattr(cls, name, timed)
    sc = load_scenario(SCENARIO, [f"formation.size={n}", f"duration={duration:g}"])
    sim = LockstepSim(build_world(sc))
    try:
        t0 = time.perf_counter()
        sim.run()
        wall = time.perf_counter() - t0
    finally:
        for cls, name, f in saved:
            setattr(cls, name, f)
    rows = ["| part | s | share | calls | us per call |", "| --- | ---: | ---: | ---: | ---: |"]
    top = 0.0
    for label in dict.fromkeys(p[0] for p in PARTS):
        calls, sec = acc.get(label, (0, 0.0))
        if not calls:
            continue
        if not label.startswith(" "):
            top += sec
        rows.append(f"| {label} | {sec:.3f} | {100 * sec / wall:.0f} % | {calls} "
                    f"| {1e6 * sec / calls:.1f} |")
    rows.append(f"| rest (the loop, its bookkeeping) | {wall - top:.3f} "
                f"| {100 * (wall - top) / wall:.0f} % | | |")
    rows.append(f"| **whole run (timed parts)** | {wall:.3f} | 100 % | | |")
    return "\n".join(rows), {"wall_s": wall, "parts": acc}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="3,6,12,24,48,96", help="comma-separated N")
    ap.add_argument("--duration", type=float, default=60.0, help="simulated seconds")
    ap.add_argument("--repeat", type=int, default=3, help="runs per case (median)")
    ap.add_argument("--default-n", default="12",
                    help="comma-separated N also run with the scenario's own settings "
                         "('' for none)")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    ap.add_argument("--write", action="store_true",
                    help="put the table into docs/research/results.md (section 9)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="more scenario settings for every case, e.g. "
                         "follower.file=thesis_mixing.yaml (the law as printed, for old trees)")
    ap.add_argument("--breakdown", type=int, default=0, metavar="N",
                    help="only time the parts of one run with N UAVs (the scenario's own "
                         "settings)")
    args = ap.parse_args(argv)
    if args.breakdown:
        text, data = breakdown(args.breakdown, args.duration)
        if args.json:
            print(json.dumps(data, indent=2, default=list))
            return 0
        load = os.getloadavg()[0]
        text = (f"`python benchmarks/bench_lockstep.py --breakdown {args.breakdown} --duration "
                f"{args.duration:g}` ({time.strftime('%Y-%m-%d %H:%M')}, load average "
                f"{load:.2f}):\n\n{text}")
        print(text)
        return 0
    sizes = [int(x) for x in args.sizes.split(",") if x]
    extra = [int(x) for x in args.default_n.split(",") if x]
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    rows = []
    for settings, ns in (("formation_centre", sizes), ("default", extra)):
        for n in ns:
            r = run_case(n, args.duration, settings, args.repeat, tuple(args.set))
            rows.append(r)
            print(f"{settings:17s} N={n:3d}  {r['wall_s']:7.3f} s  {r['realtime']:7.1f} x  "
                  f"CPU {r['cpu_s']:7.3f} s  QP {r['qp_solves']}", file=sys.stderr, flush=True)
    load1 = os.getloadavg()
    if args.json:
        print(json.dumps({"rows": rows, "load_before": load0, "load_after": load1}, indent=2))
        return 0
    cmd = ("python benchmarks/bench_lockstep.py --sizes " + args.sizes + f" --duration "
           f"{args.duration:g} --repeat {args.repeat} --default-n '{args.default_n}'")
    text = (f"`{cmd}` ({time.strftime('%Y-%m-%d %H:%M')}, {os.cpu_count()} cores, "
            f"{platform.processor() or platform.machine()}, Python "
            f"{platform.python_version()}; load average {load0[0]:.2f} before, "
            f"{load1[0]:.2f} after; {time.perf_counter() - t0:.0f} s):\n\n" + table(rows))
    print(text)
    if args.write:
        from formation_follower.tools.docs import read_section, update_section

        results = ROOT / "docs" / "research" / "results.md"
        if read_section(results, "performance_lockstep") is None:  # no section 9 yet
            block = (f"<!-- section: performance_lockstep -->\n{text}\n"
                     "<!-- /section: performance_lockstep -->")
            update_section(results, "performance", block, HEADING)
        else:
            update_section(results, "performance_lockstep", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
