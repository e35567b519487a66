#!/usr/bin/env python3
"""Regenerate ``docs/research/results.md`` and its ``img/*.png`` from lockstep simulations.

What it runs (all in the lockstep mode of ``formation-sim``: no ROS, no DDS):

1. every scenario file of ``config/scenarios/`` named in ``results_study.SCENARIOS`` -> one table
   row each with every metric of docs/running.md (metrics), and the plots of some of them
   (``img/<name>/trajectories.png``, ...);
2. N = 3, 4, 6, 8, 10, 12 with each law (``default.yaml`` with ``follower.file`` and
   ``formation.size`` set) -> a table and ``img/laws_vs_n.png``;
3. the choices of docs/laws.md (the decisions) for N = 3..12: the yaw rule (neighbours_midpoint,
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

The code beside this script (imported from the script's own folder, which Python puts first
on ``sys.path`` whatever the working directory): ``results_study.py`` (the scenarios, the
grids and the runs), ``results_text.py`` (number formatting, tables and the answers of
sections 1-5), ``results_notes.py`` (the kept hand-written block and tail); this file
assembles the markdown and the plots.

Usage::

    PYTHONPATH=. python research/make_results.py [--out docs/research] [--jobs 2] [--quick]
        [--cache DIR]

``--quick`` is a smoke run (10 simulated seconds, fewer sizes) written to
``out/results_quick`` unless ``--out`` is given.
"""

from __future__ import annotations

import argparse
import os
import platform
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from results_notes import keep_notes, keep_tail
from results_study import (
    CHOICE_KEYS,
    CHOICE_LAWS,
    CHOICE_N,
    COLLISION,
    DEFAULT_IDEAL,
    DEFAULT_YAW,
    EMBEDDED_PLOTS,
    IDEAL_TARGETS,
    LAST20,
    LAWS,
    PLOTTED,
    QUICK_CHOICE_N,
    QUICK_DURATION,
    QUICK_SWEEP_N,
    ROOT,
    SCENARIOS,
    SWEEP_KEYS,
    SWEEP_N,
    YAW_RULES,
    plan,
    run_all,
)
from results_text import (
    by,
    fmt,
    nlist,
    num,
    one,
    sanity,
    section_baseline,
    section_collisions,
    section_ring,
    section_shape,
    section_smoothness,
    table,
)

sys.path.insert(0, str(ROOT))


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


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="output folder (default docs/research; "
                    "out/results_quick with --quick)")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--cache", default=None, help="formation-sweep folder of the runs: "
                    "kept, and a rerun skips the runs recorded there (default: a temporary "
                    "folder; use a new one after changing the code)")
    ap.add_argument("--quick", action="store_true",
                    help=f"smoke run: {QUICK_DURATION:g} simulated s, N in {QUICK_SWEEP_N}")
    args = ap.parse_args(argv)
    default = "out/results_quick" if args.quick else "docs/research"
    out = Path(args.out) if args.out else ROOT / default
    img = out / "img"
    img.mkdir(parents=True, exist_ok=True)
    wall0 = time.perf_counter()
    started = shell(["date"]) or time.strftime("%c")
    base = (f"duration={QUICK_DURATION:g}",) if args.quick else ()
    sweep_ns = QUICK_SWEEP_N if args.quick else SWEEP_N
    choice_ns = QUICK_CHOICE_N if args.quick else CHOICE_N

    cache = Path(args.cache) if args.cache else Path(tempfile.mkdtemp(prefix="make_results-"))
    try:
        results, distinct_runs, run_cpu = run_all(plan(base, sweep_ns, choice_ns),
                                                  max(1, args.jobs), cache, img)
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
    from formation_follower.sim.analysis.plots import plot_comparison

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
    cmd = "PYTHONPATH=. python " + shlex.join(["research/make_results.py", *sys.argv[1:]]) \
        if argv is None else "make_results.main(" + repr(argv) + ")"
    commit = shell(["git", "rev-parse", "--short", "HEAD"])
    dirty = bool(shell(["git", "status", "--porcelain", "--untracked-files=no"]))
    total_wall = time.perf_counter() - wall0
    md.append("# Results (lockstep simulation)\n")
    if args.quick:
        md.append(f"> **Smoke run** (`--quick`): {QUICK_DURATION:g} simulated seconds, "
                  f"N in {nlist(list(sweep_ns))}. Not the real results.\n")
    md.append(
        "Generated by `research/make_results.py`; do not edit by hand except between the "
        "hand-written markers (kept on a rerun).\n\n"
        f"- Command: `{cmd}` (from the repository root)\n"
        f"- Date: {started}\n"
        f"- Machine: {machine()}; {max(1, args.jobs)} worker process(es)\n"
        f"- Code: commit {commit or '?'}" + (" plus uncommitted changes" if dirty else "")
        + "\n"
        f"- Mode: lockstep (`formation-sim --mode lockstep`), {len(results)} table rows "
        f"from {distinct_runs} distinct runs; simulations {sim_wall:.0f} s wall, "
        f"total {total_wall:.0f} s wall; the runs used {run_cpu:.0f} s CPU "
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
    from formation_follower.sim.analysis.metrics import METRIC_KEYS

    md.append("## 1. Thesis scenarios\n")
    md.append("Every file of `config/scenarios/` as it is, every metric of docs/running.md "
              f"(metrics) plus `{LAST20}` (`formation_error_rms` over the last 20 s). "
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
              "`follower.overrides.yawRule` / `follower.overrides.idealTarget` set (docs/laws.md, "
              f"the decisions). Yaw rules: {', '.join(YAW_RULES)} ((20)-(22) is "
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
    md.append(section_collisions(choice, sweep, choice_ns, sweep_ns) + "\n")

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
