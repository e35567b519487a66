#!/usr/bin/env python3
"""What collision avoidance costs (issue 16): step time, lockstep wall time, messages.

1. ``FollowerCore.step`` of one UAV of an N-UAV ring (config/mixing.yaml), the target
   detected, both neighbours near the ideal ring, N - 1 peer states: avoidance off,
   on with every peer far (no half-plane binds: the pruning keeps none), and on with
   the goal cut by the nearest peers (``crowded``: the others 2.6 m round the UAV).
   Microseconds per call (median and 99th percentile of single calls after a warm-up).
2. The lockstep simulator, N UAVs (default.yaml, 20 s): wall and CPU time with avoidance
   off and on (one run each; noisy on a shared machine).
3. The added messages: N (N - 1) x peerStateRate per second (each follower hears every
   other one), against N (N - 1) x 100 if every follower subscribed to every peer's
   100 Hz odometry instead.

Usage: ``python benchmarks/bench_avoidance.py [--n 12] [--steps 3000] [--lockstep 20]``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from formation_follower.core.avoidance.voronoi import PeerState  # noqa: E402
from formation_follower.core.follower import FollowerCore  # noqa: E402
from formation_follower.core.follower_io import FollowerInputs, NeighbourInput  # noqa: E402
from formation_follower.core.params.files import load_params_file  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _inputs(n: int, steps: int, crowded: bool) -> list[FollowerInputs]:
    """``steps`` ticks of uav1 of an n-ring of side 6 m (radius R) with n - 1 peers."""
    R = 6.0 / (2.0 * math.sin(math.pi / n))
    own = (R, 0.0, 7.0)
    peers = []
    for j in range(2, n + 1):
        th = 2.0 * math.pi * (j - 1) / n
        if crowded:  # the others 2.6 m round the UAV: several half-planes bind
            pos = (own[0] + 2.6 * math.cos(th), own[1] + 2.6 * math.sin(th))
        else:
            pos = (R * math.cos(th), R * math.sin(th))
        peers.append((j, pos))
    left = NeighbourInput(rel=(peers[-1][1][0] - own[0], peers[-1][1][1], 0.0),
                          predicted_velocity=(0.4, 0.05))
    right = NeighbourInput(rel=(peers[0][1][0] - own[0], peers[0][1][1], 0.0),
                           predicted_velocity=(0.35, 0.0))
    out = []
    for k in range(steps):
        j = 0.05 * math.sin(0.37 * k)
        t = 0.04 * (k + 1)
        heard = tuple(PeerState(i, t - 0.05, pos, (0.3, 0.1)) for i, pos in peers)  # 50 ms old
        out.append(FollowerInputs(t=t, position=own, yaw=math.pi,
                                  pixel=(640.0 + 40.0 * j, 420.0 + 30.0 * j), height=7.0,
                                  left=left, right=right, velocity=(0.1, 0.0),
                                  peers=heard))
    return out


def time_steps(n: int, steps: int, avoidance: bool, crowded: bool) -> tuple[float, float, float]:
    """(median us, p99 us, fraction of steps avoidance changed) of FollowerCore.step."""
    params = load_params_file(ROOT / "config" / "mixing.yaml", {
        "formationSize": n, "collisionAvoidance": avoidance})
    core = FollowerCore(params)
    core.uav = 1
    inputs = _inputs(n, steps, crowded)
    for inp in inputs[:200]:
        core.step(inp)
    core.reset()
    times, changed = [], 0
    for inp in inputs:
        t0 = time.perf_counter_ns()
        out = core.step(inp)
        times.append((time.perf_counter_ns() - t0) * 1e-3)
        changed += out.avoided
    times.sort()
    return statistics.median(times), times[int(0.99 * len(times))], changed / len(inputs)


def lockstep_wall(n: int, duration: float, avoidance: bool) -> tuple[float, float, dict]:
    """(wall s, CPU s of this process, metrics) of one lockstep run."""
    from formation_follower.runners.lockstep import LockstepSim
    from formation_follower.sim.analysis.metrics import compute_metrics
    from formation_follower.sim.scenario.load import load_scenario
    from formation_follower.sim.scenario.world import build_world

    sc = load_scenario(ROOT / "config" / "scenarios" / "default.yaml", (
        f"formation.size={n}", f"duration={duration}",
        f"follower.overrides={{collisionAvoidance: {str(avoidance).lower()}}}"))
    t0, c0 = time.perf_counter(), time.process_time()
    log = LockstepSim(build_world(sc)).run()
    return time.perf_counter() - t0, time.process_time() - c0, compute_metrics(log)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=12)
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--lockstep", type=float, default=20.0, help="simulated s (0: skip)")
    ap.add_argument("--rate", type=float, default=10.0, help="peerStateRate, Hz")
    a = ap.parse_args()
    print(f"FollowerCore.step, N = {a.n} ({a.n - 1} peers), mixing, {a.steps} steps [us]")
    for name, av, crowded in (("off", False, False), ("on, far", True, False),
                              ("on, crowded", True, True)):
        med, p99, frac = time_steps(a.n, a.steps, av, crowded)
        print(f"  {name:12s} median {med:7.1f}  p99 {p99:7.1f}  changed {frac:.2f}")
    if a.lockstep > 0:
        for av in (False, True):
            wall, cpu, m = lockstep_wall(a.n, a.lockstep, av)
            print(f"lockstep N = {a.n}, {a.lockstep:g} s, avoidance {'on ' if av else 'off'}: "
                  f"{wall:.2f} s wall, {cpu:.2f} s CPU, "
                  f"min_separation {m['min_separation']:.2f} m, "
                  f"avoided_ticks {m['avoided_ticks']:.2f}")
    n = a.n
    print(f"messages/s added: {n * (n - 1) * a.rate:.0f} (N (N-1) x {a.rate:g} Hz), "
          f"{n * a.rate:.0f} published; every peer's 100 Hz odometry instead: "
          f"{n * (n - 1) * 100:.0f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
