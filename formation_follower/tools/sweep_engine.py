"""The engine of ``formation-sweep``: runs as Dask tasks, records, resume, progress.

One Dask task per run, on a ``LocalCluster`` (one thread per worker) or a scheduler; retried
once (a dying worker counts the same), then recorded as failed. A finished run is written
atomically to ``DIR/runs/KEY.json`` at once, so a killed sweep resumes; failed runs are
not recorded. A run's numbers depend on its scenario only, not on worker or engine.
"""

from __future__ import annotations

import json
import logging
import os
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from formation_follower.sim.analysis.metrics import METRIC_KEYS
from formation_follower.sim.analysis.metrics_io import json_safe, write_metrics
from formation_follower.sim.scenario.load import Scenario
from formation_follower.tools.formation_sim import Progress, run_scenario
from formation_follower.tools.sweep_grid import RunSpec

__all__ = ["SweepStats", "SweepProgress", "run_task", "run_sweep", "record_path"]

#: Extra columns of a run: ``extras(scenario, log) -> {name: value}`` (JSON values).
Extras = Callable[[Scenario, Any], dict]
#: ROS_DOMAIN_ID values (0..101) handed to ros-mode runs in turn, from $ROS_DOMAIN_ID on.
DOMAIN_COUNT = 102


def domain_for(index: int) -> int:
    """ROS_DOMAIN_ID of the ``index``-th run: ``$ROS_DOMAIN_ID + index`` modulo 102, so runs
    at the same time never share a domain."""
    return (int(os.environ.get("ROS_DOMAIN_ID", "1") or 1) + index) % DOMAIN_COUNT


def record_path(out_dir: str | Path, key: str) -> Path:
    """``DIR/runs/KEY.json``: the record of a finished run."""
    return Path(out_dir) / "runs" / f"{key}.json"


def run_task(spec: RunSpec, out_dir: str, extras: Extras | None = None,
             domain_id: int | None = None) -> dict[str, Any]:
    """Run one sweep run (in a worker) and return its record: ``key``, ``status``,
    ``metrics``, ``extras``, ``run_wall``, ``run_cpu`` [s], ``worker``.

    With ``spec.keep`` the run's folder ``out_dir/runs/KEY/`` is written (the workers must
    share that file system); ``domain_id``: a ros-mode run's ROS_DOMAIN_ID.
    """
    t0, c0 = time.perf_counter(), time.process_time()
    scenario = Scenario.from_dict(spec.scenario)
    keep = Path(out_dir) / "runs" / spec.key if spec.keep else None
    with tempfile.TemporaryDirectory(prefix="ffsweep-") as tmp:
        out = keep or Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        metrics, log, info = run_scenario(scenario, out, spec.mode, domain_id=domain_id)
        extra = json_safe(dict(extras(scenario, log))) if extras is not None else {}
        if keep is not None:
            from formation_follower.sim.analysis.plots import write_plots

            log.save(keep / "log.npz")
            write_metrics(keep / "metrics.json", metrics,
                          extra={"scenario": spec.scenario, "run": info, "extras": extra})
            write_plots(log, keep, title=f"{spec.name} ({spec.law}, N={spec.size})")
    return {"key": spec.key, "status": "ok", "metrics": metrics, "extras": extra,
            "run_wall": time.perf_counter() - t0, "run_cpu": time.process_time() - c0,
            "worker": _worker_name()}


def _worker_name() -> str:
    """The Dask worker running this task (its name), or ``local`` outside a worker."""
    try:
        from distributed import get_worker

        return str(get_worker().name)
    except (ImportError, ValueError):
        return "local"


@dataclass
class SweepStats:
    """What a sweep did: ``total`` distinct runs, ``skipped`` (recorded before),
    ``executed`` (finished now), ``failed``, and the wall seconds."""

    total: int = 0
    skipped: int = 0
    executed: int = 0
    failed: int = 0
    wall: float = 0.0


class SweepProgress(Progress):
    """``[####....] 12/96 runs, 0 failed, eta 40 s`` on a terminal; nothing in a pipe. The
    ``skipped`` runs (recorded before) count as done, the eta comes from the others."""

    def __init__(self, total: int, skipped: int = 0, stream=None) -> None:
        super().__init__(max(total - skipped, 0), stream, min_wall=0.0)
        self.runs, self.skipped, self.failed = total, skipped, 0

    def update(self, done: int, failed: int) -> None:
        """Draw ``done`` runs (skipped included), ``failed`` of them failed."""
        self.failed = failed
        self(done - self.skipped)

    def describe(self, t: float, wall: float, eta: float) -> str:
        """``12/96 runs, 0 failed, eta 40 s``."""
        return (f"{int(t) + self.skipped}/{self.runs} runs, {self.failed} failed, "
                f"eta {eta:.0f} s  ")


