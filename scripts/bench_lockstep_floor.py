#!/usr/bin/env python3
"""What bounds the lockstep simulator at N = 12 on this machine: two measured bounds.

1. ``--ops``: could the follower step be vectorised across the UAVs? The follower inputs
   of every UAV are captured from a run of the thesis scenario (its own settings) and
   replayed: (a) in plain floats, one ``FollowerCore.step`` per UAV, as the simulator
   runs them (median per step; again with the trackers' numpy ticks in between, as in
   the run; and as timed inside the run itself); (b) under an operation counter
   (``scripts/lockstep_ops.py``), which counts the operators and math calls of the lines
   each step executes. A vectorised step (one numpy call per elementwise operation on
   (N,) arrays) needs at least that many numpy calls per control tick. Times the cost of
   the cheapest numpy call on (N,) arrays (``np.add(a, b, out=c)`` and others, each at
   its fastest here), that is a lower bound on its cost, to compare with N float steps
   (replayed, and as they cost inside the run).
2. ``--split``: could one run use both cores? The run with N UAVs in one process against
   two runs with N / 2 UAVs each, started together in two processes (each alone too).
   A run split over two processes would do at least the work of its half and exchange
   the neighbours' odometry and velocities at every control tick, so the slower of the
   two halves is a lower bound on its wall time. The halves are formations of their
   own (N / 2 UAVs), so their QP counts differ from a half of the N run: printed.

Usage::

    python scripts/bench_lockstep_floor.py [--n 12] [--duration 60] [--ops] [--split]
                                           [--repeat 3] [--write]

With neither ``--ops`` nor ``--split`` both run. ``--write`` puts the tables into
docs/results.md (block ``performance_floor`` of section 9).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from benchutil import load, load_text, md_table, stamp  # noqa: E402
from lockstep_ops import OpCounter  # noqa: E402

from formation_follower.core.follower import FollowerCore  # noqa: E402
from formation_follower.sim.lockstep import LockstepSim  # noqa: E402
from formation_follower.sim.scenario import load_scenario  # noqa: E402

SCENARIO = ROOT / "config" / "scenarios" / "default.yaml"
CORE = ROOT / "formation_follower" / "core"


def scenario(n: int, duration: float):
    """The thesis scenario with ``n`` UAVs, its own settings."""
    return load_scenario(SCENARIO, [f"formation.size={n}", f"duration={duration:g}"])


def capture(n: int, duration: float) -> tuple[LockstepSim, list[list], list[float]]:
    """Run the scenario; every UAV's assembled follower inputs, in tick order, and the us
    of each ``FollowerCore.step`` inside the run (only the step timed)."""
    sim = LockstepSim(scenario(n, duration))
    captured = capture_inputs(sim)
    ns: list[int] = []
    clock = time.perf_counter_ns
    for a in sim.agents:
        def timed(inp, dt=None, _step=a.core.step):
            t0 = clock()
            out = _step(inp, dt)
            ns.append(clock() - t0)
            return out
        a.core.step = timed
    try:
        sim.run()
    finally:
        for a in sim.agents:
            del a.core.step
    return sim, captured, [x / 1e3 for x in ns]


def capture_inputs(sim: LockstepSim) -> list[list]:
    """Make ``sim`` keep every UAV's assembled follower inputs (one list per UAV, filled
    in tick order as it runs)."""
    captured: list[list] = []
    for a in sim.agents:
        inputs: list = []
        captured.append(inputs)

        def wrapped(t, _assemble=a.inputs.assemble, _out=inputs):
            inp = _assemble(t)
            if inp is not None:
                _out.append(inp)
            return inp
        a.inputs.assemble = wrapped
    return captured


def replay_floats(sim: LockstepSim, captured: list[list], between: int = 0) -> list[float]:
    """Every captured step again on fresh cores, UAV by UAV within a tick; us per step.

    ``between``: tracker ticks of the run's batch (numpy) before each control tick's
    steps, as the run has 4 (they are not timed).
    """
    cores = [FollowerCore(a.core.params) for a in sim.agents]
    ticks = min(len(c) for c in captured)
    ns = []
    clock = time.perf_counter_ns
    t = sim.scenario.duration
    for k in range(ticks):
        for _ in range(between):
            t += 0.01
            sim.batch.tick(t)
        for core, inputs in zip(cores, captured, strict=True):
            inp = inputs[k]
            c0 = clock()
            core.step(inp)
            ns.append(clock() - c0)
    return [x / 1e3 for x in ns]


def count_ops(sim: LockstepSim, captured: list[list], every: int) -> list[int]:
    """Operations of the steps of every ``every``-th tick (all UAVs), replayed in order."""
    cores = [FollowerCore(a.core.params) for a in sim.agents]
    ticks = min(len(c) for c in captured)
    counts = []
    counter = OpCounter(CORE)  # one counter: each module's statements parsed once
    for k in range(ticks):
        for core, inputs in zip(cores, captured, strict=True):
            if k % every:
                core.step(inputs[k])
                continue
            before = counter.ops
            with counter:
                core.step(inputs[k])
            counts.append(counter.ops - before)
    return counts


def ufunc_costs(n: int, calls: int = 20000) -> dict[str, float]:
    """us of one numpy call on (n,) float arrays, per kind: the fastest of ``calls / 100``
    batches of 100 (numpy at its best here, so the bound stays a lower one)."""
    rng = np.random.default_rng(0)
    a, b, c = rng.random(n) + 0.5, rng.random(n) + 0.5, np.empty(n)
    kinds = {
        "np.add(a, b, out=c)": lambda: np.add(a, b, out=c),
        "a * b": lambda: a * b,
        "np.sin(a)": lambda: np.sin(a),
        "np.where(a > b, a, b)": lambda: np.where(a > b, a, b),
    }
    out = {}
    for name, f in kinds.items():
        per = []
        for _ in range(calls // 100):
            t0 = time.perf_counter_ns()
            for _ in range(100):
                f()
            per.append((time.perf_counter_ns() - t0) / 100 / 1e3)
        out[name] = min(per)
    return out


def ops_bound(n: int, duration: float, every: int) -> tuple[str, dict]:
    """Part 1 (see the module docstring): the table and the numbers."""
    sim, captured, inside_us = capture(n, duration)
    step_us = replay_floats(sim, captured)
    mixed_us = replay_floats(sim, captured, between=4)
    counts = count_ops(sim, captured, every)
    costs = ufunc_costs(n)
    cheapest = min(costs.values())
    t_float = statistics.median(step_us)
    ops = statistics.mean(counts)
    per_tick_float = n * t_float
    per_tick_vector = ops * cheapest
    data = {"n": n, "steps": len(step_us), "float_step_us_median": t_float,
            "float_step_us_p90": float(np.percentile(step_us, 90)),
            "float_step_between_us_median": statistics.median(mixed_us),
            "inside_run_us_median": statistics.median(inside_us),
            "ops_mean": ops, "ops_min": min(counts), "ops_max": max(counts),
            "ops_steps": len(counts), "ufunc_us": costs,
            "per_tick_float_us": per_tick_float, "per_tick_vector_bound_us": per_tick_vector,
            "break_even_n": per_tick_vector / t_float}
    # against the steps as they cost inside the run: the most vectorising could save
    per_tick_inside = n * data["inside_run_us_median"]
    data["most_saved_s"] = max(0.0, per_tick_inside - per_tick_vector) * (
        len(step_us) / n) * 1e-6
    rows = [
        ("follower steps replayed (all UAVs, real inputs)", f"{len(step_us)}"),
        ("one step in floats, median / p90 us", f"{t_float:.1f} / {data['float_step_us_p90']:.1f}"),
        ("the same with the trackers' 4 ticks before each control tick, median us",
         f"{data['float_step_between_us_median']:.1f}"),
        ("the same steps inside the run (only the step timed), median us",
         f"{data['inside_run_us_median']:.1f}"),
        (f"operations per step, mean (min-max; {len(counts)} steps counted)",
         f"{ops:.0f} ({min(counts)}-{max(counts)})"),
        *((f"numpy on ({n},) arrays, at its fastest: `{k}`, us", f"{v:.2f}")
          for k, v in costs.items()),
        (f"a control tick of {n} UAVs in floats ({n} x median step), us", f"{per_tick_float:.0f}"),
        ("a vectorised tick, at least (operations x cheapest call), us",
         f"{per_tick_vector:.0f}"),
        ("N at which the bound equals N float steps", f"{data['break_even_n']:.0f}"),
        (f"the most it could save in the run: ({n} x the step inside the run - the bound) "
         "x control ticks, s", f"{data['most_saved_s']:.3f}"),
    ]
    return md_table(("quantity", "value"), rows, "lr"), data


CHILD = ("import sys, time\n"
         "sys.path.insert(0, sys.argv[1])\n"
         "from formation_follower.sim.lockstep import LockstepSim\n"
         "from formation_follower.sim.scenario import load_scenario\n"
         "sc = load_scenario(sys.argv[2], ['formation.size=' + sys.argv[3], "
         "'duration=' + sys.argv[4]])\n"
         "sim = LockstepSim(sc)\n"
         "sys.stdout.write('ready\\n'); sys.stdout.flush(); sys.stdin.readline()\n"
         "t0 = time.perf_counter(); sim.run(); w = time.perf_counter() - t0\n"
         "print(w, sim.batch.constrained, flush=True)\n")


def run_together(sizes: list[int], duration: float) -> list[tuple[float, int]]:
    """Start one process per size, let them run at once; (wall s, QP solves) of each."""
    procs = [subprocess.Popen([sys.executable, "-c", CHILD, str(ROOT), str(SCENARIO), str(n),
                               f"{duration:g}"], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True) for n in sizes]
    for p in procs:  # built and imported: now start together
        if p.stdout.readline().strip() != "ready":
            raise RuntimeError("bench_lockstep_floor: a child did not start")
    for p in procs:
        p.stdin.write("go\n")
        p.stdin.flush()
    out = []
    for p in procs:
        wall, qp = p.stdout.readline().split()
        p.wait(timeout=600)
        out.append((float(wall), int(qp)))
    return out


def split_bound(n: int, duration: float, repeat: int) -> tuple[str, dict]:
    """Part 2 (see the module docstring): the table and the numbers."""
    halves = [n // 2, n - n // 2]
    whole, alone, together = [], [], []
    for _ in range(repeat):  # interleaved, so that a change of the machine hits all three
        whole.append(run_together([n], duration)[0])
        alone.append(run_together(halves[:1], duration)[0])
        together.append(run_together(halves, duration))
    w = statistics.median(x[0] for x in whole)
    a = statistics.median(x[0] for x in alone)
    t = statistics.median(max(x[0] for x in r) for r in together)
    data = {"n": n, "halves": halves, "whole_s": [x[0] for x in whole],
            "half_alone_s": [x[0] for x in alone],
            "halves_together_s": [[x[0] for x in r] for r in together],
            "qp_whole": whole[0][1], "qp_halves": [x[1] for x in together[0]],
            "whole_median_s": w, "half_alone_median_s": a, "together_median_s": t}
    rows = [
        (f"N = {n} in one process (QP solves {whole[0][1]})", f"{w:.3f}", f"{duration / w:.0f}"),
        (f"N = {halves[0]} alone (QP solves {alone[0][1]})", f"{a:.3f}", f"{duration / a:.0f}"),
        (f"N = {halves[0]} and N = {halves[1]} at once, the slower "
         f"(QP solves {' + '.join(str(x[1]) for x in together[0])})", f"{t:.3f}",
         f"{duration / t:.0f}"),
    ]
    return md_table(("run", "wall s (median)", "sim / wall"), rows, "lrr"), data


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=12, help="formation size")
    ap.add_argument("--duration", type=float, default=60.0, help="simulated seconds")
    ap.add_argument("--ops", action="store_true", help="only the vectorisation bound")
    ap.add_argument("--split", action="store_true", help="only the two-core bound")
    ap.add_argument("--repeat", type=int, default=3, help="runs per case of --split")
    ap.add_argument("--every", type=int, default=10,
                    help="--ops counts the steps of every EVERY-th control tick")
    ap.add_argument("--json", action="store_true", help="print JSON instead of tables")
    ap.add_argument("--write", action="store_true",
                    help="put the tables into docs/results.md (block performance_floor)")
    args = ap.parse_args(argv)
    both = not (args.ops or args.split)
    before = load()
    parts, data = [], {}
    if args.ops or both:
        text, data["ops"] = ops_bound(args.n, args.duration, args.every)
        parts.append(f"Vectorising the follower step, N = {args.n}:\n\n{text}")
    if args.split or both:
        text, data["split"] = split_bound(args.n, args.duration, args.repeat)
        parts.append(f"Both cores, N = {args.n} ({args.repeat} interleaved runs each):\n\n{text}")
    after = load()
    if args.json:
        print(json.dumps({**data, "load_before": before, "load_after": after}, indent=1))
        return 0
    flags = " --ops" if args.ops else ""
    flags += " --split" if args.split else ""
    cmd = (f"python scripts/bench_lockstep_floor.py --n {args.n} --duration {args.duration:g}"
           f"{flags} --repeat {args.repeat}")
    text = (f"`{cmd}` ({stamp()}, {os.cpu_count()} cores, {load_text(before, after)}):\n\n"
            + "\n\n".join(parts))
    print(text)
    if args.write:
        from formation_follower.tools.docs import update_section

        update_section(ROOT / "docs" / "results.md", "performance_floor", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
