#!/usr/bin/env python3
"""Benchmark the point-mass MPC stand-in: microseconds per solve.

Cases (per constraint set):

- ``unconstrained``: 0.3 m from the goal, slow: the fast path (one matrix product and
  the constraint check).
- ``constrained cold``: a 10 m step from rest (acceleration limits active), the warm
  start cleared before every solve.
- ``constrained warm``: the same problem re-solved (consecutive 100 Hz ticks).
- ``10 m step, constrained ticks`` / ``unconstrained ticks``: every tick of a simulated
  10 m diagonal step with a 3 m climb, split by whether the solver ran.
- ``PointMassUAV.step``: the whole step of one UAV (solve, integration, heading), as the
  tracker node runs it.
- ``TrackerBatch.tick``: the lockstep simulator's step of 12 (or 96) UAVs at once (a
  relative reference every 4th tick, no limit reached), per UAV.

Usage: ``python benchmarks/bench_mpc.py [--repeat N] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from formation_follower.sim.vehicle.mpc import PointMassMPC  # noqa: E402
from formation_follower.sim.vehicle.mpc_settings import Constraints  # noqa: E402
from formation_follower.sim.vehicle.tracker import TrackerBatch, TrackerLoop  # noqa: E402
from formation_follower.sim.vehicle.uav_model import PointMassUAV, UAVState  # noqa: E402
from formation_follower.sim.world.terrain import FlatTerrain  # noqa: E402


def _time_us(fn, repeat: int) -> float:
    """Median wall time of ``fn()`` over ``repeat`` calls, microseconds."""
    samples = []
    for _ in range(repeat):
        t0 = time.perf_counter_ns()
        fn()
        samples.append(time.perf_counter_ns() - t0)
    return statistics.median(samples) / 1e3


def bench(name: str, repeat: int) -> dict[str, float]:
    """The cases of the module docstring for constraint set ``name``; microseconds."""
    c = Constraints.named(name)
    mpc = PointMassMPC(c)
    p = np.array([0.0, 0.0, 5.0])
    out: dict[str, float] = {}

    v_slow, g_near = np.array([0.1, 0.0, 0.0]), np.array([0.3, 0.1, 5.0])
    mpc.solve(p, v_slow, g_near)
    assert not mpc.constrained
    out["unconstrained"] = _time_us(lambda: mpc.solve(p, v_slow, g_near), repeat)

    v0, g_far = np.zeros(3), np.array([10.0, 0.0, 5.0])

    def cold():
        mpc.reset_warm_start()
        mpc.solve(p, v0, g_far)

    cold()
    assert mpc.constrained
    out["constrained cold"] = _time_us(cold, repeat)
    mpc.solve(p, v0, g_far)
    out["constrained warm"] = _time_us(lambda: mpc.solve(p, v0, g_far), repeat)

    uav = PointMassUAV(c)
    state = UAVState.at_rest((0.0, 0.0, 5.0))
    goal = np.array([7.07, 7.07, 8.0])
    sim_mpc = uav.mpc_for(0.01)
    ticks: dict[bool, list[float]] = {True: [], False: []}
    for _ in range(1500):
        t0 = time.perf_counter_ns()
        sim_mpc.solve(state.position, state.velocity, goal)
        ticks[sim_mpc.constrained].append((time.perf_counter_ns() - t0) / 1e3)
        state = uav.step(state, goal, 0.0, 0.01)
    out["10 m step, constrained ticks"] = statistics.median(ticks[True]) if ticks[True] else 0.0
    out["10 m step, unconstrained ticks"] = statistics.median(ticks[False])
    out["10 m step, constrained fraction"] = len(ticks[True]) / 1500
    s = UAVState.at_rest((0.0, 0.0, 5.0))
    out["PointMassUAV.step (unconstrained)"] = _time_us(
        lambda: uav.step(s, g_near, 0.0, 0.01), repeat
    )
    for n in (12, 96):
        out[f"TrackerBatch.tick, {n} UAVs, per UAV"] = _batch_us(c, n, repeat) / n
    return out


def _batch_us(c: Constraints, n: int, repeat: int) -> float:
    """Median microseconds of one ``TrackerBatch.tick`` of ``n`` UAVs (no limit active)."""
    loops = [TrackerLoop(PointMassUAV(c), (3.0 * i, 0.0, 7.0, 0.0), FlatTerrain(), 7.0)
             for i in range(n)]
    batch = TrackerBatch(loops)
    samples = []
    t_ns = 0
    for k in range(repeat):
        t_ns += 10_000_000
        t = t_ns * 1e-9
        if k % 4 == 0:
            for j in range(n):
                batch.receive(j, t, (0.1, 0.05, 0.0), 0.01)
        t0 = time.perf_counter_ns()
        batch.tick(t)
        samples.append(time.perf_counter_ns() - t0)
    assert batch.constrained == 0
    return statistics.median(samples) / 1e3


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3000, help="calls per timed case")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = parser.parse_args(argv)
    results = {name: bench(name, args.repeat) for name in ("slow", "medium", "fast")}
    if args.json:
        print(json.dumps(results, indent=2))
        return 0
    cases = list(results["medium"])
    print(f"{'median microseconds per solve':36s}" + "".join(f"{n:>10s}" for n in results))
    for case in cases:
        fmt = "{:10.2f}" if "fraction" in case else "{:10.1f}"
        print(f"{case:36s}" + "".join(fmt.format(results[n][case]) for n in results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
