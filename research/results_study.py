"""The studies of ``research/make_results.py``: the scenario list, the grids of the law and
choice sweeps, and running them as formation-sweep runs (rows of metrics, extras and tags).

Imported by ``research/make_results.py`` from its own folder (Python puts a script's folder
first on ``sys.path``); the ``formation_follower`` imports are inside the functions, so the
Dask workers (which get the parent's ``sys.path``) find both.
"""

from __future__ import annotations

import shutil
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
SCEN_DIR = ROOT / "config" / "scenarios"

#: Scenario files of step 1, in table order, with the thesis figure each reproduces.
SCENARIOS = (
    ("fig11_original", "fig. 11: original law, figure-34 file as printed (a = 10 m)"),
    ("fig13_exact", "fig. 13: exact, alpha 1.5, beta 1.0"),
    ("fig14_mixing_slope", "fig. 14: mixing, w 0, beta 1.5, slope 0.1, slope correction"),
    ("fig36_exact", "fig. 36: exact, alpha 1.25, beta 1.5"),
    ("fig37_mixing", "fig. 37: mixing, w 0.0, beta 1.5"),
    ("fig38_mixing", "fig. 38: mixing, w 0.5, beta 1.5"),
    ("fig39_mixing", "fig. 39: mixing, w -0.5, beta 1.5"),
    ("fig40_exact_n4", "fig. 40: N = 4, exact, alpha 1.0, beta 2.0"),
    ("fig41_mixing_n4", "fig. 41: N = 4, mixing, w 0.0, beta 1.5"),
    ("fig42_mixing_n4", "fig. 42: N = 4, mixing, w 0.5, beta 1.5"),
    ("baseline_alone", "baseline: 3 UAVs, mixing w 0 beta 1.5, each alone (formationSize 1)"),
    ("default", "default scenario (mixing.yaml as shipped)"),
)
#: Scenarios whose plots are written (into img/<folder>/); the first two are embedded.
PLOTTED = {"fig13_exact": "fig13", "fig37_mixing": "fig37", "fig11_original": "fig11",
           "baseline_alone": "baseline"}
EMBEDDED_PLOTS = ("trajectories", "setpoints", "neighbour_distances")

LAWS = ("original", "exact", "mixing")
#: Sections 2-3 study the laws as printed (the shipped ``<law>.yaml`` are the safe defaults
#: of issue 16, whose own study is ``research/ring_study.py``).
LAW_FILES = {law: f"thesis_{law}.yaml" for law in LAWS}
SWEEP_N = (3, 4, 6, 8, 10, 12)
SWEEP_KEYS = ("formation_error_rms", "min_separation", "centroid_error_rms",
              "target_visible_all", "setpoint_jerk_rms")
CHOICE_LAWS = ("mixing", "exact")
CHOICE_N = tuple(range(3, 13))
YAW_RULES = ("neighbours_midpoint", "formation_centre", "target")
IDEAL_TARGETS = ("optical_axis", "formation_centre")
DEFAULT_YAW, DEFAULT_IDEAL = YAW_RULES[0], IDEAL_TARGETS[0]
CHOICE_KEYS = ("min_separation", "formation_error_rms")
#: Below this 3-D distance (m) two UAVs count as colliding.
COLLISION = 1.0
#: "Large N" of the ring question.
LARGE_N = 8
#: Extra columns (not metrics.json keys) computed here from the run log.
LAST20 = "formation_error_last20"

# Quick smoke run.
QUICK_DURATION = 10.0
QUICK_SWEEP_N = (3, 6)
QUICK_CHOICE_N = (3, 6)


def choice_label(yaw: str, ideal: str) -> str:
    return f"yaw {yaw}, ideal {ideal}"


