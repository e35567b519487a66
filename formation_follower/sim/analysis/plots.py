"""Plots of a run, beside metrics.json: trajectories (thesis figures 11, 13a), uav1's setpoints
(13b), neighbour distances (36d), pixel error and detection, bearings around the target.

A killed UAV is a gap from its kill on; every plot copes with all-NaN data and N = 1.
"""

from __future__ import annotations

import math
import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from formation_follower.sim.analysis.bearings import bearings
from formation_follower.sim.analysis.comparison_plots import comparison_series, plot_comparison
from formation_follower.sim.analysis.metrics import RunLog
from formation_follower.sim.analysis.plot_data import (
    formation_centre,
    kill_times,
    live_positions,
    neighbour_distances,
)
from formation_follower.sim.analysis.plot_style import (
    DPI,
    TIME_FIGSIZE,
    add_legend,
    any_finite,
    line_style,
    mark_kills,
    new_figure,
    no_data,
    time_axis,
    uav_colours,
)

__all__ = [
    "PLOT_NAMES",
    "build_figures",
    "comparison_series",
    "formation_centre",
    "live_positions",
    "neighbour_distances",
    "plot_comparison",
    "write_plots",
]

#: The plots of :func:`write_plots`, in order (file stem of each PNG).
PLOT_NAMES = ("trajectories", "setpoints", "neighbour_distances", "pixel_error", "bearings")


def _trajectories(log: RunLog, title: str) -> Figure:
    pos = live_positions(log)
    centre = formation_centre(log)
    target = log.target
    xy = np.concatenate([pos[..., :2].reshape(-1, 2), target[:, :2], centre[:, :2]])
    xy = xy[np.isfinite(xy).all(axis=1)]
    if xy.size:
        w, h = np.ptp(xy, axis=0) + 2.0  # a 1 m margin each side
        ratio = float(np.clip(h / w, 0.3, 1.0))
    else:
        ratio = 0.75
    n_entries = 2 + (log.size if log.size <= 8 else 1) + 3
    legend_rows = math.ceil(n_entries / 5)
    fig = new_figure((9.0, 7.9 * ratio + 1.1 + 0.28 * legend_rows), title,
                     "trajectories (x-y plane)")
    ax = fig.add_subplot()
    handles = _paths(ax, log, pos, centre) + _end_markers(ax, log, pos, centre)
    ax.set_xlabel("x (east) [m]")
    ax.set_ylabel("y (north) [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.35)
    if not xy.size:
        no_data(ax, "no position data")
    fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 5),
               fontsize=9, frameon=False)
    return fig


def _paths(ax: Any, log: RunLog, pos: np.ndarray, centre: np.ndarray) -> list[Any]:
    """The UAVs', the target's and the formation centre's paths; their legend handles."""
    colours = uav_colours(log.size)
    handles: list[Any] = []
    per_uav_legend = log.size <= 8
    for i in range(log.size):
        (line,) = ax.plot(pos[:, i, 0], pos[:, i, 1], color=colours[i], linewidth=0.9,
                          alpha=0.55, label=f"uav{i + 1}", gid=f"uav{i + 1}", zorder=2)
        if per_uav_legend:
            handles.append(line)
    if not per_uav_legend and log.size:
        handles.append(Line2D([], [], color="0.5", linewidth=0.9, alpha=0.7,
                              label=f"uav1..uav{log.size}"))
    (tl,) = ax.plot(log.target[:, 0], log.target[:, 1], color="black", linewidth=2.0,
                    label="target", gid="target", zorder=4)
    (cl,) = ax.plot(centre[:, 0], centre[:, 1], color="tab:red", linewidth=1.8,
                    linestyle="--", label="formation centre (live UAVs)", gid="centroid",
                    zorder=5)
    return [tl, cl] + handles


