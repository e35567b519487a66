"""The multi-process mode: one OS process per UAV, real time, DDS between processes.

Two short runs of the default scenario (N = 3, 8 s): a normal one through
``scripts/launch_sim.py`` (the bag, metrics.json, every process exits 0) and one where
UAV 2's process is SIGKILLed mid-run (the others keep running to the end).

The runs are real time on whatever CPU the machine has left, so the claims here are about
correctness (every stream recorded, the exit codes, the killed UAV dead after its kill
time, the survivors flying to the end), never about speed: the thresholds on message
counts are far below the nominal rates (odometry 100 Hz, detections 30 Hz, references
25 Hz, target 50 Hz) and the flight figures are loose bounds, so that a 2-core machine
with a busy process per core beside the suite passes (``scripts/ci_under_load.sh``). How
well the formation flies is asserted where time is simulated and the run deterministic
(``test_closed_loop.py``, ``test_formation_sim.py``, ``test_inprocess.py``).
"""

from __future__ import annotations

import inspect
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
from ros_probe import STARTUP_LEAD
from rosbags.highlevel import AnyReader

from formation_follower.sim.analysis.metrics import RunLog
from formation_follower.sim.analysis.recording import StreamRecorder
from formation_follower.tools.launch import main as launch_main

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "config" / "scenarios" / "default.yaml"
DURATION = 8.0
#: Seconds the whole launcher subprocess may take (startup, 8 s run, shutdown, plots):
#: about 20 s on an idle machine, 32 s at a load average of 16; a bound, not a timing.
LAUNCH_TIMEOUT = 600.0
#: A UAV counts as alive at a tick with an odometry stamped this long before it
#: (``StreamRecorder.to_runlog``'s default, which the launcher uses).
ALIVE_TIMEOUT = inspect.signature(StreamRecorder.to_runlog).parameters["alive_timeout"].default


def bag_counts(folder: Path) -> dict[str, int]:
    """Messages per topic of a rosbag2 folder."""
    with AnyReader([folder]) as reader:
        return {c.topic: c.msgcount for c in reader.connections}


def test_multiprocess_run_records_every_stream(tmp_path):
    out = tmp_path / "run"
    cmd = [sys.executable, str(ROOT / "scripts" / "launch_sim.py"), str(SCENARIO), "--out",
           str(out), "--set", f"duration={DURATION}", "--startup-lead", str(STARTUP_LEAD)]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=LAUNCH_TIMEOUT)
    except subprocess.TimeoutExpired as e:
        raise AssertionError(f"expected formation-launch to end within {LAUNCH_TIMEOUT:g} s "
                             f"(an {DURATION:g} s run); it was still running. Output so "
                             f"far:\n{e.stdout}\n{e.stderr}") from None
    assert proc.returncode == 0, (f"expected exit status 0, got {proc.returncode}:\n"
                                  + proc.stdout + proc.stderr)
    assert (out / "run.mcap").is_file()
    assert (out / "metrics.json").is_file()
    assert (out / "trajectories.png").is_file()
    doc = json.loads((out / "metrics.json").read_text())
    run = doc["run"]
    assert run["exit_codes"] == {"recorder": 0, "uav1": 0, "uav2": 0, "uav3": 0, "target": 0}
    assert run["died_early"] == []
    for name in ("uav1", "uav2", "uav3"):
        p = run["processes"][name]
        assert p["cpu_s"] > 0.0 and p["peak_rss_mb"] > 10.0, (name, p)
    counts = bag_counts(out / "run")
    # 10 % of the nominal rates (a starved 2-core machine still passes: at a load average
    # of 16 on 2 cores the bag held 65-80 % of the nominal odometry, 80-100 % of the rest).
    minimum = {"odometry": 0.1 * 100 * DURATION, "target_detection": 0.1 * 30 * DURATION,
               "reference": 0.1 * 25 * DURATION}
    for i in (1, 2, 3):
        for suffix, low in minimum.items():
            topic = f"/uav{i}/{suffix}"
            assert counts.get(topic, 0) >= low, (
                f"{topic}: expected at least {low:g} messages in the bag, got "
                f"{counts.get(topic, 0)}; all counts: {counts}")
    # The predicted velocity is shared only while that UAV's follower sees the target
    # (a fresh detection at its tick), which a CPU-starved process misses far more often
    # (about 20 of 200 ticks per UAV, measured at a load average of 12 on 2 cores).
    shared = [counts.get(f"/uav{i}/formation/predicted_velocity", 0) for i in (1, 2, 3)]
    assert min(shared) >= 1 and sum(shared) >= 0.05 * 3 * 25 * DURATION, (
        f"expected every UAV to share a predicted velocity and {0.05 * 3 * 25 * DURATION:g} "
        f"in all; got {shared}; all counts: {counts}")
    assert counts.get("/target/odometry", 0) >= 0.1 * 50 * DURATION, counts
    # How well a real-time run on a starved machine sees the target is no claim of this
    # test (the lockstep run of the same scenario: >= 0.95 in test_closed_loop.py); a run
    # whose cameras never reached the followers would be far below half.
    assert doc["target_visible_any"] >= 0.5, (
        f"expected the target seen at >= 50 % of the ticks, got {doc['target_visible_any']}")
    assert doc["sim_time"] == DURATION
    # The UAVs start 6 m apart and are 8 s out: no collision, however late the ticks (a
    # follower without fresh inputs holds its last setpoint).
    assert doc["min_separation"] > 1.0, f"expected > 1 m, got {doc['min_separation']} m"


