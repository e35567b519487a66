"""The outputs of ``formation-sweep``: the run table, ``summary.md`` and the plots.

``runs.csv``/``.parquet``: a row per run (grid keys by dotted name, seed, law, key, status,
every metric, ``rejected.<reason>``, extras, wall/CPU s, worker). ``summary.md``: a table per
metric, a row per grid combination, a column per law, the mean (and min-max) over seeds.
``<metric>.png``: the mean against the first grid key. Units the metrics' (m, px, s).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from formation_follower.sim.analysis.metrics import METRIC_KEYS
from formation_follower.tools.sweep_grid import RunSpec

__all__ = ["VOLATILE_COLUMNS", "SUMMARY_METRICS", "run_rows", "write_tables",
           "summary_markdown", "write_plots", "comparable"]

#: Columns that change from one execution to the next (left out of any comparison).
VOLATILE_COLUMNS = ("wall_time", "realtime_factor", "run_wall", "run_cpu", "worker")
#: Metrics summarised and plotted (the rest of METRIC_KEYS are bookkeeping).
SUMMARY_METRICS = tuple(k for k in METRIC_KEYS
                        if k not in ("rejected", "sim_time", "wall_time", "realtime_factor"))


def run_rows(specs: Sequence[RunSpec], records: Sequence[Mapping[str, Any]]) -> list[dict]:
    """One flat row per run: the spec's columns, then its record's (see module doc)."""
    rows = []
    for spec, rec in zip(specs, records, strict=True):
        grid = {k: v if v is None or isinstance(v, (bool, int, float, str)) else
                json.dumps(v, sort_keys=True) for k, v in spec.grid}
        row: dict[str, Any] = {"scenario": spec.name, **grid, "seed": spec.seed,
                               "law": spec.law, "key": spec.key, "status": rec["status"],
                               "error": rec.get("error")}
        for k, v in rec["metrics"].items():
            if isinstance(v, Mapping):
                row.update({f"{k}.{kk}": vv for kk, vv in sorted(v.items())})
            else:
                row[k] = v
        row.update(rec.get("extras") or {})
        row["run_wall"] = rec.get("run_wall")
        row["run_cpu"] = rec.get("run_cpu")
        row["worker"] = rec.get("worker")
        rows.append(row)
    return rows


def _frame(rows: Sequence[Mapping[str, Any]]) -> pd.DataFrame:
    df = pd.DataFrame(list(rows))
    for col in df.columns:
        if col.startswith("rejected."):
            df[col] = df[col].fillna(0).astype("int64")
    return df


def write_tables(rows: Sequence[Mapping[str, Any]], out_dir: str | Path) -> pd.DataFrame:
    """Write ``runs.csv`` and ``runs.parquet``; return the table.

    A column mixing text and numbers (a grid of YAML values of both kinds) is written
    as text in the parquet file.
    """
    out = Path(out_dir)
    df = _frame(rows)
    df.to_csv(out / "runs.csv", index=False)
    pq = df.copy()
    for col in pq.columns:
        kinds = {type(v) for v in pq[col] if v is not None and v == v}
        if len(kinds) > 1 and str in kinds:
            pq[col] = pq[col].map(lambda v: None if v is None or v != v else str(v))
    pq.to_parquet(out / "runs.parquet", index=False)
    return df


def comparable(df: pd.DataFrame) -> pd.DataFrame:
    """The table without :data:`VOLATILE_COLUMNS`, rows sorted by key (for equality)."""
    keep = [c for c in df.columns if c not in VOLATILE_COLUMNS]
    return df[keep].sort_values(["key", "seed"], kind="stable").reset_index(drop=True)


def _fmt(value: float) -> str:
    if value is None or not math.isfinite(value):
        return "-"
    return "0" if value == 0 else f"{value:.3g}"


def _row_keys(df: pd.DataFrame, grid_keys: Sequence[str]) -> list[str]:
    """Grid keys that vary within a law (a key that only follows the law, such as
    ``follower.file``, is already told by the column)."""
    keys = []
    for k in grid_keys:
        per_law = df.groupby("law")[k].nunique().max() if len(df) else 0
        if per_law > 1 or df["law"].nunique() <= 1:
            keys.append(k)
    return keys


def summary_markdown(df: pd.DataFrame, grid_keys: Sequence[str], title: str = "",
                     metrics: Sequence[str] = SUMMARY_METRICS) -> str:
    """``summary.md``: one table per metric, grid value x law, mean (min-max) over seeds."""
    ok = df[df["status"] == "ok"]
    seeds = sorted(df["seed"].unique().tolist())
    lines = [f"# formation-sweep: {title}".rstrip(": "), "",
             f"{len(df)} runs ({len(ok)} ok, {len(df) - len(ok)} failed); seeds "
             f"{', '.join(str(s) for s in seeds)}; grid "
             + ("; ".join(f"`{k}` = {', '.join(str(v) for v in df[k].unique())}"
                          for k in grid_keys) or "none")
             + ". Cells: mean over the seeds" + (" (min-max)" if len(seeds) > 1 else "") + ".",
             ""]
    rows_by = _row_keys(df, grid_keys)
    laws = list(dict.fromkeys(df["law"]))
    for metric in metrics:
        if metric not in ok.columns:
            continue
        lines += [f"## {metric}", ""]
        head = [*(rows_by or ["runs"]), *laws]
        lines.append("| " + " | ".join(head) + " |")
        lines.append("|" + " --- |" * len(head))
        groups = ok.groupby(rows_by, sort=False, dropna=False) if rows_by else [("all", ok)]
        for values, part in groups:
            values = values if isinstance(values, tuple) else (values,)
            cells = []
            for law in laws:
                v = pd.to_numeric(part.loc[part["law"] == law, metric], errors="coerce")
                v = v.dropna()
                if v.empty:
                    cells.append("-")
                elif len(seeds) > 1:
                    cells.append(f"{_fmt(v.mean())} ({_fmt(v.min())}-{_fmt(v.max())})")
                else:
                    cells.append(_fmt(v.mean()))
            lines.append("| " + " | ".join([*(str(x) for x in values), *cells]) + " |")
        lines.append("")
    return "\n".join(lines)


def write_plots(df: pd.DataFrame, grid_keys: Sequence[str], out_dir: str | Path,
                metrics: Sequence[str] = SUMMARY_METRICS, title: str = "") -> list[Path]:
    """``<metric>.png``: the mean over seeds against the first grid key, one line per
    value of the second (or per law); text values of the first key are plotted at their
    index 0, 1, ... (named in the title)."""
    from formation_follower.sim.analysis.comparison_plots import plot_comparison

    ok = df[df["status"] == "ok"]
    if not grid_keys or ok.empty:
        return []
    x, group = grid_keys[0], (grid_keys[1] if len(grid_keys) > 1 else "law")
    xs = list(dict.fromkeys(ok[x]))
    numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in xs)
    paths = []
    for metric in metrics:
        if metric not in ok.columns:
            continue
        means = []
        for (xv, gv), part in ok.groupby([x, group], sort=False):
            v = pd.to_numeric(part[metric], errors="coerce").mean()
            means.append({x: xv if numeric else xs.index(xv), group: gv, metric: v})
        note = "" if numeric else f" ({x}: {', '.join(f'{i} {v}' for i, v in enumerate(xs))})"
        paths.append(plot_comparison(means, Path(out_dir) / f"{metric}.png", x, [metric],
                                     f"{title}{note}".strip(), group_key=group))
    return paths
