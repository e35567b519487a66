#!/usr/bin/env python3
"""The speed sweep: its argument files and its report (docs/research/speed_sweep.md).

The grid: N = 3, 6, 12 (each at the altitude that puts the target at the principal
point of the even ring), the three shipped law files, five paths (a straight line, the
25 m circle, a figure-8 of size 60 m, a 30 m square with a 3 s stop at each corner, a
seeded random path in an 80 m square), 1-6 m/s with the fast constraint set and 1-3 m/s
with the medium one; 1 px noise, 5 % loss, 30 ms latency (research/sweeps/speed.yaml);
seeds 0-1 without a kill and seed 2 with uav2 killed at 20 s, so a UAV dies in a third
of the runs. Four ``formation-sweep`` calls, each resumable::

    PYTHONPATH=. python research/speed_sweep.py args
    for part in fast fast_kill medium medium_kill; do
      nice -n 10 formation-sweep research/sweeps/speed.yaml --out out/speed/$part \\
        --workers 1 --no-plots @research/sweeps/speed_$part.args; done
    PYTHONPATH=. python research/speed_sweep.py report out/speed/*/runs.csv

``report`` writes docs/research/speed_sweep.md (the tables) and
docs/research/img/speed_sweep.png (the plot) from the run tables.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
SWEEPS = ROOT / "research" / "sweeps"
DOC = ROOT / "docs" / "research" / "speed_sweep.md"
PLOT = ROOT / "docs" / "research" / "img" / "speed_sweep.png"
SIZES = {3: 5.79, 6: 7.93, 12: 12.64}  # N: altitude (core/camera/ring_altitude.py)
LAWS = ("original", "exact", "mixing")
SPEEDS = {"fast": (1, 2, 3, 4, 5, 6), "medium": (1, 2, 3)}
PATHS = ("straight", "circle", "figure8", "square", "random")
DURATION, SIDE = 40.0, 30.0  # s; m, the square's
KILL = "[{uav: 2, at: 20.0}]"
MIN_SEPARATION, GAP_FACTOR, VISIBLE = 2.0, 1.5, 0.9


def path_value(path: str, v: float) -> str:
    """The ``target.path`` grid value of ``path`` at ``v`` m/s (YAML flow mapping)."""
    if path == "straight":
        return f"{{type: waypoints, points: [[0.0, 0.0], [{v * DURATION + 50:.0f}.0, 0.0]], " \
               f"speed: {v}, pauses: [], max_accel: 2.0}}"
    if path == "circle":
        return f"{{type: circle, center: [-25.0, 0.0], radius: 25.0, speed: {v}, max_accel: 2.0}}"
    if path == "figure8":
        return f"{{type: figure8, center: [0.0, 0.0], size: 60.0, speed: {v}, max_accel: 2.0}}"
    if path == "square":  # a stop of 3 s at each corner (the instant-start path's times)
        leg = SIDE / v
        pauses = ", ".join(f"[{k * leg + 3.0 * (k - 1):.3f}, 3.0]" for k in (1, 2, 3))
        return (f"{{type: waypoints, points: [[0.0, 0.0], [{SIDE}, 0.0], [{SIDE}, {SIDE}], "
                f"[0.0, {SIDE}], [0.0, 0.0]], speed: {v}, pauses: [{pauses}], max_accel: 2.0}}")
    return f"{{type: random, speed: {v}, area: [80.0, 80.0], max_accel: 2.0}}"


def args_text(cset: str, kill: bool, sizes_of: tuple[int, ...] = tuple(SIZES),
              laws: tuple[str, ...] = LAWS, speeds: tuple[int, ...] | None = None) -> str:
    """One argument file of the sweep (by default the whole grid of ``cset``)."""
    sizes = ",".join(f"{{size: {n}, side: 6.0, altitude: {SIZES[n]}}}" for n in sizes_of)
    paths = ",".join(path_value(p, float(v)) for p in PATHS
                     for v in (SPEEDS[cset] if speeds is None else speeds))
    kill_value = KILL if kill else "[]"
    faults = f"{{drop_rate: 0.05, latency: 0.03, outlier_rate: 0.0, kill: {kill_value}}}"
    return "\n".join([
        f"# The speed sweep, the {cset} set, {'seed 2, uav2 killed' if kill else 'seeds 0-1'}"
        " (research/speed_sweep.py writes this file; docs/research/speed_sweep.md).",
        f"--grid=formation={sizes}",
        "--grid=follower.file=" + ",".join(f"{law}.yaml" for law in laws),
        f"--grid=tracker={{constraints: {cset}}}",
        f"--grid=faults={faults}",
        f"--grid=target.path={paths}",
        f"--seeds={'2' if kill else '0-1'}", ""])


# The faults subset (docs/research/speed.md, "Faults at speed"): the laws and sizes that
# missed with faults, at 50 % and 75 % of v_lim (the kill: the speeds of its first misses)
FAULTS_SUBSET = {"speed_faults_fast": ("fast", False, (3, 6), (4, 6)),
                 "speed_faults_fast_kill": ("fast", True, (6,), (3, 6)),
                 "speed_faults_medium_kill": ("medium", True, (6,), (1, 3))}


def write_args() -> list[Path]:
    """research/sweeps/speed_{fast,medium}{,_kill}.args and the faults subset's."""
    out = []
    for cset in SPEEDS:
        for kill in (False, True):
            p = SWEEPS / f"speed_{cset}{'_kill' if kill else ''}.args"
            p.write_text(args_text(cset, kill), encoding="utf-8")
            out.append(p)
    for name, (cset, kill, sizes, speeds) in FAULTS_SUBSET.items():
        p = SWEEPS / f"{name}.args"
        p.write_text(args_text(cset, kill, sizes, ("original", "exact"), speeds),
                     encoding="utf-8")
        out.append(p)
    return out


