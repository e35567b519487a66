"""``formation-sweep``: a parameter study, the cross product of grids over seeds, run on Dask.

Grid keys are dotted scenario keys as ``--set`` takes them (``formation.size=3,6,9``);
``@FILE`` reads one argument per line. Writes ``runs.csv``, ``runs.parquet``,
``summary.md``, plots and a record per finished run (a rerun skips them). Exit status 2: a
bad grid (nothing ran), 1: a run failed, 130: interrupted. Docs: docs/running.md.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from formation_follower.tools.sweep_engine import Extras, SweepStats, run_sweep
from formation_follower.tools.sweep_grid import (
    SWEEP_MODES,
    GridError,
    expand,
    parse_grid,
    parse_seeds,
)
from formation_follower.tools.sweep_report import (
    run_rows,
    summary_markdown,
    write_plots,
    write_tables,
)

__all__ = ["sweep", "main"]


def sweep(scenario: str | Path, out_dir: str | Path, grid: Sequence[str],
          seeds: Sequence[int] | None = None, sets: Sequence[str] = (),
          workers: int | None = None, scheduler: str | None = None,
          mode: str = "lockstep", keep_runs: bool = False, plots: bool = True,
          extras: Extras | None = None,
          progress: bool = True) -> tuple[pd.DataFrame, SweepStats]:
    """Run a sweep and write its files (the ``formation-sweep`` command as a function).

    ``grid``: ``KEY=V1,V2,...`` items; ``seeds`` default the scenario's; ``sets`` apply
    before the grid; ``keep_runs`` keeps each run's folder in ``DIR/runs/KEY/``; ``extras``:
    more columns per run (``extras(scenario, log) -> dict``). Returns the run table (as
    ``runs.csv``) and the stats. GridError: a grid that cannot run (nothing ran).
    """
    grids = parse_grid(grid)
    salt = getattr(extras, "__qualname__", "") if extras is not None else ""
    specs = expand(scenario, grids, seeds, sets, mode, keep_runs, salt)
    out = Path(out_dir)
    records, stats = run_sweep(specs, out, workers, scheduler, extras, progress)
    df = write_tables(run_rows(specs, records), out)
    keys = [k for k, _ in grids]
    title = Path(scenario).stem
    (out / "summary.md").write_text(summary_markdown(df, keys, title) + "\n", encoding="utf-8")
    if plots:
        write_plots(df, keys, out, title=title)
    return df, stats


class _Parser(argparse.ArgumentParser):
    """``@FILE`` arguments: one per line, blank lines and ``#`` comments skipped."""

    def convert_arg_line_to_args(self, arg_line: str) -> list[str]:
        line = arg_line.strip()
        return [] if not line or line.startswith("#") else [line]


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``formation-sweep``."""
    ap = _Parser(prog="formation-sweep", description=__doc__.splitlines()[0],
                 fromfile_prefix_chars="@")
    ap.add_argument("scenario", help="scenario YAML (docs/running.md)")
    ap.add_argument("--out", required=True, help="output folder")
    ap.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2,...",
                    help="dotted scenario key and its values (repeatable: cross product)")
    ap.add_argument("--seeds", default=None, help="seeds, e.g. 0-4 or 0,3,7 (default: the "
                    "scenario's)")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                    help="dotted scenario key for every run (repeatable)")
    ap.add_argument("--workers", type=int, default=None,
                    help="local worker processes (default: the cores; 0: no Dask, in turn)")
    ap.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                    help="submit to this Dask scheduler instead of a local cluster")
    ap.add_argument("--mode", default="lockstep", choices=SWEEP_MODES)
    ap.add_argument("--keep-runs", action="store_true",
                    help="keep each run's folder (metrics.json, log.npz, plots)")
    ap.add_argument("--no-plots", action="store_true", help="skip DIR/*.png")
    args = ap.parse_args(argv)
    if args.workers is not None and args.workers < 0:
        print(f"formation-sweep: --workers {args.workers}: must be >= 0", file=sys.stderr)
        return 2
    try:
        df, stats = sweep(args.scenario, args.out, args.grid, parse_seeds(args.seeds),
                          args.sets, args.workers, args.scheduler, args.mode, args.keep_runs,
                          not args.no_plots)
    except GridError as err:
        msg = str(err)
        print(msg if msg.startswith("formation-sweep") else f"formation-sweep: {msg}",
              file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("formation-sweep: interrupted (finished runs are recorded; rerun to continue)",
              file=sys.stderr)
        return 130
    print(f"formation-sweep: {len(df)} runs ({stats.total} distinct): {stats.skipped} done "
          f"before, {stats.executed} run now, {stats.failed} failed, {stats.wall:.1f} s wall "
          f"-> {os.path.join(args.out, 'summary.md')}")
    return 1 if stats.failed else 0


if __name__ == "__main__":
    sys.exit(main())
