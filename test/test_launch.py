"""The multi-process mode: one OS process per UAV, real time, DDS between processes.

Two short runs of the default scenario (N = 3, 8 s): a normal one through
``scripts/launch_sim.py`` (the bag, metrics.json, every process exits 0) and one where
UAV 2's process is SIGKILLed mid-run (the others keep running to the end).

The thresholds on message counts are far below the nominal rates (odometry 100 Hz,
detections 30 Hz, references 25 Hz, target 50 Hz), so that a 2-core machine shared with
other test runs passes; they still prove that every stream flowed across the processes.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader

from formation_follower.sim.metrics import RunLog
from formation_follower.tools.launch import main as launch_main

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "config" / "scenarios" / "default.yaml"
DURATION = 8.0


def bag_counts(folder: Path) -> dict[str, int]:
    """Messages per topic of a rosbag2 folder."""
    with AnyReader([folder]) as reader:
        return {c.topic: c.msgcount for c in reader.connections}


def test_multiprocess_run_records_every_stream(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "launch_sim.py"), str(SCENARIO), "--out",
         str(out), "--set", f"duration={DURATION}"],
        capture_output=True, text=True, timeout=50)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (out / "run.mcap").is_file()
    assert (out / "metrics.json").is_file()
    assert (out / "trajectories.png").is_file()
    doc = json.loads((out / "metrics.json").read_text())
    run = doc["run"]
    assert run["exit_codes"] == {"recorder": 0, "uav1": 0, "uav2": 0, "uav3": 0, "target": 0}
    assert run["died_early"] == []
    for name in ("uav1", "uav2", "uav3"):
        p = run["processes"][name]
        assert p["cpu_s"] > 0.0 and p["peak_rss_mb"] > 10.0
    counts = bag_counts(out / "run")
    # 10 % of the nominal rates (a starved 2-core machine still passes).
    minimum = {"odometry": 0.1 * 100 * DURATION, "target_detection": 0.1 * 30 * DURATION,
               "reference": 0.1 * 25 * DURATION}
    for i in (1, 2, 3):
        for suffix, low in minimum.items():
            topic = f"/uav{i}/{suffix}"
            assert counts.get(topic, 0) >= low, (topic, counts)
    # The predicted velocity is shared only while that UAV's follower sees the target
    # (a fresh detection at its tick), which a CPU-starved process misses far more often
    # (about 20 of 200 ticks per UAV, measured at a load average of 12 on 2 cores).
    shared = [counts.get(f"/uav{i}/formation/predicted_velocity", 0) for i in (1, 2, 3)]
    assert min(shared) >= 1 and sum(shared) >= 0.05 * 3 * 25 * DURATION, counts
    assert counts.get("/target/odometry", 0) >= 0.1 * 50 * DURATION, counts
    assert doc["target_visible_any"] >= 0.9, doc
    assert doc["sim_time"] == DURATION
    assert doc["min_separation"] > 1.0


def test_killed_uav_process_leaves_the_others_running(tmp_path):
    # Two UAVs per process: the killed UAV runs alone, uav1 and uav3 share one
    # (uav_stack --uavs 1,3).
    out = tmp_path / "kill"
    code = launch_main([str(SCENARIO), "--out", str(out), "--set", f"duration={DURATION}",
                        "--set", "faults.kill=[{uav: 2, at: 4.0}]", "--uavs-per-process", "2",
                        "--no-plots"])
    assert code == 0
    doc = json.loads((out / "metrics.json").read_text())
    run = doc["run"]
    assert run["exit_codes"] == {"recorder": 0, "uav1_3": 0, "uav2": -9, "target": 0}
    assert run["died_early"] == []
    assert run["killed"]["uav2"]["at"] == 4.0
    assert doc["target_visible_any"] is not None
    log = RunLog.load(out / "log.npz")
    before, after = log.t < 3.5, log.t > 4.6
    assert log.alive[before, 1].all() and not log.alive[after, 1].any()
    # The survivors fly to the end: fresh odometry at the last tick.
    assert log.alive[-1, 0] and log.alive[-1, 2]
    assert np.isfinite(log.positions[-1, [0, 2]]).all()