def classify(row: pd.Series) -> dict:
    """N, constraint set, path name, speed and whether a UAV is killed, from a run's row."""
    path = json.loads(row["target.path"])
    name = {"circle": "circle", "figure8": "figure8", "random": "random"}.get(path["type"])
    if name is None:
        name = "square" if len(path["points"]) > 2 else "straight"
    faults = json.loads(row["faults"])
    return {"N": json.loads(row["formation"])["size"],
            "set": json.loads(row["tracker"])["constraints"], "path": name,
            "speed": float(path["speed"]), "killed": bool(faults["kill"])}


def load(paths: list[Path]) -> pd.DataFrame:
    """The runs of the run tables, with the goal columns."""
    df = pd.concat([pd.read_csv(p) for p in paths], ignore_index=True)
    df = df[df["status"] == "ok"].copy()
    df = pd.concat([df, df.apply(classify, axis=1, result_type="expand")], axis=1)
    live = df["N"] - df["killed"].astype(int)
    df["sep_ok"] = df["min_separation"] >= MIN_SEPARATION
    df["gap_ok"] = df["bearing_gap_max"] <= GAP_FACTOR * 360.0 / live
    df["vis_ok"] = df["target_visible_all"] >= VISIBLE
    df["ok"] = df["sep_ok"] & df["gap_ok"] & df["vis_ok"]
    return df


def speed_table(df: pd.DataFrame, cset: str, path: str) -> str:
    """Rows law x N, a column per speed: mean target_visible_all over the seeds, and the
    goals any of its runs missed (s: separation, g: gap, v: visibility)."""
    sub = df[(df["set"] == cset) & (df["path"] == path)]
    speeds = sorted(sub["speed"].unique())
    head = ["law", "N", *(f"{s:g} m/s" for s in speeds)]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for law in LAWS:
        for n in sorted(sub["N"].unique()):
            cells = [law, str(n)]
            for s in speeds:
                runs = sub[(sub["law"] == law) & (sub["N"] == n) & (sub["speed"] == s)]
                cells.append(cell_text(runs))
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def passes_up_to(sub: pd.DataFrame) -> str:
    """The highest speed up to which every run of ``sub`` passed, its fraction of the
    paths' v_lim (the smallest of the paths) and the first run that missed."""
    best, first = 0.0, ""
    for s in sorted(sub["speed"].unique()):
        at = sub[sub["speed"] == s]
        if not at["ok"].all():
            first = f", first miss {at[~at['ok']].iloc[0]['path']} {s:g} m/s"
            break
        best = s
    if not best:
        return f"none{first}"
    frac = sub[sub["speed"] == best]["v_lim_fraction"].max()
    return f"{best:g} m/s ({frac:.0%}){first}"


