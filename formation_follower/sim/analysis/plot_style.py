"""Shared figure helpers of the plots: Agg figures (no pyplot), UAV colours, line styles, axes."""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from formation_follower.sim.analysis.metrics import RunLog
from formation_follower.sim.analysis.plot_data import kill_times

DPI = 120
TIME_FIGSIZE = (8.0, 4.5)


def uav_colours(n: int) -> list[Any]:
    from matplotlib import colormaps

    if n <= 10:
        cmap = colormaps["tab10"]
        return [cmap(i) for i in range(n)]
    cmap = colormaps["turbo"]
    return [cmap(x) for x in np.linspace(0.05, 0.95, n)]


#: Line styles cycled over UAVs / pairs so that coinciding lines stay visible.
_STYLES = ("-", "--", "-.", (0, (1, 1.2)))


def line_style(k: int) -> Any:
    return _STYLES[k % len(_STYLES)]


def new_figure(figsize: tuple[float, float], title: str, kind: str) -> Figure:
    fig = Figure(figsize=figsize, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    fig.suptitle(f"{title}: {kind}" if title else kind, fontsize=12)
    return fig


def no_data(ax: Any, text: str) -> None:
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center",
            fontsize=13, color="0.3")


def mark_kills(ax: Any, log: RunLog, with_label: bool) -> None:
    for i, t in kill_times(log):
        ax.axvline(t, color="0.45", linestyle=":", linewidth=1.2,
                   label=f"uav{i + 1} killed" if with_label else None, gid=f"kill uav{i + 1}")


def time_axis(ax: Any, log: RunLog) -> None:
    ax.set_xlabel("time [s]")
    if log.ticks and np.isfinite(log.t).any():
        t0, t1 = float(np.nanmin(log.t)), float(np.nanmax(log.t))
        if t1 > t0:
            ax.set_xlim(t0, t1)
    ax.grid(True, alpha=0.35)


def add_legend(ax: Any, n_entries: int) -> None:
    """A legend inside the axes for a few entries, else outside on the right."""
    if n_entries <= 6:
        ax.legend(loc="best", fontsize=8)
    else:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8,
                  ncol=1 if n_entries <= 14 else 2)


def any_finite(*arrays: np.ndarray) -> bool:
    return any(np.isfinite(a).any() for a in arrays)
