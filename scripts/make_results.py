#!/usr/bin/env python3
"""Regenerate ``docs/results.md`` and ``docs/img/*.png`` from lockstep simulations.

What it runs (all in the lockstep mode of ``formation-sim``: no ROS, no DDS):

1. every scenario file of ``config/scenarios/`` named in :data:`SCENARIOS` -> one table
   row each with every metric of docs/design.md section 5, and the plots of some of them
   (``img/<name>/trajectories.png``, ...);
2. N = 3, 4, 6, 8, 10, 12 with each law (``default.yaml`` with ``follower.file`` and
   ``formation.size`` set) -> a table and ``img/laws_vs_n.png``;
3. the choices of docs/design.md section 6 for N = 3..12: the yaw rule (neighbours_midpoint,
   formation_centre, target) crossed with the ideal target position (optical_axis,
   formation_centre), for the mixing and the exact law -> tables and
   ``img/choices_<law>_<idealTarget>.png``;
4. a short answer per question, computed from the numbers (so it stays true on a rerun).

The runs are formation-sweep runs (:func:`formation_follower.tools.sweep_grid.expand`,
:func:`formation_follower.tools.sweep_engine.run_sweep`: a Dask local cluster of
``--jobs`` workers; identical scenarios run once). The text between the
``hand-written`` markers of an existing ``results.md`` and everything after it (the
sections 7 on, written by the benchmark scripts and by hand) are kept as they are;
sections 1-6 are regenerated.

Usage::

    PYTHONPATH=. python scripts/make_results.py [--out docs] [--jobs 2] [--quick] [--cache DIR]

``--quick`` is a smoke run (10 simulated seconds, fewer sizes) written to
``out/results_quick`` unless ``--out`` is given.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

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
#: of issue 16, whose own study is ``scripts/ring_study.py``).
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

# Filled in by a run (for the header and the texts).
SWEEP_N_USED: tuple[int, ...] = SWEEP_N
DISTINCT_RUNS = 0
RUN_CPU = 0.0

# Quick smoke run.
QUICK_DURATION = 10.0
QUICK_SWEEP_N = (3, 6)
QUICK_CHOICE_N = (3, 6)

BEGIN_NOTES = "<!-- hand-written: begin (make_results.py keeps this block as it is) -->"
END_NOTES = "<!-- hand-written: end -->"
DEFAULT_NOTES = """\
### Notes (hand-written, kept across reruns)

- Every number here comes from the lockstep simulator: the same core, tracker, camera
  and target objects as the ROS nodes, on the nodes' timer schedule, without DDS. The
  `ros` mode reproduces lockstep trajectories exactly, so these figures also describe
  the real nodes in simulated time; they say nothing about Gazebo or real flights.
- The tracker is the point-mass MPC stand-in with the `medium` constraint set, the
  target is the thesis's test run (0.8 m/s, 40 s out, a 10 s pause at (32, 0), back),
  the detections are perfect (no noise, no drops) unless a scenario says otherwise.
- `setpoint_jerk_rms` is the RMS second difference of the relative setpoint per 25 Hz
  tick. The original and exact laws send a velocity-derived setpoint of (26)-(27), the
  mixing law a relative move of (49); the figure compares how much the command
  wiggles, not the same physical quantity of the three laws.
- `formation_error_rms` is taken against the *initial* neighbour distance a of the
  scenario; `formation_error_last20` is the same over the last 20 s (40-60 s: the
  pause and the way back), where the start-up transient is over.
- A collision here is `min_separation` below 1 m between the centres of two point
  masses: the simulator has no bodies, so UAVs pass through each other and the run
  goes on. No law has a repulsion term: two UAVs that meet with the same inputs stay
  together. At N = 4 this is structural, opposite UAVs (1 and 3, 2 and 4) have the
  same two neighbours, so once they coincide they get identical inputs; a
  `min_separation` of 1e-11 m or so is such a merge, not a rounding artefact.
- Why the baseline (every UAV alone) can collide: with no formation term every
  follower wants the same place relative to the target, and once the target moves
  that is behind it for all of them, so they converge on one spot.
- Results are deterministic for a given tree (seed 0, no noise) but not smooth in N
  or in the options: near a fold of the ring a small change (one more UAV, another
  rule) can flip a run between holding and colliding, so read the tables as
  "collides at these sizes", not as a trend to interpolate.
