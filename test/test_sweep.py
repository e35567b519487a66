"""formation-sweep: a local Dask cluster gives the runs' own numbers, resume, bad grids.

Short lockstep runs (4 simulated s, N = 3 and 4); the expected table is computed run by
run with ``run_scenario`` (test/sweep_reference.py), not by the sweep.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest
from sweep_reference import GRID, ROOT, SCENARIO, SEEDS, SETS, assert_table_matches

from formation_follower.tools import sweep_engine
from formation_follower.tools.sweep import main, sweep
from formation_follower.tools.sweep_report import comparable


def test_local_cluster_of_two_gives_the_runs_own_numbers(tmp_path, reference_table):
    df, stats = sweep(SCENARIO, tmp_path, GRID, seeds=SEEDS, sets=SETS, workers=2,
                      progress=False)
    assert (stats.total, stats.executed, stats.failed) == (8, 8, 0)
    assert_table_matches(df, reference_table)
    # the files: csv and parquet hold the same table, a summary table per metric, plots
    csv = pd.read_csv(tmp_path / "runs.csv")
    pq = pd.read_parquet(tmp_path / "runs.parquet")
    assert len(csv) == len(pq) == 8
    assert_table_matches(pq, reference_table)
    summary = (tmp_path / "summary.md").read_text()
    assert "## formation_error_rms" in summary and "| formation.size | exact | mixing |" in summary
    assert (tmp_path / "formation_error_rms.png").stat().st_size > 1000
    assert len(list((tmp_path / "runs").glob("*.json"))) == 8
    assert not [p for p in (tmp_path / "runs").iterdir() if p.is_dir()]  # no --keep-runs
    # the in-process loop (workers=0) gives the same table
    df0, _ = sweep(SCENARIO, tmp_path / "loop", GRID, seeds=SEEDS, sets=SETS, workers=0,
                   plots=False, progress=False)
    pd.testing.assert_frame_equal(comparable(df0), comparable(df))


def _records(folder) -> int:
    return len(list((folder / "runs").glob("*.json"))) if (folder / "runs").exists() else 0


def test_an_interrupted_sweep_resumes_and_skips_the_finished_runs(tmp_path, reference_table,
                                                                   monkeypatch):
    # Interrupted in this process at the third run (as Ctrl-C raises KeyboardInterrupt):
    # no race with a signal, so the same two runs are recorded on any machine.
    out = tmp_path / "sweep"
    calls = []
    real = sweep_engine.run_scenario

    def interrupted_at_the_third(*args, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(sweep_engine, "run_scenario", interrupted_at_the_third)
    with pytest.raises(KeyboardInterrupt):
        sweep(SCENARIO, out, GRID, seeds=SEEDS, sets=SETS, workers=0, plots=False,
              progress=False)
    before = _records(out)
    assert before == 2, f"expected the 2 runs before the interrupt recorded, got {before}"

    def counting(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    calls.clear()
    monkeypatch.setattr(sweep_engine, "run_scenario", counting)
    df, stats = sweep(SCENARIO, out, GRID, seeds=SEEDS, sets=SETS, workers=0, plots=False,
                      progress=False)
    assert len(calls) == 8 - before, f"expected {8 - before} runs simulated, got {len(calls)}"
    assert (stats.skipped, stats.executed) == (before, 8 - before)
    assert_table_matches(df, reference_table)
    # a third run simulates nothing
    calls.clear()
    sweep(SCENARIO, out, GRID, seeds=SEEDS, sets=SETS, workers=0, plots=False,
          progress=False)
    assert calls == []


def test_sigint_stops_the_cli_with_exit_130_and_keeps_the_finished_runs(tmp_path):
    # Runs long enough (20 simulated s each, a few CPU seconds) that the sweep cannot
    # finish between the first record and the SIGINT, however starved the machine is.
    # The child raises KeyboardInterrupt on SIGINT as in a terminal, whatever this process
    # inherited: a shell started in the background (`cmd &`, no job control) passes SIGINT
    # on ignored, and Python then installs no handler (seen: the sweep ran to its end and
    # exited 0 under `nohup bash scripts/ci_under_load.sh ... &`).
    out = tmp_path / "sweep"
    cmd = [sys.executable, "-c", "import signal, sys; "
           "signal.signal(signal.SIGINT, signal.default_int_handler); "
           "from formation_follower.tools.sweep import main; sys.exit(main(sys.argv[1:]))",
           str(SCENARIO), "--out",
           str(out), "--workers", "1", "--no-plots", "--set", "duration=20",
           "--grid", "formation.size=3,4,5,6,7,8"]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 600
    while _records(out) < 1 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    waited_out = proc.poll() is None and _records(out) < 1
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=300)
    assert not waited_out, f"expected a first record within 600 s, got none: {err}"
    assert proc.returncode == 130, f"expected exit 130 (SIGINT), got {proc.returncode}: {err}"
    assert "interrupted" in err, err
    recorded = _records(out)
    assert 1 <= recorded < 6, f"expected 1..5 of 6 runs recorded before the SIGINT, got " \
                              f"{recorded}"


def test_a_failing_run_is_retried_once_then_recorded_as_failed(tmp_path, monkeypatch):
    calls = []

    def broken(*args, **kwargs):
        calls.append(1)
        raise RuntimeError("solver diverged")

    monkeypatch.setattr(sweep_engine, "run_scenario", broken)
    assert main([str(SCENARIO), "--out", str(tmp_path), "--grid", "formation.size=3",
                 "--set", "duration=1", "--workers", "0", "--no-plots"]) == 1
    assert len(calls) == 2
    row = pd.read_csv(tmp_path / "runs.csv").iloc[0]
    assert row["status"] == "failed" and "RuntimeError: solver diverged" in row["error"]
    assert _records(tmp_path) == 0  # not recorded: a rerun tries it again


@pytest.mark.parametrize("args, names", [
    (["--grid", "formation.sise=3,4"], ["formation.sise", "3"]),
    (["--grid", "formation.size=3,0"], ["formation.size", "0"]),
    (["--grid", "follower.overrides.alpha=1.0,-1"], ["follower.overrides.alpha", "-1"]),
    (["--grid", "follower.file=exact.yaml,nope.yaml"], ["follower.file", "nope.yaml"]),
    (["--grid", "wind.speed=1"], ["wind.speed", "1"]),
    (["--grid", "formation.size="], ["formation.size", "empty"]),
    (["--grid", "formation.size=3,,4"], ["formation.size", "empty"]),
    (["--grid", "formation.size"], ["formation.size", "expected"]),
    (["--grid", "formation.size=3", "--seeds", "4-2"], ["--seeds", "4-2"]),
    (["--grid", "formation.size=3", "--set", "duration=-1"], ["duration", "-1"]),
])
def test_bad_grids_are_refused_in_one_line_before_anything_runs(tmp_path, capsys, args,
                                                                 names):
    out = tmp_path / "never"
    assert main([str(SCENARIO), "--out", str(out), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert err.startswith("formation-sweep: ")
    for name in names:
        assert name in err, err
    assert not out.exists()


def test_the_run_key_follows_the_resolved_scenario(tmp_path):
    from formation_follower.tools.sweep_grid import expand, parse_grid

    a = expand(SCENARIO, parse_grid(["follower.overrides.alpha=1.5"]), sets=SETS)
    b = expand(SCENARIO, parse_grid(["formation.size=3"]),
               sets=[*SETS, "follower.overrides.alpha=1.5"])
    c = expand(SCENARIO, parse_grid(["follower.overrides.alpha=1.25"]), sets=SETS)
    assert a[0].key == b[0].key != c[0].key
    assert json.dumps(a[0].scenario) == json.dumps(b[0].scenario)