def _write_record(out_dir: Path, record: dict) -> None:
    path = record_path(out_dir, record["key"])
    tmp = path.with_suffix(f".tmp{os.getpid()}")
    tmp.write_text(json.dumps(record, allow_nan=False) + "\n", encoding="utf-8")
    os.replace(tmp, path)


def _read_record(out_dir: Path, spec: RunSpec) -> dict | None:
    path = record_path(out_dir, spec.key)
    if not path.exists() or (spec.keep and not (path.parent / spec.key).is_dir()):
        return None
    try:
        rec = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None  # a damaged record: run again
    return rec if rec.get("status") == "ok" else None


def _failed(key: str, err: BaseException) -> dict:
    text = f"{type(err).__name__}: {err}".replace("\n", " ")
    return {"key": key, "status": "failed", "error": text,
            "metrics": dict.fromkeys(METRIC_KEYS), "extras": {}}


def _run_local(todo: Sequence[RunSpec], out_dir: Path, extras: Extras | None,
               done: Callable[[dict], None]) -> None:
    """No Dask: every run in this process, in turn (retried once, like a task)."""
    for i, spec in enumerate(todo):
        for attempt in (0, 1):
            try:
                done(run_task(spec, str(out_dir), extras, domain_for(i)))
                break
            except Exception as err:  # noqa: BLE001 - recorded as the run's error
                if attempt:
                    done(_failed(spec.key, err))


def _run_dask(todo: Sequence[RunSpec], out_dir: Path, extras: Extras | None,
              done: Callable[[dict], None], workers: int | None, scheduler: str | None) -> None:
    import dask
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
        if scheduler:
            client = Client(scheduler, timeout="30s")
        else:
            cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1,
                                   threads_per_worker=1, processes=True,
                                   dashboard_address=":0", silence_logs=logging.ERROR)
            client = Client(cluster)
    try:
        futures = {client.submit(run_task, spec, str(out_dir), extras,
                                 domain_for(i), key=f"ffsweep-{spec.key}",
                                 retries=1, pure=False): spec
                   for i, spec in enumerate(todo)}
        for fut in as_completed(futures):
            spec = futures.pop(fut)
            if fut.status == "finished":
                done(fut.result())
            else:
                done(_failed(spec.key, fut.exception()))
            fut.release()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_sweep(specs: Sequence[RunSpec], out_dir: str | Path, workers: int | None = None,
              scheduler: str | None = None, extras: Extras | None = None,
              progress: bool = True) -> tuple[list[dict], SweepStats]:
    """Run every spec not recorded yet (one per key); return one record per spec, in order,
    and the stats.

    ``workers``: local worker processes (default: the cores; 0: in this process, no Dask);
    ``scheduler``: ``tcp://HOST:PORT`` instead; ``extras`` must be importable by the workers.
    """
    t0 = time.perf_counter()
    out = Path(out_dir)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    unique: dict[str, RunSpec] = {}
    for spec in sorted(specs, key=lambda s: -s.size):  # the longest first balances workers
        if spec.key not in unique or (spec.keep and not unique[spec.key].keep):
            unique[spec.key] = spec
    records: dict[str, dict] = {}
    for key, spec in unique.items():
        rec = _read_record(out, spec)
        if rec is not None:
            records[key] = rec
    stats = SweepStats(total=len(unique), skipped=len(records))
    todo = [s for k, s in unique.items() if k not in records]
    bar = SweepProgress(stats.total, stats.skipped) if progress else None

    def done(rec: dict) -> None:
        records[rec["key"]] = rec
        if rec["status"] == "ok":
            _write_record(out, rec)
            stats.executed += 1
        else:
            stats.failed += 1
        if bar is not None:
            bar.update(len(records), stats.failed)

    try:
        if todo and workers == 0 and not scheduler:
            _run_local(todo, out, extras, done)
        elif todo:
            _run_dask(todo, out, extras, done, workers, scheduler)
    finally:
        if bar is not None:
            bar.close()
    stats.wall = time.perf_counter() - t0
    return [records[s.key] for s in specs], stats
