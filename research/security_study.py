#!/usr/bin/env python3
"""The figures of docs/research/security.md: a lying member in lockstep, an intruder in the
multi-process mode, each with its containment on and off.

1. ``faults.liar``: uav2 reports itself ``offset`` from where it is from t = 10 s, the
   default scenario (mixing law), N = 3, 4, 6, four offsets, 40 s: the closest pair with
   ``rejectImplausibleMembers`` true and false.
2. ``faults.intruder`` on /uav1/target_detection from 6 to 16 s, N = 4, 26 s, one process
   per UAV: with ``rejectForeignInputs`` true and false (written into the UAVs' parameter
   files), the ERROR's delay after the intruder was discoverable, what each camera truly
   saw (``test/security_fixtures.py``), the closest pair, the centroid error.

Usage: ``PYTHONPATH=.:test python research/security_study.py [--skip-lockstep]
[--skip-multiprocess]`` (a few minutes; the multi-process part in real time).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "test")]

from formation_follower.runners import launch_plan  # noqa: E402
from formation_follower.runners.lockstep import LockstepSim  # noqa: E402
from formation_follower.runners.multiprocess import run_multiprocess  # noqa: E402
from formation_follower.sim.analysis.metrics import compute_metrics  # noqa: E402
from formation_follower.sim.scenario.load import load_scenario  # noqa: E402
from formation_follower.sim.scenario.world import build_world  # noqa: E402

SCENARIO = ROOT / "config" / "scenarios" / "default.yaml"


def liar_table() -> None:
    print("| N | offset (m) | closest pair, contained (m) | not contained (m) |")
    print("| --- | --- | --- | --- |")
    for n in (3, 4, 6):
        for off in ("[10, 0]", "[0, 10]", "[-10, 0]", "[3, 3]"):
            row = []
            for reject in ("true", "false"):
                world = build_world(load_scenario(SCENARIO, [
                    f"formation.size={n}", "duration=40",
                    f"faults.liar=[{{uav: 2, at: 10, offset: {off}}}]",
                    f"follower.overrides.rejectImplausibleMembers={reject}"]))
                row.append(compute_metrics(LockstepSim(world).run())["min_separation"])
            print(f"| {n} | {off} | {row[0]:.2f} | {row[1]:.2f} |")


def intruder_run(reject: bool, out: Path) -> str:
    from security_fixtures import true_visibility

    world = build_world(load_scenario(SCENARIO, [
        "formation.size=4", "duration=26",
        "faults.intruder=[{topic: /uav1/target_detection, at: 6, until: 16}]"]))
    original = launch_plan.uav_parameters

    def parameters(w, index: int) -> dict:
        return dict(original(w, index), rejectForeignInputs=reject)

    launch_plan.uav_parameters = parameters
    try:
        log, info = run_multiprocess(world, out, startup_lead=15.0)
    finally:
        launch_plan.uav_parameters = original
    m = compute_metrics(log, constraints=world.constraints)
    (intruder,) = info["intruders"]
    err = [a for a in info["alerts"] if a["name"] == "uav1/follower/graph" and a["level"] == 2]
    ok = [a for a in info["alerts"] if a["name"] == "uav1/follower/graph" and a["level"] == 0
          and err and a["t"] > err[0]["t"]]
    seen = true_visibility(out / "run", world, info["start_time"], 0.0, 26.0)
    return (f"| {str(reject).lower()} | {err[0]['t'] - intruder['matched']:.2f} | "
            f"{ok[0]['t'] - intruder['destroyed']:.2f} | "
            f"{', '.join(f'{v:.2f}' for v in seen.values())} | {m['min_separation']:.2f} | "
            f"{m['centroid_error_rms']:.2f} |")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip-lockstep", action="store_true")
    ap.add_argument("--skip-multiprocess", action="store_true")
    args = ap.parse_args()
    if not args.skip_lockstep:
        liar_table()
    if not args.skip_multiprocess:
        print("\n| rejectForeignInputs | ERROR after discoverable (s) | OK after it left (s) | "
              "each camera sees the target | closest pair (m) | centroid error RMS (m) |")
        print("| --- | --- | --- | --- | --- | --- |")
        with tempfile.TemporaryDirectory() as tmp:
            for reject in (True, False):
                print(intruder_run(reject, Path(tmp) / str(reject)), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
