"""formation-sweep against a real ``dask scheduler`` and two ``dask worker`` processes.

The test starts them on localhost (a free port, bounded waits); the sweep's table must
equal the runs done one by one (test/sweep_reference.py), and still does when one
worker is killed while it runs a task.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time

import distributed
import pytest
from sweep_reference import GRID, ROOT, SCENARIO, SEEDS, SETS, assert_table_matches

from formation_follower.tools.sweep import sweep


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def cluster():
    """A scheduler and workers w1, w2 as separate processes; yields (address, procs)."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), str(ROOT / "test")]),
               DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES="1")
    py = [sys.executable, "-m"]
    procs = {"scheduler": subprocess.Popen(
        [*py, "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", str(port),
         "--no-dashboard"], env=env, start_new_session=True,
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)}
    for name in ("w1", "w2"):
        procs[name] = subprocess.Popen(
            [*py, "distributed.cli.dask_worker", address, "--name", name, "--nthreads", "1",
             "--nworkers", "1", "--no-dashboard", "--host", "127.0.0.1"],
            env=env, start_new_session=True, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL)
    try:
        with distributed.Client(address, timeout="60s") as c:
            c.wait_for_workers(2, timeout=120)
        yield address, procs
    finally:
        for p in procs.values():
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in procs.values():
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=30)


def test_a_sweep_on_a_running_cluster_gives_the_runs_own_numbers(tmp_path, cluster,
                                                                  reference_table):
    address, _ = cluster
    df, stats = sweep(SCENARIO, tmp_path, GRID, seeds=SEEDS, sets=SETS, scheduler=address,
                      plots=False, progress=False)
    assert (stats.executed, stats.failed) == (8, 0)
    assert_table_matches(df, reference_table)


def test_killing_a_worker_mid_sweep_loses_no_run(tmp_path, cluster, reference_table):
    address, procs = cluster
    result = {}

    def run():
        result["out"] = sweep(SCENARIO, tmp_path, GRID, seeds=SEEDS, sets=SETS,
                              scheduler=address, plots=False, progress=False)

    with distributed.Client(address, timeout="60s") as c:
        w2 = next(a for a, w in c.scheduler_info()["workers"].items() if w["name"] == "w2")
        thread = threading.Thread(target=run, daemon=True)
        thread.start()
        killed_while = None
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and thread.is_alive():
            busy = c.processing().get(w2, ())
            if busy:
                killed_while = list(busy)
                os.killpg(procs["w2"].pid, signal.SIGKILL)
                break
            time.sleep(0.02)
        thread.join(timeout=300)
    assert killed_while, "expected w2 to get a run within 240 s; it never did"
    assert not thread.is_alive(), "expected the sweep to end within 300 s of the kill"
    df, stats = result["out"]
    assert stats.failed == 0 and stats.executed == 8
    assert_table_matches(df, reference_table)
    assert {k.removeprefix("ffsweep-") for k in killed_while} <= set(df["key"])