"""


# ------------------------------------------------------------------------------ runs


def run_extras(scenario: Any, log: Any) -> dict[str, Any]:
    """Columns of a run besides metrics.json (computed in the sweep's worker): the
    formation error over the last 20 s, sanity figures (how far the formation centre and
    the target travelled, the fastest UAV) and the resolved gains and rules."""
    import numpy as np

    from formation_follower.sim.metrics import compute_metrics
    from formation_follower.sim.world import build_world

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
            img: Path) -> list[dict[str, Any]]:
    """Run the planned runs with formation-sweep (identical scenarios once); the rows in
    order, metrics + extras + tags; the plotted scenarios' plots copied into ``img``."""
    from formation_follower.tools.sweep_engine import run_sweep

    global DISTINCT_RUNS, RUN_CPU
    specs = [spec for spec, _ in planned]
    print(f"make_results: {len(specs)} runs on {workers} worker(s) (records in {cache})",
          file=sys.stderr)
    records, stats = run_sweep(specs, cache, workers=workers, extras=run_extras)
    failed = [r for r in records if r["status"] != "ok"]
    if failed:
        raise SystemExit(f"make_results: {len(failed)} run(s) failed: {failed[0]['error']}")
    DISTINCT_RUNS = stats.total
    RUN_CPU = sum({r["key"]: r["run_cpu"] for r in records}.values())
    rows = []
    for (spec, tags), rec in zip(planned, records, strict=True):
        rows.append({**rec["metrics"], **rec["extras"], "law": spec.law, "N": spec.size,
                     **tags})
        if spec.keep:
            dest = img / PLOTTED[tags["name"]]
            dest.mkdir(parents=True, exist_ok=True)
            for png in (cache / "runs" / spec.key).glob("*.png"):
                shutil.copyfile(png, dest / png.name)
    return rows


# ------------------------------------------------------------------------- formatting


def fmt(value: Any) -> str:
    """A number to 3 significant digits (integers >= 1000 without an exponent)."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, Mapping):
        items = [f"{k} {v}" for k, v in sorted(value.items()) if v]
        return ", ".join(items) if items else "0"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return "-"
        if value == 0.0:
            return "0"
        if abs(value) >= 1000.0:
            digits = 3 - int(math.floor(math.log10(abs(value)))) - 1
            return str(int(round(value, digits)))
        return f"{value:.3g}"
    return str(value)


def table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A GitHub markdown table."""
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    for row in rows:
        lines.append("| " + " | ".join(c if isinstance(c, str) else fmt(c) for c in row) + " |")
    return "\n".join(lines)


def num(value: Any) -> float:
    """A metric as a float (None -> NaN)."""
    return float(value) if isinstance(value, (int, float)) and value is not None else math.nan


def ratio_words(a: float, b: float) -> str:
    """'3.2 x' style factor of b over a, or the difference when a is about zero."""
    if not (math.isfinite(a) and math.isfinite(b)):
        return "n/a"
    if abs(a) > 1e-9:
        return f"{b / a:.3g} x"
    return f"{b - a:+.3g}"


def choice_label(yaw: str, ideal: str) -> str:
    return f"yaw {yaw}, ideal {ideal}"


def nlist(ns: Sequence[int]) -> str:
    return ", ".join(str(n) for n in ns) if ns else "none"


# ---------------------------------------------------------------------------- analysis


def by(rows: Iterable[Mapping[str, Any]], **match: Any) -> list[Mapping[str, Any]]:
    return [r for r in rows if all(r.get(k) == v for k, v in match.items())]


def one(rows: Iterable[Mapping[str, Any]], **match: Any) -> Mapping[str, Any]:
    found = by(rows, **match)
    if len(found) != 1:
        raise KeyError(f"{match}: {len(found)} rows")
    return found[0]


def best_law(rows: Sequence[Mapping[str, Any]], n: int, key: str, lowest: bool = True) -> str:
    cands = [(num(r[key]), r["law"]) for r in by(rows, N=n) if math.isfinite(num(r[key]))]
    if not cands:
        return "none"
    return (min if lowest else max)(cands)[1]


def section_smoothness(sweep: Sequence[Mapping[str, Any]], ns: Sequence[int],
                       scen: Mapping[str, Mapping[str, Any]]) -> str:
    key = "setpoint_jerk_rms"
    first = ns[0]
    at_first = by(sweep, N=first)
    winner = best_law(sweep, first, key)
    wins = {law: [n for n in ns if best_law(sweep, n, key) == law] for law in LAWS}
    vals = ", ".join(f"{r['law']} {fmt(r[key])} m" for r in at_first)
    fin = [num(r[key]) for r in at_first if math.isfinite(num(r[key]))]
    spread = (f"; the roughest is {max(fin) / min(fin):.3g} times as rough"
              if fin and min(fin) > 0 else "")
    lines = [
        f"- The smoothest law by `{key}` at N = {first} is **{winner}** ({vals}{spread}).",
        "- Smoothest per size: " + "; ".join(
            f"{law} at N = {nlist(w)}" for law, w in wins.items() if w) + ".",
    ]
    pick = [s for s in ("fig11_original", "fig13_exact", "fig37_mixing") if s in scen]
    if pick:
        lines.append("- In the thesis scenarios: " + ", ".join(
            f"{s} ({scen[s]['law']}) {fmt(scen[s][key])} m" for s in pick) + ".")
    worst = max(ns, key=lambda n: max(num(r[key]) for r in by(sweep, N=n)))
    lines.append(f"- The roughest command of the sweep is at N = {worst}: " + ", ".join(
        f"{r['law']} {fmt(r[key])} m" for r in by(sweep, N=worst)) + ".")
    return "\n".join(lines)


def section_shape(sweep: Sequence[Mapping[str, Any]], ns: Sequence[int],
                  scen: Mapping[str, Mapping[str, Any]]) -> str:
    key = "formation_error_rms"
    first = ns[0]
    winner = best_law(sweep, first, key)
    wins = {law: [n for n in ns if best_law(sweep, n, key) == law] for law in LAWS}
    lines = [
        f"- At N = {first} the law that keeps the shape best (lowest `{key}`) is "
        f"**{winner}**: " + ", ".join(f"{r['law']} {fmt(r[key])} m (last 20 s "
                                      f"{fmt(r[LAST20])} m)" for r in by(sweep, N=first)) + ".",
        "- Best shape per size: " + "; ".join(
            f"{law} at N = {nlist(w)}" for law, w in wins.items() if w) + ".",
    ]
    safe_best = []
    for n in ns:
        ok = [r for r in by(sweep, N=n) if num(r["min_separation"]) >= COLLISION
              and math.isfinite(num(r[key]))]
        safe_best.append(f"N = {n}: " + (min(ok, key=lambda r: num(r[key]))["law"] if ok
                                         else "none (every law collides)"))
    lines.append("- `formation_error_rms` only looks at ring neighbours, so a folded ring can "
                 "score well while non-neighbours collide. Best shape among the runs without a "
                 f"collision (min_separation >= {COLLISION:g} m): " + "; ".join(safe_best) + ".")
    for law in LAWS:
        rs = by(sweep, law=law)
        lines.append(f"- {law}: `{key}` from {fmt(rs[0][key])} m at N = {rs[0]['N']} to "
                     f"{fmt(rs[-1][key])} m at N = {rs[-1]['N']}; the ring collides "
                     f"(min_separation < {COLLISION:g} m) at N = "
                     f"{nlist([r['N'] for r in rs if num(r['min_separation']) < COLLISION])}.")
    mix = [s for s in ("fig37_mixing", "fig38_mixing", "fig39_mixing") if s in scen]
    if mix:
        lines.append("- The formation weight w of the mixing law (figs. 37-39): " + ", ".join(
            f"w = {fmt(scen[s]['w'])}: {fmt(scen[s][key])} m" for s in mix) + ".")
    return "\n".join(lines)


def section_baseline(scen: Mapping[str, Mapping[str, Any]]) -> str:
    if "baseline_alone" not in scen or "fig37_mixing" not in scen:
        return "- (the baseline or fig37_mixing did not run)"
    b, f = scen["baseline_alone"], scen["fig37_mixing"]
    keys = ("formation_error_rms", LAST20, "min_separation", "centroid_error_rms",
            "target_visible_all", "pixel_error_rms", "setpoint_jerk_rms")
    rows = [(k, f[k], b[k], ratio_words(num(f[k]), num(b[k]))) for k in keys]
    fe_f, fe_b = num(f["formation_error_rms"]), num(b["formation_error_rms"])
    ms_f, ms_b = num(f["min_separation"]), num(b["min_separation"])
    ce_f, ce_b = num(f["centroid_error_rms"]), num(b["centroid_error_rms"])
    verdict = []
    if fe_b > fe_f:
        verdict.append(f"the shape: `formation_error_rms` {fmt(fe_f)} -> {fmt(fe_b)} m")
    if ms_b < ms_f:
        verdict.append(f"spacing: `min_separation` {fmt(ms_f)} -> {fmt(ms_b)} m"
                       + (" (a collision)" if ms_b < COLLISION else ""))
    if ce_b > ce_f:
        verdict.append(f"centring: `centroid_error_rms` {fmt(ce_f)} -> {fmt(ce_b)} m")
    lost = "; ".join(verdict) if verdict else "nothing measurable here"
    text = (
        "Same law and gains as fig37_mixing (mixing, w = 0, beta 1.5), but every follower "
        "is told `formationSize: 1`: no neighbour terms, no shared velocity.\n\n"
        + table(("metric", "formation (fig37_mixing)", "alone (baseline_alone)",
                 "alone / formation"), rows)
        + f"\n\n- Flying alone loses {lost}."
    )
    gain = []
    for k, lowest in (("target_visible_all", False), ("pixel_error_rms", True),
                      ("setpoint_jerk_rms", True)):
        vf, vb = num(f[k]), num(b[k])
        if math.isfinite(vf) and math.isfinite(vb) and ((vb < vf) if lowest else (vb > vf)):
            gain.append(f"`{k}` {fmt(vf)} -> {fmt(vb)}")
    if gain:
        text += " It does better at " + ", ".join(gain) + " (nothing pulls it off the target)."
    return text


def choice_stats(rows: Sequence[Mapping[str, Any]], law: str, yaw: str, ideal: str,
                 large: int) -> dict[str, Any]:
    rs = by(rows, law=law, yaw=yaw, ideal=ideal)
    big = [r for r in rs if r["N"] >= large]
    fe = [num(r["formation_error_rms"]) for r in big]
    fe20 = [num(r[LAST20]) for r in big]
    return {
        "law": law, "yaw": yaw, "ideal": ideal,
        "collide_N": [r["N"] for r in rs if num(r["min_separation"]) < COLLISION],
        "min_sep": min((num(r["min_separation"]) for r in rs), default=math.nan),
        "min_sep_large": min((num(r["min_separation"]) for r in big), default=math.nan),
        "fe_large": sum(fe) / len(fe) if fe else math.nan,
        "fe20_large": sum(fe20) / len(fe20) if fe20 else math.nan,
        "vis_large": (sum(num(r["target_visible_all"]) for r in big) / len(big)
                      if big else math.nan),
        "n_large": len(big),
    }


def section_ring(rows: Sequence[Mapping[str, Any]], ns: Sequence[int]) -> str:
    large = LARGE_N if max(ns) >= LARGE_N else max(ns)
    big_ns = [n for n in ns if n >= large]
    lines = [f"Averages over N = {nlist(big_ns)} (\"large N\"); a choice holds the ring when "
             f"no two UAVs come closer than {COLLISION:g} m and the neighbour distances stay "
             "near a.", ""]
    hdr = ("law", "yaw rule", "ideal target", f"mean formation_error_rms, N >= {large} [m]",
           f"mean {LAST20}, N >= {large} [m]", f"smallest min_separation, N >= {large} [m]",
           f"mean target_visible_all, N >= {large}")
    body, verdicts = [], []
    for law in CHOICE_LAWS:
        stats = [choice_stats(rows, law, y, i, large) for i in IDEAL_TARGETS for y in YAW_RULES]
        for s in stats:
            body.append((law, s["yaw"], s["ideal"], s["fe_large"], s["fe20_large"],
                         s["min_sep_large"], s["vis_large"]))
        safe = [s for s in stats if s["min_sep_large"] >= COLLISION]
        pool = safe or stats
        best = min(pool, key=lambda s: (s["fe_large"] if math.isfinite(s["fe_large"])
                                        else math.inf))
        dflt = next(s for s in stats if s["yaw"] == DEFAULT_YAW and s["ideal"] == DEFAULT_IDEAL)
        v = (f"- **{law}**: the best ring for N >= {large} is yaw rule **{best['yaw']}** with "
             f"ideal target **{best['ideal']}**: mean `formation_error_rms` "
             f"{fmt(best['fe_large'])} m, smallest `min_separation` "
             f"{fmt(best['min_sep_large'])} m")
        v += (f" ({len(safe)} of {len(stats)} choices stay collision-free at N >= {large})."
              if safe else " - but every choice collides at some N >= "
              f"{large}, so this is only the least bad one.")
        v += (f" The printed rule (yaw {DEFAULT_YAW}, ideal {DEFAULT_IDEAL}) gives "
              f"{fmt(dflt['fe_large'])} m and {fmt(dflt['min_sep_large'])} m.")
        verdicts.append(v)
        for y in YAW_RULES:
            a = next(s for s in stats if s["yaw"] == y and s["ideal"] == IDEAL_TARGETS[0])
            b = next(s for s in stats if s["yaw"] == y and s["ideal"] == IDEAL_TARGETS[1])
            if math.isfinite(a["fe_large"]) and math.isfinite(b["fe_large"]):
                better = IDEAL_TARGETS[1] if b["fe_large"] < a["fe_large"] else IDEAL_TARGETS[0]
                verdicts.append(
                    f"  - {law}, yaw {y}: ideal target {better} keeps the ring closer "
                    f"({IDEAL_TARGETS[0]} {fmt(a['fe_large'])} m vs {IDEAL_TARGETS[1]} "
                    f"{fmt(b['fe_large'])} m)."
                )
    return "\n".join(lines) + "\n" + table(hdr, body) + "\n\n" + "\n".join(verdicts)


def section_collisions(rows: Sequence[Mapping[str, Any]], sweep: Sequence[Mapping[str, Any]],
                       ns: Sequence[int]) -> str:
    body = []
    for law in CHOICE_LAWS:
        for i in IDEAL_TARGETS:
            for y in YAW_RULES:
                s = choice_stats(rows, law, y, i, LARGE_N)
                n_runs = len(by(rows, law=law, yaw=y, ideal=i))
                body.append((law, y, i, f"{len(s['collide_N'])} of {n_runs}",
                             nlist(s["collide_N"]), s["min_sep"]))
    for law in LAWS:
        rs = by(sweep, law=law)
        if law in CHOICE_LAWS or not rs:
            continue
        cn = [r["N"] for r in rs if num(r["min_separation"]) < COLLISION]
        body.append((law, DEFAULT_YAW, "(pixel error)", f"{len(cn)} of {len(rs)}", nlist(cn),
                     min(num(r["min_separation"]) for r in rs)))
    free = [(r[0], r[1], r[2]) for r in body if r[3].startswith("0 of")]
    text = (f"Sizes N in {nlist(list(ns))} with `min_separation` below {COLLISION:g} m "
            f"(the original law only at the sweep's sizes, {nlist(SWEEP_N_USED)}):\n\n")
    text += table(("law", "yaw rule", "ideal target", "sizes colliding", "N colliding",
                   "smallest min_separation [m]"), body)
    text += "\n\n- Collision-free at every size: " + (
        "; ".join(f"{law} with yaw {y}, ideal {i}" for law, y, i in free) if free else "none"
    ) + "."
    return text


def sanity(all_rows: Sequence[Mapping[str, Any]]) -> str:
    """Flags for results that look physically wrong (a law that never moves, ...)."""
    flags = []
    for r in all_rows:
        name = r.get("name", "?")
        tt, ct = num(r.get("target_travel")), num(r.get("centroid_travel"))
        if math.isfinite(tt) and tt > 1.0 and not ct > 0.5 * tt:
            flags.append(f"{name}: the formation centre travelled {fmt(ct)} m while the "
                         f"target travelled {fmt(tt)} m")
        if num(r.get("target_visible_any")) < 0.5:
            flags.append(f"{name}: the target is seen by some UAV only "
                         f"{fmt(r['target_visible_any'])} of the time")
        if num(r.get("max_speed")) > 15.0:
            flags.append(f"{name}: a UAV reaches {fmt(r['max_speed'])} m/s")
    seen, out = set(), []
    for f in flags:
        if f not in seen:
            seen.add(f)
            out.append(f"- {f}")
    return "\n".join(out) if out else ("- No run has a formation centre that travels less "
                                       "than half the target's path, loses the target more "
                                       "than half the time, or exceeds 15 m/s.")


# ------------------------------------------------------------------------------ output



def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (f"{os.cpu_count()} cores ({cpu}), {platform.system()} {platform.release()}, "
            f"Python {platform.python_version()}")


def load_average() -> str:
    try:
        return " ".join(f"{x:.1f}" for x in os.getloadavg())
    except OSError:
        return "?"


def shell(cmd: Sequence[str]) -> str:
    try:
        return subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT,
                              timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def keep_notes(path: Path) -> str:
    """The hand-written block of an existing results.md (markers included)."""
    if path.exists():
        text = path.read_text(encoding="utf-8")
        a, b = text.find(BEGIN_NOTES), text.find(END_NOTES)
        if 0 <= a < b:
            return text[a:b + len(END_NOTES)]
    return f"{BEGIN_NOTES}\n{DEFAULT_NOTES}{END_NOTES}"


def keep_tail(path: Path) -> str:
    """Everything of an existing results.md after the hand-written block: the sections
    this script does not own (7 on, written by the benchmark scripts and by hand)."""
    text = path.read_text(encoding="utf-8") if path.exists() else ""
    at = text.find(END_NOTES)
    rest = text[at + len(END_NOTES):].strip("\n") if at >= 0 else ""
    return f"\n{rest}\n" if rest else ""


def main(argv: list[str] | None = None) -> int:
    global SWEEP_N_USED
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="output folder (default docs; "
                    "out/results_quick with --quick)")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--cache", default=None, help="formation-sweep folder of the runs: "
                    "kept, and a rerun skips the runs recorded there (default: a temporary "
                    "folder; use a new one after changing the code)")
    ap.add_argument("--quick", action="store_true",
                    help=f"smoke run: {QUICK_DURATION:g} simulated s, N in {QUICK_SWEEP_N}")
    args = ap.parse_args(argv)
    out = Path(args.out) if args.out else ROOT / ("out/results_quick" if args.quick else "docs")
    img = out / "img"
    img.mkdir(parents=True, exist_ok=True)
    wall0 = time.perf_counter()
    started = shell(["date"]) or time.strftime("%c")
    base = (f"duration={QUICK_DURATION:g}",) if args.quick else ()
    sweep_ns = QUICK_SWEEP_N if args.quick else SWEEP_N
    choice_ns = QUICK_CHOICE_N if args.quick else CHOICE_N
    SWEEP_N_USED = sweep_ns

    cache = Path(args.cache) if args.cache else Path(tempfile.mkdtemp(prefix="make_results-"))
    try:
        results = run_all(plan(base, sweep_ns, choice_ns), max(1, args.jobs), cache, img)
    finally:
        if not args.cache:
            shutil.rmtree(cache, ignore_errors=True)
    sim_wall = time.perf_counter() - wall0
    scen_rows = [r for r in results if r["group"] == "scenario"]
    scen = {r["name"]: r for r in scen_rows}
    sweep = sorted((r for r in results if r["group"] == "sweep"),
                   key=lambda r: (LAWS.index(r["law"]), r["N"]))
    choice = sorted((r for r in results if r["group"] == "choice"),
                    key=lambda r: (r["law"], r["N"]))

    # ---- plots
    from formation_follower.sim.plots import plot_comparison

    plot_comparison(sweep, img / "laws_vs_n.png", "N", list(SWEEP_KEYS),
                    "The three laws against N (default scenario, lockstep)")
    choice_pngs = {}
    for law in CHOICE_LAWS:
        for ideal in IDEAL_TARGETS:
            rs = [dict(r, yaw_rule=r["yaw"]) for r in by(choice, law=law, ideal=ideal)]
            p = img / f"choices_{law}_{ideal}.png"
            plot_comparison(rs, p, "N", list(CHOICE_KEYS),
                            f"{law} law, ideal target {ideal}: the yaw rules", group_key="yaw_rule")
            choice_pngs[(law, ideal)] = p.name

    # ---- markdown
    md: list[str] = []
    cmd = "PYTHONPATH=. python " + shlex.join(["scripts/make_results.py", *sys.argv[1:]]) \
        if argv is None else "make_results.main(" + repr(argv) + ")"
    commit = shell(["git", "rev-parse", "--short", "HEAD"])
    dirty = bool(shell(["git", "status", "--porcelain", "--untracked-files=no"]))
    total_wall = time.perf_counter() - wall0
    md.append("# Results (lockstep simulation)\n")
    if args.quick:
        md.append(f"> **Smoke run** (`--quick`): {QUICK_DURATION:g} simulated seconds, "
                  f"N in {nlist(list(sweep_ns))}. Not the real results.\n")
    md.append(
        "Generated by `scripts/make_results.py`; do not edit by hand except between the "
        "hand-written markers (kept on a rerun).\n\n"
        f"- Command: `{cmd}` (from the repository root)\n"
        f"- Date: {started}\n"
        f"- Machine: {machine()}; {max(1, args.jobs)} worker process(es)\n"
        f"- Code: commit {commit or '?'}" + (" plus uncommitted changes" if dirty else "")
        + "\n"
        f"- Mode: lockstep (`formation-sim --mode lockstep`), {len(results)} table rows "
        f"from {DISTINCT_RUNS} distinct runs; simulations {sim_wall:.0f} s wall, "
        f"total {total_wall:.0f} s wall; the runs used {RUN_CPU:.0f} s CPU "
        f"(load average at the end {load_average()})\n"
    )
    md.append(
        "Contents:\n\n"
        "1. [Thesis scenarios](#1-thesis-scenarios)\n"
        "2. [The three laws against N](#2-the-three-laws-against-n)\n"
        "3. [Yaw rule and ideal target against N](#3-yaw-rule-and-ideal-target-against-n)\n"
        "4. [Answers](#4-answers)\n"
        "   - [Which law is smoother?](#which-law-is-smoother)\n"
        "   - [Which law keeps the shape?](#which-law-keeps-the-shape)\n"
        "   - [What does the baseline lose?](#what-does-the-baseline-lose)\n"
        "   - [Which yaw rule and ideal target hold the ring for large N?]"
        "(#which-yaw-rule-and-ideal-target-hold-the-ring-for-large-n)\n"
        "   - [Collisions per choice](#collisions-per-choice)\n"
        "5. [Sanity checks](#5-sanity-checks)\n"
        "6. [Notes](#6-notes)\n"
    )

    # 1
    from formation_follower.sim.metrics import METRIC_KEYS

    md.append("## 1. Thesis scenarios\n")
    md.append("Every file of `config/scenarios/` as it is, every metric of docs/design.md "
              f"section 4 plus `{LAST20}` (`formation_error_rms` over the last 20 s). "
              "Distances in metres, pixels, seconds.\n")
    hdr = ["scenario", "law", "N", *METRIC_KEYS, LAST20]
    md.append(table(hdr, ([r["name"], r["law"], r["N"], *[r[k] for k in METRIC_KEYS],
                           r[LAST20]] for r in scen_rows)))
    md.append("\n" + "\n".join(f"- `{n}`: {c}" for n, c in SCENARIOS) + "\n")
    plotted = list(PLOTTED)
    for name in plotted[:2]:
        if name not in scen:
            continue
        md.append(f"### {name}\n")
        md.append(f"{dict(SCENARIOS)[name]}.\n")
        for p in EMBEDDED_PLOTS:
            md.append(f"![{name} {p}](img/{PLOTTED[name]}/{p}.png)\n")
    others = [n for n in plotted[2:] if n in scen]
    if others:
        md.append("More plots: " + "; ".join(
            f"{n}: " + ", ".join(f"[{p}](img/{PLOTTED[n]}/{p}.png)" for p in
                                 ("trajectories", "setpoints", "neighbour_distances",
                                  "pixel_error")) for n in others) + ".\n")

    # 2
    md.append("## 2. The three laws against N\n")
    md.append("`default.yaml` (the thesis test run, a = 6 m) with `follower.file` = "
              "`thesis_original.yaml`, `thesis_exact.yaml` or `thesis_mixing.yaml` (the laws as "
              "printed) and `formation.size` = N; each "
              f"file's own gains and its yaw rule ({DEFAULT_YAW}, the printed (20)-(22)) "
              f"and ideal target ({DEFAULT_IDEAL}).\n")
    hdr = ["N", "law", *SWEEP_KEYS, LAST20, "centroid_error_max", "pixel_error_rms"]
    md.append(table(hdr, ([r["N"], r["law"], *[r[k] for k in SWEEP_KEYS], r[LAST20],
                           r["centroid_error_max"], r["pixel_error_rms"]]
                          for r in sorted(sweep, key=lambda r: (r["N"], LAWS.index(r["law"]))))))
    md.append("\n![the laws against N](img/laws_vs_n.png)\n")

    # 3
    md.append("## 3. Yaw rule and ideal target against N\n")
    md.append("`default.yaml` with the law's file, `formation.size` = N and "
              "`follower.overrides.yawRule` / `follower.overrides.idealTarget` set (docs/design.md "
              f"section 5). Yaw rules: {', '.join(YAW_RULES)} ((20)-(22) is "
              f"{DEFAULT_YAW}); ideal targets: {', '.join(IDEAL_TARGETS)}. Collision below "
              f"{COLLISION:g} m.\n")
    combos = [(y, i) for i in IDEAL_TARGETS for y in YAW_RULES]
    short = {"neighbours_midpoint": "midpoint", "formation_centre": "centre",
             "target": "target", "optical_axis": "axis"}
    chdr = ["N", *[f"{short[y]} / {short[i]}" for y, i in combos]]
    for law in CHOICE_LAWS:
        md.append(f"### {law} law\n")
        md.append("Columns: yaw rule / ideal target (midpoint = neighbours_midpoint, centre = "
                  "formation_centre, axis = optical_axis).\n")
        for key in CHOICE_KEYS + (LAST20,):
            md.append(f"`{key}` [m]:\n")
            body = []
            for n in choice_ns:
                row: list[Any] = [n]
                for y, i in combos:
                    r = one(choice, law=law, N=n, yaw=y, ideal=i)
                    v = fmt(r[key])
                    if key == "min_separation" and num(r[key]) < COLLISION:
                        v = f"**{v}**"
                    row.append(v)
                body.append(row)
            md.append(table(chdr, body) + "\n")
        for ideal in IDEAL_TARGETS:
            md.append(f"![{law}, ideal {ideal}](img/{choice_pngs[(law, ideal)]})\n")
        md.append("<details><summary>every metric of these runs</summary>\n")
        khdr = ["N", "yaw rule", "ideal target", "min_separation", "formation_error_rms",
                LAST20, "centroid_error_rms", "target_visible_all", "lost_time_max",
                "setpoint_jerk_rms", "target_estimate_error_rms"]
        md.append(table(khdr, ([r["N"], r["yaw"], r["ideal"], *[r[k] for k in khdr[3:]]]
                               for r in sorted(by(choice, law=law),
                                               key=lambda r: (r["N"], IDEAL_TARGETS.index(
                                                   r["ideal"]), YAW_RULES.index(r["yaw"]))))))
        md.append("\n</details>\n")

    # 4
    md.append("## 4. Answers\n")
    md.append("Written by the script from the numbers above (they change when the numbers "
              "do).\n")
    md.append("### Which law is smoother?\n")
    md.append(section_smoothness(sweep, sweep_ns, scen) + "\n")
    md.append("### Which law keeps the shape?\n")
    md.append(section_shape(sweep, sweep_ns, scen) + "\n")
    md.append("### What does the baseline lose?\n")
    md.append(section_baseline(scen) + "\n")
    md.append("### Which yaw rule and ideal target hold the ring for large N?\n")
    md.append(section_ring(choice, choice_ns) + "\n")
    md.append("### Collisions per choice\n")
    md.append(section_collisions(choice, sweep, choice_ns) + "\n")

    # 5
    md.append("## 5. Sanity checks\n")
    md.append("Computed per run from the log: the formation centre's path length against the "
              "target's, the fraction of time the target is seen by anyone, the fastest UAV.\n")
    md.append(sanity(results) + "\n")
    md.append(table(("scenario", "target travel [m]", "centroid travel [m]",
                     "max UAV speed [m/s]"),
                    ((r["name"], r["target_travel"], r["centroid_travel"], r["max_speed"])
                     for r in scen_rows)) + "\n")

    # 6
    results_md = out / "results.md"
    md.append("## 6. Notes\n")
    md.append(keep_notes(results_md) + "\n")
    # 7 on: the sections other scripts and people write, kept as they are
    tail = keep_tail(results_md)
    results_md.write_text("\n".join(md) + tail, encoding="utf-8")
    print(f"make_results: wrote {results_md} and {img}/ in {time.perf_counter() - wall0:.0f} s",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
