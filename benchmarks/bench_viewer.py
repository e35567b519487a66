#!/usr/bin/env python3
"""What watching costs: a recording of a lockstep run, and a viewer beside a real-time
multi-process run.

    python benchmarks/bench_viewer.py rrd [--size 12] [--duration 60] [--repeat 3]
    python benchmarks/bench_viewer.py view [--size 12] [--per-process 2] [--duration 30]
                                          [--repeat 2]
    valgrind --tool=callgrind --callgrind-out-file=/dev/null \
        python benchmarks/bench_viewer.py rrd --case plain|rrd|setup --duration 20

``rrd``: the thesis scenario (``config/scenarios/default.yaml``, ``formation.size=N``) in
lockstep, plain and with the ``--rrd`` recording (the tick hook, the scene sent in
columns, the file written), alternating, ``--repeat`` times each, in this process. The
real-time factor is simulated seconds over the wall seconds of run + recording (the
recording's one-time setup, mostly importing Rerun, is given apart); CPU seconds (of
every thread of the process) are less sensitive to other jobs on the machine.

``view``: the same scenario through ``run_multiprocess`` (K UAVs per process, real time),
without and with the ``viewer`` node beside it (what ``--view`` starts: its own process,
``nice -n 10``, sensor-data subscriptions), alternating. Late ticks as
``benchmarks/bench_multiprocess.py`` counts them (more than 5 ms after the 25 Hz
lattice, or missing); the viewer's CPU over the run.

Side by side in one invocation: on a shared machine compare rows of one run of this
script, not with other days' numbers. ``--case`` runs one case alone, for an instruction
count that no other job changes (valgrind's callgrind; ``setup`` is the recording's
setup and close without a run, to subtract from ``rrd``).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import benchutil  # noqa: E402

from formation_follower.runners.lockstep import LockstepSim  # noqa: E402
from formation_follower.runners.processes import proc_cpu_seconds  # noqa: E402
from formation_follower.sim.scenario.load import load_scenario  # noqa: E402
from formation_follower.sim.scenario.world import build_world  # noqa: E402
from formation_follower.tools.launch import run_multiprocess  # noqa: E402

SCENARIO = benchutil.ROOT / "config" / "scenarios" / "default.yaml"


def lockstep_once(world, rrd: Path | None) -> dict:
    """One lockstep run, with a recording to ``rrd`` or without; wall and CPU seconds."""
    from formation_follower.viewer.session import ViewSession
    from formation_follower.viewer.track import setup_from_world

    setup_s = 0.0
    tap = session = None
    if rrd is not None:
        t0 = time.perf_counter()
        session = ViewSession(setup_from_world(world, "bench"), rrd=rrd)
        tap = session.tap(live=False)
        setup_s = time.perf_counter() - t0
    wall0, cpu0 = time.perf_counter(), time.process_time()
    LockstepSim(world).run(on_tick=tap)
    if session is not None:
        tap.finish()
        session.close()
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    return {"wall": wall, "cpu": cpu, "setup": setup_s,
            "bytes": rrd.stat().st_size if rrd is not None else 0}


def one_case(args) -> None:
    """One case alone (for callgrind): ``plain``, ``rrd``, or ``setup`` (the recording
    opened and closed, no run)."""
    sc = load_scenario(SCENARIO, [f"formation.size={args.size}", f"duration={args.duration:g}"])
    rrd = Path(tempfile.mkdtemp(prefix="ff_bench_viewer_")) / "run.rrd"
    if args.case == "setup":
        from formation_follower.viewer.session import ViewSession
        from formation_follower.viewer.track import setup_from_world

        ViewSession(setup_from_world(build_world(sc), "bench"), rrd=rrd).close()
        return
    lockstep_once(build_world(sc), rrd if args.case == "rrd" else None)


def bench_rrd(args) -> None:
    from formation_follower.viewer.serve import require_rerun

    if args.case:
        one_case(args)
        return
    require_rerun()  # imported once, before the timings
    sc = load_scenario(SCENARIO, [f"formation.size={args.size}", f"duration={args.duration:g}"])
    work = Path(tempfile.mkdtemp(prefix="ff_bench_viewer_"))
    before = benchutil.load()
    rows: dict[str, list[dict]] = {"plain": [], "--rrd": []}
    for rep in range(args.repeat):
        for kind in rows:
            rrd = work / f"run{rep}.rrd" if kind == "--rrd" else None
            rows[kind].append(lockstep_once(build_world(sc), rrd))
            r = rows[kind][-1]
            print(f"{kind:6s} rep {rep}: wall {r['wall']:.2f} s, CPU {r['cpu']:.2f} s",
                  flush=True)
    after = benchutil.load()
    med = {k: {f: statistics.median(r[f] for r in v) for f in ("wall", "cpu", "setup", "bytes")}
           for k, v in rows.items()}
    f = benchutil.fmt
    table = [[k, args.size, f(m["wall"], 2), f(min(r["wall"] for r in rows[k]), 2),
              f(m["cpu"], 2), f(args.duration / m["wall"], 1), f(args.duration / m["cpu"], 1),
              f(m["setup"], 2) if k == "--rrd" else "-",
              f(m["bytes"] / 1e6, 1) if k == "--rrd" else "-"] for k, m in med.items()]
    print(f"\n`python benchmarks/bench_viewer.py rrd --size {args.size} --duration "
          f"{args.duration:g} --repeat {args.repeat}` ({benchutil.stamp()}; "
          f"{benchutil.load_text(before, after)}):\n")
    print(benchutil.md_table(["run", "N", "wall s (median)", "wall s (min)", "CPU s (median)",
                              "sim / wall", "sim / CPU", "recording setup s", "rrd MB"],
                             table))
    ratio = med["--rrd"]["cpu"] / med["plain"]["cpu"]
    print(f"\nrecording cost: {ratio:.2f} x the plain run's CPU")


def multiprocess_once(sc, k: int, view: bool, out: Path, domain: int) -> dict:
    from formation_follower.tools.formation_view import ViewerProcess

    world = build_world(sc)
    node = ViewerProcess(sc, out / "view", domain) if view else None
    try:
        if node is not None:
            node.url()
            cpu0 = proc_cpu_seconds(node.proc.pid)
            wall0 = time.time()
        log, info = run_multiprocess(world, out, domain_id=domain, uavs_per_process=k)
        viewer_cpu = None
        if node is not None:
            viewer_cpu = 100.0 * (proc_cpu_seconds(node.proc.pid) - cpu0) / (time.time() -
                                                                               wall0)
    finally:
        if node is not None:
            node.stop()
    ts = info["tick_summary"]
    procs = info["processes"]
    total = sum(p["run_cpu_percent"] or 0.0 for p in procs.values())
    return {"late": ts["late"], "due": ts["due"], "late_fraction": ts["late_fraction"],
            "p99": ts["lateness_p99_ms_max"], "total_cpu": total, "viewer_cpu": viewer_cpu,
            "died": info["died_early"]}


def bench_view(args) -> None:
    sc = load_scenario(SCENARIO, [f"formation.size={args.size}", f"duration={args.duration:g}"])
    work = Path(tempfile.mkdtemp(prefix="ff_bench_viewer_mp_"))
    rows = []
    for rep in range(args.repeat):
        for view in (False, True):
            domain = args.domain_id if args.domain_id is not None else benchutil.free_domain()
            before = benchutil.load()
            r = multiprocess_once(sc, args.per_process, view, work / f"{rep}_{view}", domain)
            r.update(view=view, rep=rep, load=benchutil.load_text(before, benchutil.load()))
            rows.append(r)
            print(f"{'with' if view else 'without'} viewer, rep {rep}: late "
                  f"{r['late']}/{r['due']} ({100 * r['late_fraction']:.2f} %), viewer CPU "
                  f"{benchutil.fmt(r['viewer_cpu'], 0)} %, {r['load']}", flush=True)
    f = benchutil.fmt
    print(f"\n`python benchmarks/bench_viewer.py view --size {args.size} --per-process "
          f"{args.per_process} --duration {args.duration:g} --repeat {args.repeat}` "
          f"({benchutil.stamp()}):\n")
    print(benchutil.md_table(
        ["viewer", "rep", "late ticks", "late %", "p99 late ms", "UAVs + target + recorder "
         "CPU %", "viewer CPU %", "died", "load 1 min"],
        [["on" if r["view"] else "off", r["rep"], f"{r['late']}/{r['due']}",
          f(100 * r["late_fraction"], 2), f(r["p99"], 1), f(r["total_cpu"], 0),
          f(r["viewer_cpu"], 0), ",".join(r["died"]) or "-", r["load"]] for r in rows]))
    for view in (False, True):
        fr = [r["late_fraction"] for r in rows if r["view"] == view]
        print(f"\n{'with' if view else 'without'} the viewer: late ticks "
              f"{', '.join(f'{100 * x:.2f} %' for x in fr)}", end="")
    print()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=("rrd", "view"))
    ap.add_argument("--size", type=int, default=12)
    ap.add_argument("--per-process", type=int, default=2)
    ap.add_argument("--duration", type=float, default=None,
                    help="simulated seconds (rrd: 60, view: 30)")
    ap.add_argument("--repeat", type=int, default=None, help="runs of each (rrd: 3, view: 2)")
    ap.add_argument("--domain-id", type=int, default=None)
    ap.add_argument("--case", choices=("plain", "rrd", "setup"), default=None,
                    help="rrd: run one case alone (for an instruction count)")
    args = ap.parse_args()
    if args.what == "rrd":
        args.duration, args.repeat = args.duration or 60.0, args.repeat or 3
        bench_rrd(args)
    else:
        args.duration, args.repeat = args.duration or 30.0, args.repeat or 2
        bench_view(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