def run_extras(scenario: Any, log: Any) -> dict[str, Any]:
    """Columns of a run besides metrics.json (computed in the sweep's worker): the
    formation error over the last 20 s, sanity figures (how far the formation centre and
    the target travelled, the fastest UAV) and the resolved gains and rules."""
    import numpy as np

    from formation_follower.sim.analysis.metrics import compute_metrics
    from formation_follower.sim.scenario.world import build_world

    d = scenario.duration
    m = {LAST20: compute_metrics(log, window=(max(0.0, d - 20.0), d))["formation_error_rms"]}
    pos = np.where(log.alive[..., None], log.positions, np.nan)
    centroid = np.nanmean(pos[..., :2], axis=1)
    m["centroid_travel"] = float(np.nansum(np.linalg.norm(np.diff(centroid, axis=0), axis=1)))
    m["target_travel"] = float(np.nansum(np.linalg.norm(np.diff(log.target[:, :2], axis=0),
                                                        axis=1)))
    speed = np.linalg.norm(np.diff(pos, axis=0), axis=2) / log.dt
    m["max_speed"] = float(np.nanmax(speed)) if np.isfinite(speed).any() else None
    p = build_world(scenario).uavs[0].params
    m.update(w=float(p.formationShapeWeight), beta=float(p.beta), alpha=float(p.alpha),
             yawRule=p.yawRule, idealTarget=p.idealTarget)
    return m


def plan(base: Sequence[str], sweep_ns: Sequence[int], choice_ns: Sequence[int]
         ) -> list[tuple[Any, dict[str, Any]]]:
    """Every run of the three studies as formation-sweep runs, with this script's tags."""
    from formation_follower.tools.sweep_grid import expand

    salt = run_extras.__qualname__
    out: list[tuple[Any, dict[str, Any]]] = []
    for name, caption in SCENARIOS:
        (spec,) = expand(SCEN_DIR / f"{name}.yaml", [], sets=base, keep_runs=name in PLOTTED,
                         salt=salt)
        out.append((spec, {"group": "scenario", "name": name, "caption": caption}))
    files = [LAW_FILES[law] for law in LAWS]
    for spec in expand(SCEN_DIR / "default.yaml", [("follower.file", files),
                       ("formation.size", [str(n) for n in sweep_ns])], sets=base, salt=salt):
        out.append((spec, {"group": "sweep", "name": f"sweep {spec.law} N={spec.size}"}))
    grids = [("follower.file", [LAW_FILES[law] for law in CHOICE_LAWS]),
             ("follower.overrides.idealTarget", list(IDEAL_TARGETS)),
             ("follower.overrides.yawRule", list(YAW_RULES)),
             ("formation.size", [str(n) for n in choice_ns])]
    for spec in expand(SCEN_DIR / "default.yaml", grids, sets=base, salt=salt):
        g = dict(spec.grid)
        yaw, ideal = g["follower.overrides.yawRule"], g["follower.overrides.idealTarget"]
        label = choice_label(yaw, ideal)
        out.append((spec, {"group": "choice", "yaw": yaw, "ideal": ideal, "choice": label,
                           "name": f"{spec.law} N={spec.size} {label}"}))
    return out


def run_all(planned: Sequence[tuple[Any, dict[str, Any]]], workers: int, cache: Path,
            img: Path) -> tuple[list[dict[str, Any]], int, float]:
    """Run the planned runs with formation-sweep (identical scenarios once); the rows in
    order, metrics + extras + tags, the number of distinct runs and their CPU seconds; the
    plotted scenarios' plots copied into ``img``."""
    from formation_follower.tools.sweep_engine import run_sweep

    specs = [spec for spec, _ in planned]
    print(f"make_results: {len(specs)} runs on {workers} worker(s) (records in {cache})",
          file=sys.stderr)
    records, stats = run_sweep(specs, cache, workers=workers, extras=run_extras)
    failed = [r for r in records if r["status"] != "ok"]
    if failed:
        raise SystemExit(f"make_results: {len(failed)} run(s) failed: {failed[0]['error']}")
    run_cpu = sum({r["key"]: r["run_cpu"] for r in records}.values())
    rows = []
    for (spec, tags), rec in zip(planned, records, strict=True):
        rows.append({**rec["metrics"], **rec["extras"], "law": spec.law, "N": spec.size,
                     **tags})
        if spec.keep:
            dest = img / PLOTTED[tags["name"]]
            dest.mkdir(parents=True, exist_ok=True)
            for png in (cache / "runs" / spec.key).glob("*.png"):
                shutil.copyfile(png, dest / png.name)
    return rows, stats.total, run_cpu