def test_killed_uav_process_leaves_the_others_running(tmp_path, capsys):
    # Two UAVs per process: the killed UAV runs alone, uav1 and uav3 share one
    # (uav_stack --uavs 1,3).
    out = tmp_path / "kill"
    code = launch_main([str(SCENARIO), "--out", str(out), "--set", f"duration={DURATION}",
                        "--set", "faults.kill=[{uav: 2, at: 4.0}]", "--uavs-per-process", "2",
                        "--startup-lead", str(STARTUP_LEAD), "--no-plots"])
    assert code == 0, f"expected exit status 0, got {code}: {capsys.readouterr().err}"
    doc = json.loads((out / "metrics.json").read_text())
    run = doc["run"]
    assert run["exit_codes"] == {"recorder": 0, "uav1_3": 0, "uav2": -9, "target": 0}
    assert run["died_early"] == []
    assert run["killed"]["uav2"]["at"] == 4.0
    assert doc["target_visible_any"] is not None
    log = RunLog.load(out / "log.npz")
    # The launcher sends the SIGKILL at scenario time `actual` (>= 4.0; later when its
    # loop waited for a core): no odometry is stamped after it, so uav2 is dead at
    # every tick more than ALIVE_TIMEOUT later (+ 50 ms for the stamp taken just before).
    killed = run["killed"]["uav2"]["actual"]
    after = log.t > killed + ALIVE_TIMEOUT + 0.05
    assert after.any(), f"the kill came too late to check (scenario time {killed:.2f} s)"
    assert not log.alive[after, 1].any(), (
        f"expected uav2 dead at every tick after {killed + ALIVE_TIMEOUT:.2f} s (killed at "
        f"{killed:.2f} s); alive at t = {log.t[after][log.alive[after, 1]]}")
    # Before the kill uav2 flew: alive at most ticks. Not at every one: a UAV or recorder
    # process without a core for more than ALIVE_TIMEOUT leaves a gap in the recorded
    # odometry (0.8-0.9 s at a load average of 16 on 2 cores).
    before = log.t < 3.5
    assert log.alive[before, 1].mean() >= 0.5, (
        f"expected uav2 alive at >= 50 % of the ticks before 3.5 s, got "
        f"{log.alive[before, 1].mean():.0%} (discovery {run['discovery_late_s']:.1f} s late); "
        f"dead at t = {log.t[before][~log.alive[before, 1]]}")
    # The survivors fly to the end: fresh odometry in the last second (not necessarily at
    # the very last tick, for the same reason).
    last = log.t > DURATION - 1.0
    assert log.alive[last][:, [0, 2]].any(axis=0).all(), (
        f"expected uav1 and uav3 alive in the last second; alive there: "
        f"{log.alive[last][:, [0, 2]].any(axis=0)}")
    assert np.isfinite(log.positions[-1, [0, 2]]).all(), log.positions[-1]
