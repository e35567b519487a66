#!/usr/bin/env python3
"""Benchmark the control core: microseconds per FollowerCore.step and InputBuffer.assemble.

One UAV of a 3-UAV formation: two neighbours near the ideal triangle sharing predicted
velocities, the target detected a little off the image centre, for each law
(config/original.yaml, exact.yaml, mixing.yaml). Every call is timed on its own
(``time.perf_counter_ns``) after a warm-up; the inputs are built beforehand and only
their time ``t`` (and a small pixel and neighbour jitter, cycled) changes.

Also timed: ``InputBuffer.assemble`` on a full buffer, one whole input tick (the
seven ``add_*`` calls of a tick plus ``assemble``), and the camera simulator's
``detect`` for one UAV (the target in view; plain floats) next to the numpy
``CameraModel.project`` + ``in_image`` of one point that it replaced.

Usage: ``python benchmarks/bench_core.py [--steps N] [--json] [--write]``; ``--write``
puts the table into docs/research/results.md (block ``performance_core`` of section 9).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from formation_follower.core.camera.intrinsics import CameraIntrinsics  # noqa: E402
from formation_follower.core.camera.model import CameraModel  # noqa: E402
from formation_follower.core.follower import FollowerCore  # noqa: E402

try:  # today's tree; the old tree (run back to back) had them in core.follower
    from formation_follower.core.follower_io import FollowerInputs, NeighbourInput  # noqa: E402
except ImportError:
    from formation_follower.core.follower import FollowerInputs, NeighbourInput  # noqa: E402
from formation_follower.core.geometry import quat_from_euler, quat_to_matrix  # noqa: E402
from formation_follower.core.inputs import InputBuffer  # noqa: E402

try:  # the module of today's tree; the old tree (run back to back) had it in core.params
    from formation_follower.core.params.files import load_params_file  # noqa: E402
except ImportError:
    from formation_follower.core.params.follower_params import load_params_file  # noqa: E402
from formation_follower.sim.world.camera_sim import CameraSimConfig, CameraSimulator  # noqa: E402
from formation_follower.sim.world.terrain import FlatTerrain  # noqa: E402

CONFIG = Path(__file__).resolve().parents[1] / "config"
LAWS = ("original", "exact", "mixing")
DT = 0.04
A = 6.0


def _inputs(n: int) -> list[FollowerInputs]:
    """``n`` distinct ticks of one UAV facing +x with both neighbours and a detection."""
    out = []
    for k in range(n):
        j = 0.2 * math.sin(0.37 * k)
        left = NeighbourInput(rel=(A * math.sqrt(3) / 2 + j, A / 2 - 0.5 * j, 0.0),
                              predicted_velocity=(0.4 + 0.1 * j, 0.05))
        right = NeighbourInput(rel=(A * math.sqrt(3) / 2 - j, -A / 2 + 0.3 * j, 0.1 * j),
                               predicted_velocity=(0.35, -0.05 * j))
        px = (640.0 + 40.0 * math.sin(0.11 * k), 300.0 + 25.0 * math.cos(0.07 * k))
        out.append(FollowerInputs(t=0.0, position=(0.0, 0.0, 7.0), roll=0.02 * j,
                                  pitch=-0.03 * j, yaw=0.1 * j, pixel=px, height=7.0 + 0.1 * j,
                                  left=left, right=right, velocity=(0.4, 0.0)))
    return out


def _stats(ns: list[int]) -> dict[str, float]:
    us = sorted(x / 1e3 for x in ns)
    return {"median_us": statistics.median(us), "p99_us": us[int(0.99 * (len(us) - 1))],
            "mean_us": statistics.fmean(us), "n": len(us)}


def bench_step(law: str, steps: int, warmup: int, prefix: str = "") -> dict[str, float]:
    core = FollowerCore(load_params_file(CONFIG / f"{prefix}{law}.yaml"))
    ticks = _inputs(97)
    t = 0.0
    samples: list[int] = []
    modes: dict[str, int] = {}
    clock = time.perf_counter_ns
    for k in range(warmup + steps):
        inp = ticks[k % len(ticks)]
        t += DT
        inp.t = t
        t0 = clock()
        out = core.step(inp)
        t1 = clock()
        if k >= warmup:
            samples.append(t1 - t0)
            modes[out.mode] = modes.get(out.mode, 0) + 1
    res = _stats(samples)
    res["modes"] = modes
    return res


def _filled_buffer() -> InputBuffer:
    b = InputBuffer(0.8, 0.1, left_ring=("uav3", "uav2"), right_ring=("uav2", "uav3"))
    _tick(b, 1.0)
    return b


def _tick(b: InputBuffer, t: float) -> None:
    b.add_odometry(t, t, (0.0, 0.0, 7.0), (0.0, 0.0, 0.0, 1.0), (0.4, 0.0, 0.0))
    b.add_detection(t, t, 640.0, 300.0)
    b.add_height(t, t, 7.0)
    b.add_neighbour_odometry("uav2", t, t, (5.2, -3.0, 7.0))
    b.add_neighbour_odometry("uav3", t, t, (5.2, 3.0, 7.0))
    b.add_neighbour_velocity("uav2", t, t, (0.4, 0.0))
    b.add_neighbour_velocity("uav3", t, t, (0.35, 0.05))


def bench_buffer(steps: int, warmup: int) -> dict[str, dict[str, float]]:
    clock = time.perf_counter_ns
    b = _filled_buffer()
    samples: list[int] = []
    for k in range(warmup + steps):
        now = 1.0 + 0.05 * (k % 2)  # stays fresh: every stream is in the result
        t0 = clock()
        inp = b.assemble(now)
        t1 = clock()
        if k >= warmup:
            samples.append(t1 - t0)
    assert inp is not None and inp.left is not None and inp.right is not None
    out = {"InputBuffer.assemble": _stats(samples)}
    b = InputBuffer(0.8, 0.1, left_ring=("uav3", "uav2"), right_ring=("uav2", "uav3"))
    samples = []
    t = 0.0
    for k in range(warmup + steps):
        t += DT
        t0 = clock()
        _tick(b, t)
        b.assemble(t)
        t1 = clock()
        if k >= warmup:
            samples.append(t1 - t0)
    assert not b.rejected, b.rejected
    out["7 x add_* + assemble"] = _stats(samples)
    return out


def bench_camera(steps: int, warmup: int) -> dict[str, dict[str, float]]:
    """``CameraSimulator.detect`` (the lockstep's camera tick) and the numpy projection."""
    core = FollowerCore(load_params_file(CONFIG / "mixing.yaml"))
    cam = CameraModel(CameraIntrinsics.thesis_default().undistorted(), core.camera.mount)
    sim = CameraSimulator(cam, FlatTerrain(), CameraSimConfig(), None)
    poses = [((0.1 * math.sin(0.3 * k), 0.05 * k % 1.0, 7.0),
              quat_from_euler(0.02 * math.sin(k), -0.03 * math.cos(k), 0.1 * math.sin(0.2 * k)))
             for k in range(97)]
    target = (5.0, 0.2, 3.0)
    assert all(sim.detect(p, q, target) is not None for p, q in poses)
    clock = time.perf_counter_ns
    out = {}
    samples: list[int] = []
    for k in range(warmup + steps):
        p, q = poses[k % len(poses)]
        t0 = clock()
        sim.detect(p, q, target)
        t1 = clock()
        if k >= warmup:
            samples.append(t1 - t0)
    out["CameraSimulator.detect"] = _stats(samples)
    samples = []
    X = np.asarray(target, dtype=float)
    for k in range(warmup + steps):
        p, q = poses[k % len(poses)]
        t0 = clock()
        uv, front = cam.project(X, np.asarray(p, dtype=float), quat_to_matrix(*q))
        cam.in_image(uv, front)
        t1 = clock()
        if k >= warmup:
            samples.append(t1 - t0)
    out["numpy project + in_image"] = _stats(samples)
    return out


def table(results: dict[str, dict]) -> str:
    """The markdown table of the results."""
    rows = ["| case | median us | p99 us | mean us | calls | modes |",
            "| --- | ---: | ---: | ---: | ---: | --- |"]
    for name, r in results.items():
        modes = ", ".join(f"{m} {c}" for m, c in r.get("modes", {}).items())
        rows.append(f"| {name} | {r['median_us']:.1f} | {r['p99_us']:.1f} | {r['mean_us']:.1f} "
                    f"| {r['n']} | {modes} |")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000, help="timed calls per case")
    parser.add_argument("--warmup", type=int, default=1000, help="untimed calls first")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument("--write", action="store_true",
                        help="put the table into docs/research/results.md (section 9)")
    parser.add_argument("--files", choices=("shipped", "thesis"), default="shipped",
                        help="config/<law>.yaml (the safe defaults, with their extensions) "
                             "or config/thesis_<law>.yaml (the laws as printed: the same "
                             "parameters as older trees' <law>.yaml)")
    args = parser.parse_args(argv)
    prefix = "thesis_" if args.files == "thesis" else ""
    load0 = os.getloadavg()
    results: dict[str, dict] = {f"FollowerCore.step {law}": bench_step(law, args.steps,
                                                                        args.warmup, prefix)
                                for law in LAWS}
    results.update(bench_buffer(args.steps, args.warmup))
    results.update(bench_camera(args.steps, args.warmup))
    load1 = os.getloadavg()
    if args.json:
        print(json.dumps(results, indent=2))
        return 0
    if args.write:
        from formation_follower.tools.docs import read_section, update_section

        text = (f"`python benchmarks/bench_core.py --steps {args.steps} --files {args.files}` "
                f"({time.strftime('%Y-%m-%d %H:%M')}, {os.cpu_count()} cores, Python "
                f"{platform.python_version()}; load average {load0[0]:.2f} before, "
                f"{load1[0]:.2f} after):\n\n" + table(results))
        results_md = Path(__file__).resolve().parents[1] / "docs" / "research" / "results.md"
        if read_section(results_md, "performance_core") is None:
            raise SystemExit("docs/research/results.md has no block performance_core (section 9)")
        update_section(results_md, "performance_core", text)
    print(f"{'case':30s}{'median us':>11s}{'p99 us':>10s}{'mean us':>10s}{'calls':>8s}  modes")
    for name, r in results.items():
        modes = ", ".join(f"{m} {c}" for m, c in r.get("modes", {}).items())
        print(f"{name:30s}{r['median_us']:11.1f}{r['p99_us']:10.1f}{r['mean_us']:10.1f}"
              f"{r['n']:8d}  {modes}")
    budget = 1e6 / 25.0
    worst = max(r["p99_us"] for r in results.values())
    print(f"worst p99 {worst:.1f} us = {100 * worst / budget:.2f} % of the 25 Hz tick "
          f"({budget:.0f} us)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
