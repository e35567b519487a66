#!/usr/bin/env python3
"""One lockstep run's CPU (``LockstepSim.run``) and metrics, in the tree on PYTHONPATH:
the side-by-side of docs/research/house.md.

    for r in 1 2 3 4 5; do for t in OLD NEW; do
      PYTHONPATH=$t python research/n12_side.py $t/config/scenarios/fig37_mixing.yaml \\
        formation.size=12 duration=30; done; done

Works with the flat layout of d2f9022 (``sim.scenario``, ``sim.lockstep``) and the
subpackages after it.
"""

from __future__ import annotations

import json
import sys
import time


def main(argv: list[str]) -> None:
    scenario_file, sets = argv[0], argv[1:]
    try:
        from formation_follower.runners.lockstep import LockstepSim
        from formation_follower.sim.analysis.metrics import compute_metrics
        from formation_follower.sim.scenario.load import load_scenario
        from formation_follower.sim.scenario.world import build_world

        sim = LockstepSim(build_world(load_scenario(scenario_file, sets)))
    except ImportError:  # the flat layout
        from formation_follower.sim.lockstep import LockstepSim  # type: ignore
        from formation_follower.sim.metrics import compute_metrics  # type: ignore

        from formation_follower.sim.scenario import load_scenario  # type: ignore

        sim = LockstepSim(load_scenario(scenario_file, sets))
    c0 = time.process_time()
    log = sim.run()
    cpu = time.process_time() - c0
    m = compute_metrics(log)
    print(json.dumps({"cpu_s": round(cpu, 3), **{k: m[k] for k in (
        "min_separation", "target_visible_all", "centroid_error_rms")}}))


if __name__ == "__main__":
    main(sys.argv[1:])
