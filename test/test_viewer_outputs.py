"""What ``formation-sim --rrd/--video`` and ``formation-view`` write, read back with other
readers: the recording with Rerun's dataframe API, the MP4 with OpenCV, the bag of a
ros-mode run with rosbags; and the run without Rerun installed."""

import os
import subprocess
import sys

import cv2
import numpy as np
import pytest
from viewer_fixtures import rrd_table

from formation_follower.paths import config_dir
from formation_follower.sim.analysis.metrics import RunLog
from formation_follower.tools import formation_sim, formation_view
from formation_follower.viewer.bag import read_bag
from formation_follower.viewer.rerun_scene import TARGET_COLOUR
from formation_follower.viewer.serve import INSTALL_HINT

SCENARIO = str(config_dir() / "scenarios" / "default.yaml")
N, DURATION = 4, 4.0


@pytest.fixture(scope="module")
def watched_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("watched")
    rc = formation_sim.main([SCENARIO, "--out", str(out), "--no-plots", "--set",
                             f"formation.size={N}", "--set", f"duration={DURATION:g}",
                             "--rrd", str(out / "run.rrd"), "--video", str(out / "run.mp4"),
                             "--video-uav", "2"])
    assert rc == 0
    return out


def test_the_recording_has_the_target_and_every_uav_at_every_tick(watched_run):
    log = RunLog.load(watched_run / "log.npz")
    ticks_ns = np.round(log.t * 1e9).astype(np.int64)
    target = rrd_table(watched_run / "run.rrd", "/world/target")
    t = target.column("sim").cast("int64").to_numpy()
    assert np.array_equal(np.sort(t), ticks_ns), "the target's rows are not the run's ticks"
    order = np.argsort(t)
    got = np.array([p[0] for p in target.column("/world/target:Points3D:positions")
                    .to_pylist()])[order]
    assert np.allclose(got, log.target, atol=1e-4)
    uavs = rrd_table(watched_run / "run.rrd", "/world/uavs")
    t = uavs.column("sim").cast("int64").to_numpy()
    assert np.array_equal(np.sort(t), ticks_ns)
    order = np.argsort(t)
    labels = uavs.column("/world/uavs:Points3D:labels").to_pylist()
    positions = uavs.column("/world/uavs:Points3D:positions").to_pylist()
    names = [f"uav{i}" for i in range(1, N + 1)]
    for k, row in enumerate(order):
        assert labels[row] == names, (k, labels[row])
        assert np.allclose(positions[row], log.positions[k], atol=1e-4), k


def test_the_video_has_enough_frames_and_they_change(watched_run):
    cap = cv2.VideoCapture(str(watched_run / "run.mp4"))
    frames = []
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        frames.append(frame)
    cap.release()
    assert len(frames) >= 60, len(frames)
    assert len(frames) == round(DURATION * 25)  # one frame per control tick
    diffs = [np.mean(np.abs(a.astype(int) - b.astype(int))) for a, b in
             zip(frames, frames[1:], strict=False)]
    assert np.mean(np.array(diffs) > 0.0) > 0.9, "consecutive frames are the same"
    assert np.mean(np.abs(frames[0].astype(int) - frames[-1].astype(int))) > 0.5
    # the target is drawn (its colour, BGR, within the video codec's error)
    bgr = np.array(TARGET_COLOUR[::-1])
    near = np.all(np.abs(frames[-1].astype(int) - bgr) < 40, axis=2).sum()
    assert near > 50, near


def test_formation_view_writes_a_recording_of_a_run_folder(watched_run, tmp_path):
    rc = formation_view.main([str(watched_run), "--rrd", str(tmp_path / "replay.rrd")])
    assert rc == 0
    log = RunLog.load(watched_run / "log.npz")
    uavs = rrd_table(tmp_path / "replay.rrd", "/world/uavs")
    assert uavs.num_rows == log.ticks
    assert formation_view.main([str(tmp_path / "missing")]) == 2


def test_a_ros_run_bag_reads_back_as_its_log(default_ros_run):
    """The bag sampled at the ticks gives the log the run computed from its recorder's
    streams (the same samples, read here with rosbags), plus the attitudes."""
    log = RunLog.load(default_ros_run / "log.npz")
    run = read_bag(default_ros_run / "run.mcap", start_time=0.0)
    track = run.track
    n = min(track.ticks, log.ticks)
    assert n >= log.ticks - 1
    assert np.allclose(track.t[:n], log.t[:n])
    assert np.allclose(track.positions[:n], log.positions[:n], equal_nan=True)
    assert np.array_equal(track.detected[:n], log.detected[:n])
    assert np.allclose(np.linalg.norm(track.quats[:n][track.alive[:n]], axis=1), 1.0)
    assert run.size == log.size and run.intrinsics is not None


def test_formation_view_replays_a_bag_with_its_attitudes(default_ros_run, tmp_path):
    rc = formation_view.main([str(default_ros_run / "run.mcap"), "--rrd",
                              str(tmp_path / "bag.rrd")])
    assert rc == 0
    log = RunLog.load(default_ros_run / "log.npz")
    uavs = rrd_table(tmp_path / "bag.rrd", "/world/uavs")
    assert abs(uavs.num_rows - log.ticks) <= 1
    frusta = rrd_table(tmp_path / "bag.rrd", "/world/frusta")
    assert frusta.num_rows > 0


def test_without_rerun_the_view_prints_one_line_and_the_run_goes_on(tmp_path):
    fake = tmp_path / "site"
    (fake / "rerun").mkdir(parents=True)
    (fake / "rerun" / "__init__.py").write_text("raise ImportError('no rerun here')\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(fake), str(config_dir().parent)]))
    proc = subprocess.run([sys.executable, "-m", "formation_follower.tools.formation_sim",
                           SCENARIO, "--out", str(tmp_path / "out"), "--no-plots", "--set",
                           "duration=1", "--view", "--rrd", str(tmp_path / "x.rrd")],
                          env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.count(INSTALL_HINT) == 1, proc.stderr
    assert len([ln for ln in proc.stderr.splitlines() if ln.strip()]) == 1, proc.stderr
    assert (tmp_path / "out" / "metrics.json").exists()
    assert not (tmp_path / "x.rrd").exists()