def envelope_table(df: pd.DataFrame) -> str:
    """Per law, N and set, without and with the kill: where every path passes."""
    lines = ["| law | N | set | no kill: every path passes up to | with a kill |",
             "| --- | --- | --- | --- | --- |"]
    for law in LAWS:
        for n in sorted(df["N"].unique()):
            for cset in SPEEDS:
                sub = df[(df["law"] == law) & (df["N"] == n) & (df["set"] == cset)]
                if sub.empty:
                    continue
                cells = [passes_up_to(sub[sub["killed"] == k]) for k in (False, True)]
                lines.append(f"| {law} | {n} | {cset} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def plot(df: pd.DataFrame, out: Path) -> None:
    """target_visible_all (mean over seeds) against speed: a row per path, a column per N,
    a line per law and set (fast solid, medium dashed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sizes = sorted(df["N"].unique())
    fig, axes = plt.subplots(len(PATHS), len(sizes), figsize=(3.2 * len(sizes), 2.1 * len(PATHS)),
                             sharex=True, sharey=True, squeeze=False)
    for i, path in enumerate(PATHS):
        for j, n in enumerate(sizes):
            ax = axes[i][j]
            for k, law in enumerate(LAWS):
                for cset, style in (("fast", "-"), ("medium", "--")):
                    sub = df[(df["path"] == path) & (df["N"] == n) & (df["law"] == law)
                             & (df["set"] == cset)]
                    if sub.empty:
                        continue
                    g = sub.groupby("speed")["target_visible_all"].mean()
                    ax.plot(g.index, g.values, style, color=f"C{k}", marker=".",
                            label=f"{law} ({cset})")
            ax.axhline(VISIBLE, color="grey", lw=0.7, ls=":")
            ax.set_title(f"{path}, N = {n}", fontsize=8)
            ax.set_ylim(0.0, 1.02)
    for ax in axes[-1]:
        ax.set_xlabel("target speed [m/s]")
    for row in axes:
        row[0].set_ylabel("all see it")
    axes[0][0].legend(fontsize=6, ncol=2)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)


def report(tables: list[Path]) -> str:
    """The markdown of docs/research/speed_sweep.md from the run tables."""
    df = load(tables)
    plot(df, PLOT)
    parts = [
        "# The speed sweep\n",
        "<!-- Generated by `PYTHONPATH=. python research/speed_sweep.py report "
        "out/speed/*/runs.csv` from the four sweeps of research/speed_sweep.py. "
        "Do not edit by hand. -->\n",
        f"{len(df)} lockstep runs of {DURATION:g} s (research/sweeps/speed.yaml: 1 px noise, "
        "5 % loss, 30 ms latency; uav2 killed at 20 s in the seed-2 runs, a third). A run "
        f"passes when no pair came closer than {MIN_SEPARATION:g} m, the bearing gap at the "
        f"end is at most {GAP_FACTOR:g} x 360 / N_live and every camera saw the target "
        f">= {VISIBLE:.0%} of the run. Cells: the mean `target_visible_all` over the three "
        "seeds; in bold with the goals a run missed (s separation, g gap, v visibility).\n",
        "## Where every path passes\n", envelope_table(df), "",
        "![visibility against speed](img/speed_sweep.png)\n"]
    for cset in SPEEDS:
        for path in PATHS:
            if ((df["set"] == cset) & (df["path"] == path)).any():
                parts += [f"## {path}, {cset} set\n", speed_table(df, cset, path), ""]
    return "\n".join(parts)


def cell_text(runs: pd.DataFrame) -> str:
    """The mean target_visible_all of ``runs`` and the goals any missed (bold when one did)."""
    if runs.empty:
        return ""
    miss = "".join(c for c, k in (("s", "sep_ok"), ("g", "gap_ok"), ("v", "vis_ok"))
                   if not runs[k].all())
    cell = f"{runs['target_visible_all'].mean():.2f}"
    return f"**{cell} {miss}**" if miss else cell


def compare_table(before: pd.DataFrame, after: pd.DataFrame) -> str:
    """Every cell of ``after`` (law, N, set, kill, path, speed) beside the same in ``before``:
    mean target_visible_all over the seeds and the goals missed, then the pass count."""
    keys = ["law", "N", "set", "killed", "path", "speed"]
    lines = ["| law | N | set | kill | path | m/s | before | after |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    counts = [0, 0, 0]
    for key, runs in after.groupby(keys, sort=True):
        law, n, cset, killed, path, speed = key
        old = before
        for k, v in zip(keys, key, strict=True):
            old = old[old[k] == v]
        counts[0] += 1
        counts[1] += bool(not old.empty and old["ok"].all())
        counts[2] += bool(runs["ok"].all())
        lines.append(f"| {law} | {n} | {cset} | {'yes' if killed else 'no'} | {path} | "
                     f"{speed:g} | {cell_text(old)} | {cell_text(runs)} |")
    lines.append(f"\nCells passing (every seed): before {counts[1]} of {counts[0]}, "
                 f"after {counts[2]} of {counts[0]}.")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("args", help="write research/sweeps/speed_*.args")
    rep = sub.add_parser("report", help="write docs/research/speed_sweep.md and its plot")
    rep.add_argument("tables", nargs="+", type=Path, help="the sweeps' runs.csv")
    cmp = sub.add_parser("compare", help="print the cells of AFTER beside BEFORE's (markdown)")
    cmp.add_argument("--before", nargs="+", type=Path, required=True, help="runs.csv")
    cmp.add_argument("--after", nargs="+", type=Path, required=True, help="runs.csv")
    a = ap.parse_args(argv)
    if a.cmd == "compare":
        print(compare_table(load(a.before), load(a.after)))
        return 0
    if a.cmd == "args":
        for p in write_args():
            print(p.relative_to(ROOT))
        return 0
    DOC.write_text(report(a.tables), encoding="utf-8")
    print(f"{DOC.relative_to(ROOT)}, {PLOT.relative_to(ROOT)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
