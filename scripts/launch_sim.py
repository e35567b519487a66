#!/usr/bin/env python3
"""``formation-launch`` from a source checkout: the real nodes, one process per UAV.

Usage: ``python scripts/launch_sim.py SCENARIO --out DIR [--set k=v]... [--domain-id N]
[--uavs-per-process K]`` (see ``formation_follower/tools/launch.py``).
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from formation_follower.tools.launch import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
