"""The comparison plot: metrics against a parameter (typically N), one line per law."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from formation_follower.sim.analysis.plot_style import DPI, line_style, no_data

__all__ = ["comparison_series", "plot_comparison"]

#: Units of the metric keys of ``metrics.json`` (axis labels of :func:`plot_comparison`).
_METRIC_UNITS = {
    "target_visible_any": "fraction",
    "target_visible_all": "fraction",
    "lost_time_max": "s",
    "pixel_error_rms": "px",
    "centroid_error_rms": "m",
    "centroid_error_max": "m",
    "formation_error_rms": "m",
    "min_separation": "m",
    "target_estimate_error_rms": "m",
    "setpoint_jerk_rms": "m",
    "sim_time": "s",
    "wall_time": "s",
    "realtime_factor": "sim s / wall s",
}


def _number(value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        return math.nan
    return v if math.isfinite(v) else math.nan


def comparison_series(
    rows: Sequence[Mapping[str, Any]], x_key: str, y_key: str, group_key: str = "law"
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per group, in order of appearance: sorted ``x_key`` values, ``y_key`` (NaN if missing)."""
    groups: dict[str, list[tuple[float, float]]] = {}
    for row in rows:
        g = str(row.get(group_key, ""))
        groups.setdefault(g, []).append((_number(row.get(x_key)), _number(row.get(y_key))))
    out = {}
    for g, pts in groups.items():
        pts = sorted((p for p in pts if not math.isnan(p[0])), key=lambda p: p[0])
        arr = np.array(pts, dtype=float).reshape(-1, 2)
        out[g] = (arr[:, 0], arr[:, 1])
    return out


def _axis_label(key: str) -> str:
    unit = _METRIC_UNITS.get(key)
    if key == "N":
        return "N (formation size)"
    return f"{key} [{unit}]" if unit else key


def plot_comparison(
    rows: Sequence[Mapping[str, Any]],
    out_path: str | os.PathLike[str],
    x_key: str,
    y_keys: str | Sequence[str],
    title: str,
    group_key: str = "law",
) -> Path:
    """Plot metrics against a parameter with one line per law, into the PNG ``out_path``.

    ``rows``: one mapping per run (``{"law": "mixing", "N": 6, ...}``), a missing value
    leaves a gap; one panel per ``y_keys`` entry, sharing the x axis.
    """
    keys = [y_keys] if isinstance(y_keys, str) else list(y_keys)
    if not keys:
        raise ValueError("plot_comparison y_keys = []: must name at least one metric")
    fig = Figure(figsize=(7.5, 1.0 + 2.6 * len(keys)), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    fig.suptitle(title, fontsize=12)
    axes = np.atleast_1d(fig.subplots(len(keys), 1, sharex=True, squeeze=False)[:, 0])
    xs_all: list[float] = []
    markers = "osD^v<>ph*"
    for ax, key in zip(axes, keys, strict=True):
        series = comparison_series(rows, x_key, key, group_key)
        for n, (g, (x, y)) in enumerate(series.items()):
            xs_all.extend(x.tolist())
            # hollow markers and distinct dashes keep coinciding laws visible
            ax.plot(x, y, marker=markers[n % len(markers)], markerfacecolor="none",
                    markersize=7 + 1.5 * (n % 3), linestyle=line_style(n), linewidth=1.4,
                    label=g, gid=g)
        ax.set_ylabel(_axis_label(key))
        ax.grid(True, alpha=0.35)
        if series:
            ax.legend(title=group_key, fontsize=9, title_fontsize=9, loc="best")
        else:
            no_data(ax, "no data")
    axes[-1].set_xlabel(_axis_label(x_key))
    if xs_all and all(float(x).is_integer() for x in xs_all):
        axes[-1].set_xticks(sorted(set(xs_all)))
    p = Path(out_path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, format="png", dpi=DPI)
    return p
