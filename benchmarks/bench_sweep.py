#!/usr/bin/env python3
"""Benchmark of formation-sweep: a plain loop against Dask local clusters of 1 and 2 workers.

The study (issue 15): the thesis scenario (``config/scenarios/default.yaml``, 60
simulated seconds, lockstep) for 8 formation sizes in 3..12 x the 3 laws x 4 seeds =
96 runs. It is run three times, each into a fresh folder (nothing resumed):

1. a plain loop in this process (``run_task`` of every run in turn: no Dask);
2. ``run_sweep`` on a local cluster of 1 worker;
3. ``run_sweep`` on a local cluster of 2 workers.

Printed (and with ``--write-results`` put into docs/research/results.md as the block ``sweep``):
wall time, runs per minute, the scaling efficiency ``T(1 worker) / (2 T(2 workers))``
(goal >= 0.85 on a 2-core machine) and the Dask overhead per run, ``(T(1 worker) -
T(loop)) / runs``, also as a fraction of the loop's time per run (goal < 5 %). The
three tables must be equal (metrics without the wall-time columns): checked and printed.

Usage::

    PYTHONPATH=. python benchmarks/bench_sweep.py                 # the full study (long)
    PYTHONPATH=. python benchmarks/bench_sweep.py --sizes 3,4 --seeds 0 --duration 5  # smoke

The numbers depend on the load of the machine: run it alone.
"""

from __future__ import annotations

import argparse
import os
import platform
import shlex
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from formation_follower.tools.docs import update_section  # noqa: E402
from formation_follower.tools.sweep_engine import run_sweep, run_task  # noqa: E402
from formation_follower.tools.sweep_grid import expand, parse_grid  # noqa: E402
from formation_follower.tools.sweep_report import comparable, run_rows, write_tables  # noqa: E402

SIZES = "3,4,5,6,7,8,10,12"
LAWS = "original.yaml,exact.yaml,mixing.yaml"
SEEDS = (0, 1, 2, 3)
HEADING = "## 11. Parameter studies (formation-sweep)"


def main(argv: list[str] | None = None) -> int:
    """Run the three configurations and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "config/scenarios/default.yaml"))
    ap.add_argument("--sizes", default=SIZES, help=f"formation sizes (default {SIZES})")
    ap.add_argument("--laws", default=LAWS, help="follower files")
    ap.add_argument("--seeds", default=",".join(map(str, SEEDS)))
    ap.add_argument("--duration", type=float, default=None,
                    help="simulated seconds (default: the scenario's, 60)")
    ap.add_argument("--write-results", action="store_true",
                    help="put the table into docs/research/results.md (block 'sweep')")
    args = ap.parse_args(argv)
    sets = [f"duration={args.duration:g}"] if args.duration else []
    seeds = [int(s) for s in args.seeds.split(",")]
    specs = expand(args.scenario, parse_grid([f"formation.size={args.sizes}",
                                              f"follower.file={args.laws}"]), seeds, sets)
    n = len(specs)
    print(f"bench_sweep: {n} runs, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}",
          file=sys.stderr)
    walls, tables, inside = {}, {}, {}
    with tempfile.TemporaryDirectory(prefix="bench_sweep-") as tmp:
        t0 = time.perf_counter()
        loop_dir = Path(tmp) / "loop"
        (loop_dir / "runs").mkdir(parents=True)
        records = [run_task(s, str(loop_dir)) for s in specs]
        walls["plain loop"] = time.perf_counter() - t0
        inside["plain loop"] = sum(r["run_wall"] for r in records)
        tables["plain loop"] = write_tables(run_rows(specs, records), loop_dir)
        for w in (1, 2):
            name = f"Dask, {w} worker" + ("s" if w > 1 else "")
            print(f"bench_sweep: {name}", file=sys.stderr)
            out = Path(tmp) / f"w{w}"
            t0 = time.perf_counter()
            records, stats = run_sweep(specs, out, workers=w, progress=False)
            walls[name] = time.perf_counter() - t0
            inside[name] = sum(r["run_wall"] for r in records)
            assert stats.failed == 0, [r.get("error") for r in records if r.get("error")]
            tables[name] = write_tables(run_rows(specs, records), out)
    ref = comparable(tables["plain loop"])
    equal = all(comparable(t).equals(ref) for t in tables.values())
    t_loop, t1, t2 = walls["plain loop"], walls["Dask, 1 worker"], walls["Dask, 2 workers"]
    eff = t1 / (2.0 * t2)
    over = (t1 - t_loop) / n
    lines = ["| engine | wall [s] | runs / minute | inside the runs [s, summed] |",
             "| --- | --- | --- | --- |"]
    lines += [f"| {k} | {v:.1f} | {60.0 * n / v:.1f} | {inside[k]:.1f} |"
              for k, v in walls.items()]
    cmd = "PYTHONPATH=. python " + shlex.join(["benchmarks/bench_sweep.py", *sys.argv[1:]])
    text = "\n".join([
        f"Command: `{cmd}`; {n} lockstep runs of `{Path(args.scenario).name}` "
        f"(N = {args.sizes} x {args.laws} x seeds {args.seeds}"
        + (f", {args.duration:g} simulated s" if args.duration else "") + "); "
        f"{os.cpu_count()} cores ({platform.machine()}), Python {platform.python_version()}, "
        f"load average at the end {os.getloadavg()[0]:.1f}.",
        "",
        *lines,
        "",
        f"- Scaling efficiency T(1) / (2 T(2)): **{eff:.2f}** (goal >= 0.85).",
        f"- Dask overhead per run (T(1 worker) - T(loop)) / runs: **{over:.3f} s**, "
        f"{100.0 * over / (t_loop / n):.1f} % of a run (goal < 5 %); it includes starting "
        "and closing the local cluster. Outside the runs (start, dispatch, close) with 1 "
        f"worker: {t1 - inside['Dask, 1 worker']:.1f} s; the runs themselves took "
        f"{inside['Dask, 1 worker'] / max(inside['plain loop'], 1e-9):.2f} x the loop's.",
        f"- The three tables are {'equal' if equal else 'NOT equal'} (every metric but the "
        "wall-time columns).",
    ])
    print(text)
    if args.write_results:
        update_section(ROOT / "docs" / "research" / "results.md", "sweep", text, heading=HEADING)
    return 0 if equal else 1


if __name__ == "__main__":
    sys.exit(main())
