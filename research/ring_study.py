#!/usr/bin/env python3
"""Does the ring hold? Each law's file against N and the target path (issue 16, item 2).

Every case is ``config/scenarios/default.yaml`` (the thesis test run, a = 6 m) in the
lockstep mode with ``follower.file``, ``formation.size`` and ``target.path.type`` set,
plus any ``--set`` given. Per run it reports, over the live UAVs:

- ``gap``: :func:`~formation_follower.sim.analysis.bearings.bearing_gap_max`, the mean over the
  last 20 s of the largest angle between consecutive bearings seen from the target,
  degrees (goal: at most 1.5 x 360 / N);
- ``sep``: the smallest distance between any two live UAVs over the run, metres, every
  pair (goal: at least 2 m);
- ``vis_all`` / ``vis_any``: fractions of ticks in which every / some live UAV sees the
  target (goals: at least 0.9 / 1.0).

Usage::

    PYTHONPATH=. python research/ring_study.py [--files thesis,shipped] [--laws mixing]
        [--sizes 3,4,6,9,12] [--paths thesis,circle,figure8] [--duration 60] [--jobs 1]
        [--set follower.overrides.yawRule=formation_centre] [--json out.json]

``--files``: ``thesis`` = ``thesis_<law>.yaml`` (the laws as printed), ``shipped`` =
``<law>.yaml`` (the safe defaults), or any file name containing ``{law}``.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from formation_follower.runners.lockstep import LockstepSim  # noqa: E402
from formation_follower.sim.analysis.bearings import bearing_gap_max  # noqa: E402
from formation_follower.sim.analysis.metrics import compute_metrics  # noqa: E402
from formation_follower.sim.scenario.load import load_scenario  # noqa: E402
from formation_follower.sim.scenario.world import build_world  # noqa: E402

SCENARIO = ROOT / "config" / "scenarios" / "default.yaml"
FILES = {"thesis": "thesis_{law}.yaml", "shipped": "{law}.yaml"}
PATHS = {"thesis": "waypoints", "circle": "circle", "figure8": "figure8"}


def run_case(case: tuple[str, str, int, str, float, tuple[str, ...]]) -> dict:
    """One lockstep run; its ring numbers (see the module docstring)."""
    files, law, n, path, duration, extra = case
    name = FILES.get(files, files).format(law=law)
    sets = [f"follower.file={name}", f"formation.size={n}",
            f"target.path.type={PATHS[path]}", f"duration={duration:g}", *extra]
    log = LockstepSim(build_world(load_scenario(SCENARIO, sets))).run()
    m = compute_metrics(log)
    gap = bearing_gap_max(log.t, log.positions, log.alive, log.target)
    sep = m["min_separation"]  # every pair of live UAVs (sim/metrics_pairs.separation)
    goal = 1.5 * 360.0 / n
    ok = (gap <= goal and sep >= 2.0 and m["target_visible_all"] >= 0.9
          and m["target_visible_any"] >= 1.0)
    return {"files": files, "law": law, "N": n, "path": path, "gap": gap, "gap_goal": goal,
            "sep": sep, "vis_all": m["target_visible_all"], "vis_any": m["target_visible_any"],
            "ok": bool(ok)}


def table(rows: list[dict]) -> str:
    """A markdown table of the runs; goals missed in bold."""
    out = ["| file | law | N | path | bearing_gap_max [deg] (goal) | min pair sep [m] | "
           "visible_all | visible_any | holds |", "| --- " * 9 + "|"]
    for r in rows:
        gap = f"{r['gap']:.0f} ({r['gap_goal']:.0f})"
        sep = f"{r['sep']:.2f}"
        va, vy = f"{r['vis_all']:.3f}", f"{r['vis_any']:.3f}"
        gap = gap if r["gap"] <= r["gap_goal"] else f"**{gap}**"
        sep = sep if r["sep"] >= 2.0 else f"**{sep}**"
        va = va if r["vis_all"] >= 0.9 else f"**{va}**"
        vy = vy if r["vis_any"] >= 1.0 else f"**{vy}**"
        out.append(f"| {r['files']} | {r['law']} | {r['N']} | {r['path']} | {gap} | {sep} | "
                   f"{va} | {vy} | {'yes' if r['ok'] else 'no'} |")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    """Run the study; print the table (and write ``--json``)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--files", default="thesis,shipped")
    ap.add_argument("--laws", default="original,exact,mixing")
    ap.add_argument("--sizes", default="3,4,6,9,12")
    ap.add_argument("--paths", default="thesis,circle,figure8")
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--json", default=None, help="write the rows to this file")
    a = ap.parse_args(argv)
    cases = [(f, law, int(n), path, a.duration, tuple(a.sets))
             for f in a.files.split(",") for law in a.laws.split(",")
             for n in a.sizes.split(",") for path in a.paths.split(",")]
    if a.jobs > 1:
        with multiprocessing.Pool(a.jobs) as pool:
            rows = pool.map(run_case, cases, chunksize=1)
    else:
        rows = [run_case(c) for c in cases]
    print(table(rows))
    held = sum(r["ok"] for r in rows)
    print(f"\n{held} of {len(rows)} runs hold every goal")
    if a.json:
        Path(a.json).write_text(json.dumps({"sets": a.sets, "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
