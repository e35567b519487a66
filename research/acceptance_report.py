#!/usr/bin/env python3
"""The goal table of issue 16's acceptance sweep, from ``formation-sweep``'s run table.

The sweep (``research/sweeps/acceptance_full.args``, or a subset such as
``acceptance_subset.args``) writes ``DIR/runs.csv``; this script reads one or more of
them and prints, per law and N, with collision avoidance on and off side by side:

- ``sep ok``: the fraction of runs in which no pair of live UAVs came closer than
  2.0 m (``min_separation`` >= 2.0; goal with avoidance on: 1.0, zero violations);
- ``gap ok``: the fraction of runs with ``bearing_gap_max`` <= 1.5 x 360 / N_live
  degrees, N_live = N minus the UAVs the run kills (goal: >= 0.95 for N <= 12);
- ``vis_all``: the mean of ``target_visible_all`` (goal: >= 0.9);
- ``vis_any``: the smallest ``target_visible_any`` (goal: 1.0).

A goal missed (avoidance on) is in bold; ``--misses`` lists the runs (law, N, path,
terrain, faults, seed) that miss the separation, gap or visibility goal of one run.
``--estimate`` adds the CPU time per run against N (``run_cpu``, the mean of the runs
of each N) and an estimate for the full grid (288 runs per N: 3 laws x 4 paths x 2
terrains x 2 fault settings x avoidance on/off x 3 seeds), the means interpolated
linearly in N.

Usage::

    python research/acceptance_report.py out/acceptance_subset/runs.csv [--misses]
        [--estimate]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd

#: Goals of the issue (avoidance on).
MIN_SEPARATION = 2.0  # m
GAP_FACTOR = 1.5  # x 360 / N_live
GAP_SHARE = 0.95  # of the runs with N <= 12
VISIBLE_ALL = 0.9
#: Sizes of the full grid, and its runs per size (see the module docstring).
FULL_SIZES = (3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 16, 24)
RUNS_PER_SIZE = 3 * 4 * 2 * 2 * 2 * 3
AVOID = "follower.overrides.collisionAvoidance"


def _doc(value) -> dict:
    if isinstance(value, dict):
        return value
    try:
        return json.loads(value) if isinstance(value, str) else {}
    except ValueError:
        return {}


def path_name(value) -> str:
    """thesis / circle / figure8 / stop-and-go from a ``target.path`` grid value."""
    p = _doc(value)
    kind = p.get("type", str(value))
    if kind != "waypoints":
        return kind
    return "stop-and-go" if len(p.get("pauses") or []) > 1 else "thesis"


def faults_name(value) -> str:
    """``off`` or ``on`` (any loss, latency, outliers or kill)."""
    f = _doc(value)
    on = any(float(f.get(k) or 0.0) > 0.0 for k in ("drop_rate", "latency", "outlier_rate"))
    return "on" if on or f.get("kill") else "off"


def load(paths: list[str]) -> pd.DataFrame:
    """The runs of every table, with the columns the goals need (N, N_live, path, ...)."""
    return load_frame(pd.concat([pd.read_csv(p) for p in paths], ignore_index=True))


def load_frame(df: pd.DataFrame) -> pd.DataFrame:
    """The ok runs of a run table, with the columns the goals need."""
    df = df[df["status"] == "ok"].copy()
    form = df["formation"].map(_doc) if "formation" in df else None
    df["N"] = form.map(lambda d: int(d["size"])) if form is not None else df["formation.size"]
    kills = (df["faults"].map(lambda v: len(_doc(v).get("kill") or [])) if "faults" in df
             else 0)
    df["N_live"] = df["N"] - kills
    df["path"] = df["target.path"].map(path_name) if "target.path" in df else "-"
    df["terrain_kind"] = (df["terrain"].map(lambda v: _doc(v).get("type", v))
                          if "terrain" in df else "flat")
    df["fault"] = df["faults"].map(faults_name) if "faults" in df else "off"
    df["avoid"] = df[AVOID].map(lambda v: "on" if str(v).lower() == "true" else "off")
    df["sep_ok"] = df["min_separation"] >= MIN_SEPARATION
    df["gap_goal"] = GAP_FACTOR * 360.0 / df["N_live"]
    df["gap_ok"] = df["bearing_gap_max"] <= df["gap_goal"]
    return df


def _cells(part: pd.DataFrame, n: int, bold: bool) -> list[str]:
    if part.empty:
        return ["-"] * 5
    sep, gap = part["sep_ok"].mean(), part["gap_ok"].mean()
    va, vy = part["target_visible_all"].mean(), part["target_visible_any"].min()

    def mark(text: str, ok: bool) -> str:
        return text if ok or not bold else f"**{text}**"

    return [str(len(part)), mark(f"{sep:.2f}", sep >= 1.0),
            mark(f"{gap:.2f}", gap >= GAP_SHARE or n > 12),
            mark(f"{va:.3f}", va >= VISIBLE_ALL), mark(f"{vy:.3f}", vy >= 1.0)]


def goal_table(df: pd.DataFrame) -> str:
    """The markdown goal table: law x N rows, avoidance on | off columns."""
    head = ["law", "N"] + [f"{c} ({a})" for a in ("on", "off")
                           for c in ("runs", "sep ok", "gap ok", "vis_all", "vis_any")]
    out = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for law in dict.fromkeys(df["law"]):
        for n in sorted(df.loc[df["law"] == law, "N"].unique()):
            part = df[(df["law"] == law) & (df["N"] == n)]
            row = [law, str(n)]
            row += _cells(part[part["avoid"] == "on"], int(n), bold=True)
            row += _cells(part[part["avoid"] == "off"], int(n), bold=False)
            out.append("| " + " | ".join(row) + " |")
    return "\n".join(out)


def misses(df: pd.DataFrame, avoid: str = "on") -> str:
    """The runs (avoidance ``avoid``) that miss a goal of one run, one line each."""
    rows = []
    sel = df[df["avoid"] == avoid].sort_values(["law", "N", "path", "fault", "seed"])
    for _, r in sel.iterrows():
        why = []
        if not r["sep_ok"]:
            why.append(f"min_separation {r['min_separation']:.2f} m")
        if not r["gap_ok"]:
            why.append(f"gap {r['bearing_gap_max']:.0f} > {r['gap_goal']:.0f} deg")
        if r["target_visible_all"] < VISIBLE_ALL:
            why.append(f"vis_all {r['target_visible_all']:.2f}")
        if r["target_visible_any"] < 1.0:
            why.append(f"vis_any {r['target_visible_any']:.3f}")
        if why:
            rows.append(f"- {r['law']} N={r['N']} {r['path']} {r['terrain_kind']} faults "
                        f"{r['fault']} seed {r['seed']}: {'; '.join(why)}")
    return "\n".join(rows) or "- none"


def estimate(df: pd.DataFrame) -> str:
    """CPU seconds per run against N and the full grid's CPU hours: the measured means,
    interpolated linearly between the measured N (and extended linearly from the last
    two beyond them)."""
    per_n = df.groupby("N")["run_cpu"].mean()
    lines = ["| N | runs | CPU s per run (mean) |", "| --- | --- | --- |"]
    lines += [f"| {n} | {int((df['N'] == n).sum())} | {v:.1f} |" for n, v in per_n.items()]
    ns, cpu = np.asarray(per_n.index, dtype=float), per_n.to_numpy(dtype=float)

    def at(n: float) -> float:
        if len(ns) > 1 and (n < ns[0] or n > ns[-1]):
            i = (0, 1) if n < ns[0] else (-2, -1)
            slope = (cpu[i[1]] - cpu[i[0]]) / (ns[i[1]] - ns[i[0]])
            return float(cpu[i[0]] + slope * (n - ns[i[0]]))
        return float(np.interp(n, ns, cpu))

    fit = {n: at(n) for n in FULL_SIZES}
    total = sum(v * RUNS_PER_SIZE for v in fit.values())
    lines += ["", "Per run (interpolated): " + ", ".join(f"N={n}: {v:.1f} s"
                                                      for n, v in fit.items()),
              f"Full grid: {RUNS_PER_SIZE * len(FULL_SIZES)} runs, about {total / 3600:.1f} "
              f"CPU hours ({total / 3600 / 2:.1f} h on 2 cores)."]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Print the goal table (and the misses, the estimate)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("tables", nargs="+", help="runs.csv of formation-sweep (one or more)")
    ap.add_argument("--misses", action="store_true", help="list the runs that miss a goal")
    ap.add_argument("--estimate", action="store_true", help="CPU per run, full-grid hours")
    a = ap.parse_args(argv)
    missing = [p for p in a.tables if not Path(p).is_file()]
    if missing:
        print(f"acceptance_report: no such table: {missing[0]}", file=sys.stderr)
        return 2
    df = load(a.tables)
    print(goal_table(df))
    if a.misses:
        print("\nRuns with avoidance on that miss a goal:\n" + misses(df))
    if a.estimate:
        print("\n" + estimate(df))
    return 0


if __name__ == "__main__":
    sys.exit(main())