def _path_ends(track: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The first and last finite (x, y) of a path."""
    ok = np.flatnonzero(np.isfinite(track[:, :2]).all(axis=1))
    if not ok.size:
        return None
    return track[ok[0], :2], track[ok[-1], :2]


def _end_markers(ax: Any, log: RunLog, pos: np.ndarray, centre: np.ndarray) -> list[Any]:
    """Start, end and killed markers of every path; their legend handles."""
    killed = {i for i, _ in kill_times(log)}
    starts, finals, kills = [], [], []
    for track in [log.target, centre]:
        e = _path_ends(track)
        if e:
            starts.append(e[0])
            finals.append(e[1])
    for i in range(log.size):
        e = _path_ends(pos[:, i])
        if e:
            starts.append(e[0])
            (kills if i in killed else finals).append(e[1])
    mk = {"linestyle": "none", "markersize": 7, "zorder": 6}
    handles: list[Any] = []
    if starts:
        s = np.array(starts)
        ax.plot(s[:, 0], s[:, 1], marker="o", markerfacecolor="white",
                markeredgecolor="black", gid="start", **mk)
        handles.append(Line2D([], [], marker="o", markerfacecolor="white",
                              markeredgecolor="black", label="start", **mk))
    if finals:
        f = np.array(finals)
        ax.plot(f[:, 0], f[:, 1], marker="s", color="black", gid="end", **mk)
        handles.append(Line2D([], [], marker="s", color="black", label="end", **mk))
    if kills:
        q = np.array(kills)
        ax.plot(q[:, 0], q[:, 1], marker="X", color="tab:red", markeredgecolor="black",
                gid="killed", **{**mk, "markersize": 9})
        handles.append(Line2D([], [], marker="X", color="tab:red", markeredgecolor="black",
                              label="killed", **{**mk, "markersize": 9}))
    return handles


def _setpoints(log: RunLog, title: str) -> Figure:
    fig = new_figure(TIME_FIGSIZE, title, "uav1 relative setpoint")
    ax = fig.add_subplot()
    if log.size:
        sp = np.where(log.alive[:, :1], log.setpoint[:, 0, :2], np.nan)
    else:
        sp = np.full((log.ticks, 2), np.nan)
    ax.plot(log.t, sp[:, 0], color="tab:blue", linewidth=1.3, label="x", gid="setpoint x")
    ax.plot(log.t, sp[:, 1], color="tab:orange", linewidth=1.3, label="y", gid="setpoint y")
    ax.axhline(0.0, color="0.6", linewidth=0.8)
    mark_kills(ax, log, with_label=True)
    ax.set_ylabel("setpoint in frame uav1/relative [m]")
    time_axis(ax, log)
    if not any_finite(sp):
        no_data(ax, "no setpoints from uav1")
    ax.legend(loc="best", fontsize=9)
    return fig


def _neighbours(log: RunLog, title: str) -> Figure:
    fig = new_figure(TIME_FIGSIZE, title, "mutual neighbour distances")
    ax = fig.add_subplot()
    time_axis(ax, log)
    if log.size < 2:
        no_data(ax, "single UAV: no neighbours")
        ax.set_ylabel("distance [m]")
        return fig
    dists = neighbour_distances(log)
    # one colour per pair: the ring's pairs, then those that close it after a loss
    colours = uav_colours(len(dists))
    for q, ((i, j), d) in enumerate(dists.items()):
        ax.plot(log.t, d, color=colours[q], linestyle=line_style(q), linewidth=1.3,
                label=f"uav{i + 1}-uav{j + 1}", gid=f"uav{i + 1}-uav{j + 1}")
    ax.axhline(log.side, color="black", linestyle="--", linewidth=1.2,
               label=f"ideal a = {log.side:g} m", gid="ideal")
    mark_kills(ax, log, with_label=True)
    ax.set_ylabel("distance between neighbours [m]")
    if not dists or not any_finite(*dists.values()):
        no_data(ax, "fewer than two live UAVs")
    add_legend(ax, len(dists) + 1 + len(kill_times(log)))
    return fig


def _pixel_error(log: RunLog, title: str) -> Figure:
    fig = new_figure((8.0, 6.0), title, "pixel error and detection")
    ax, ax2 = fig.subplots(2, 1, sharex=True, height_ratios=(2.2, 1.0))
    colours = uav_colours(log.size)
    seen = log.detected & log.alive
    norm = np.where(seen, np.linalg.norm(log.pixel_error, axis=2), np.nan)
    for i in range(log.size):
        ax.plot(log.t, norm[:, i], color=colours[i], linestyle=line_style(i), linewidth=1.0,
                label=f"uav{i + 1}",
                gid=f"uav{i + 1}")
    mark_kills(ax, log, with_label=True)
    ax.set_ylabel("|pixel error| [px]")
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.35)
    if not any_finite(norm):
        no_data(ax, "no detections")
    if log.size:
        add_legend(ax, log.size + len(kill_times(log)))

    n_live = log.alive.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(n_live > 0, seen.sum(axis=1) / n_live, np.nan)
    ax2.plot(log.t, frac, color="tab:green", linewidth=1.3, gid="fraction detecting",
             label="fraction of live UAVs detecting")
    ax2.fill_between(log.t, 0.0, np.nan_to_num(frac), color="tab:green", alpha=0.15,
                     linewidth=0)
    mark_kills(ax2, log, with_label=False)
    ax2.set_ylim(-0.05, 1.05)
    ax2.set_ylabel("detecting [fraction]")
    time_axis(ax2, log)
    ax.tick_params(labelbottom=False)
    return fig


def _bearings(log: RunLog, title: str) -> Figure:
    fig = new_figure(TIME_FIGSIZE, title, "bearings around the target")
    ax = fig.add_subplot()
    time_axis(ax, log)
    colours = uav_colours(log.size)
    b = np.where(log.alive, bearings(log.positions, log.target), np.nan)
    for i in range(log.size):
        # a gap where the bearing wraps from 360 to 0, not a vertical line across
        wrap = np.concatenate(([False], np.abs(np.diff(b[:, i])) > 180.0))
        ax.plot(log.t, np.where(wrap, np.nan, b[:, i]), color=colours[i],
                linestyle=line_style(i), linewidth=1.0, label=f"uav{i + 1}", gid=f"uav{i + 1}")
        hit = log.avoided[:, i] & log.alive[:, i]
        if hit.any():
            ax.plot(log.t[hit], b[hit, i], linestyle="none", marker=".", markersize=2.5,
                    color=colours[i], gid=f"avoided uav{i + 1}")
    mark_kills(ax, log, with_label=True)
    ax.set_ylim(0.0, 360.0)
    ax.set_yticks(np.arange(0.0, 361.0, 45.0))
    ax.set_ylabel("bearing from the target [deg, ccw from east]")
    if not any_finite(b):
        no_data(ax, "no live UAV or no target")
    if log.size:
        add_legend(ax, log.size + len(kill_times(log)))
    return fig


def build_figures(log: RunLog, title: str = "") -> dict[str, Figure]:
    """The figures of ``write_plots``, not saved, keyed by ``PLOT_NAMES``.

    Line gids: ``target``, ``centroid``, ``uav<i>`` (1-based), ``setpoint x|y``, ``uav<i>-uav<j>``,
    ``ideal``, ``fraction detecting``, ``start``, ``end``, ``killed``, ``avoided uav<i>``.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN reductions
        return {
            "trajectories": _trajectories(log, title),
            "setpoints": _setpoints(log, title),
            "neighbour_distances": _neighbours(log, title),
            "pixel_error": _pixel_error(log, title),
            "bearings": _bearings(log, title),
        }


def write_plots(log: RunLog, out_dir: str | os.PathLike[str], title: str = "") -> dict[str, Path]:
    """Write ``out_dir/<name>.png`` for each of ``PLOT_NAMES``; ``title`` names the run."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    for name, fig in build_figures(log, title).items():
        p = out / f"{name}.png"
        fig.savefig(p, format="png", dpi=DPI)
        paths[name] = p
    return paths
