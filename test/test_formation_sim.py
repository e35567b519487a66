"""formation-sim: the ros mode writes a bag and the same metrics as lockstep."""

import json

import pytest

from formation_follower.paths import config_dir
from formation_follower.tools import formation_sim

SCENARIO = str(config_dir() / "scenarios" / "default.yaml")
COMPARED = ("target_visible_any", "target_visible_all", "pixel_error_rms",
            "centroid_error_rms", "centroid_error_max", "formation_error_rms",
            "min_separation", "target_estimate_error_rms", "setpoint_jerk_rms")
#: Simulated seconds of both runs: 250 follower ticks per UAV, every topic of the bag filled.
DURATION = 10.0


@pytest.fixture(scope="module")
def runs(tmp_path_factory, default_ros_run):
    """The lockstep run here; the ros run of the same scenario is conftest's (shared with
    test_closed_loop)."""
    d = tmp_path_factory.mktemp("lockstep")
    rc = formation_sim.main([SCENARIO, "--out", str(d), "--mode", "lockstep", "--set",
                             f"duration={DURATION:g}"])
    assert rc == 0
    out = {"lockstep": d, "ros": default_ros_run}
    assert json.loads((default_ros_run / "metrics.json").read_text())["sim_time"] == DURATION
    return out


def test_every_output_file(runs):
    for mode, d in runs.items():
        for name in ("metrics.json", "log.npz", "trajectories.png", "setpoints.png",
                     "neighbour_distances.png", "pixel_error.png"):
            assert (d / name).stat().st_size > 0, (mode, name)
    assert (runs["ros"] / "run.mcap").stat().st_size > 10_000
    assert not (runs["lockstep"] / "run.mcap").exists()


def test_metrics_json_has_every_key(runs):
    m = json.loads((runs["lockstep"] / "metrics.json").read_text())
    for key in COMPARED + ("lost_time_max", "rejected", "sim_time", "wall_time",
                           "realtime_factor"):
        assert key in m, key
    assert m["sim_time"] == DURATION and m["scenario"]["formation"]["size"] == 3


def test_ros_and_lockstep_agree_within_5_percent(runs):
    a = json.loads((runs["lockstep"] / "metrics.json").read_text())
    b = json.loads((runs["ros"] / "metrics.json").read_text())
    for key in COMPARED:
        assert b[key] == pytest.approx(a[key], rel=0.05, abs=1e-6), key


def test_the_bag_holds_every_topic_of_every_uav(runs):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    with AnyReader([runs["ros"] / "run"], default_typestore=get_typestore(
            Stores.ROS2_JAZZY)) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        conn = next(c for c in reader.connections if c.topic == "/uav1/odometry")
        _, t, raw = next(reader.messages(connections=[conn]))
        msg = reader.deserialize(raw, conn.msgtype)
    for i in (1, 2, 3):
        for suffix in ("odometry", "target_detection", "reference",
                       "formation/predicted_velocity"):
            assert counts.get(f"/uav{i}/{suffix}", 0) > 100, (i, suffix, counts)
    assert counts["/target/odometry"] > 0.5 * 50 * DURATION  # 50 Hz
    assert msg.header.frame_id == "world" and abs(msg.pose.pose.position.z - 7.0) < 0.5


class _Tty:
    def __init__(self, tty):
        self.tty, self.text = tty, ""

    def isatty(self):
        return self.tty

    def write(self, s):
        self.text += s

    def flush(self):
        pass


def test_progress_bar_only_on_a_terminal():
    tty, pipe = _Tty(True), _Tty(False)
    for stream in (tty, pipe):
        bar = formation_sim.Progress(60.0, stream=stream, min_wall=0.0)
        bar(30.0)
        bar.close()
    assert "30.0/60 s sim" in tty.text and "[###############" in tty.text
    assert tty.text.endswith("\n") and pipe.text == ""
