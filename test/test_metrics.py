"""compute_metrics on small hand-built logs with hand-computed values (docs/running.md)."""

import json
import math

import numpy as np
import pytest

from formation_follower.sim.analysis.metrics import METRIC_KEYS, RunLog, compute_metrics
from formation_follower.sim.analysis.metrics_io import write_metrics


def stretched_triangle(T=5):
    """3 UAVs, a = 6, sides 7, 6, 6 on every tick; target under (3.5, 0)."""
    log = RunLog.empty(T, 3, side=6.0)
    h = math.sqrt(36.0 - 3.5**2)
    log.positions[:] = [[0.0, 0.0, 7.0], [7.0, 0.0, 7.0], [3.5, h, 7.0]]
    log.target[:] = [3.5, 0.0, 3.0]
    return log, h


def test_keys_exactly_design_section_4():
    log, _ = stretched_triangle()
    m = compute_metrics(log)
    assert tuple(m) == METRIC_KEYS
    assert set(METRIC_KEYS) == {
        "target_visible_any", "target_visible_all", "lost_time_max", "pixel_error_rms",
        "centroid_error_rms", "centroid_error_max", "formation_error_rms", "min_separation",
        "radius_entries", "bearing_gap_max", "avoided_ticks", "target_estimate_error_rms",
        "setpoint_jerk_rms", "target_speed_max", "target_speed_mean", "rho_min", "v_lim",
        "v_lim_fraction", "rejected", "sim_time", "wall_time",
        "realtime_factor",
    }


def test_stretched_triangle():
    log, h = stretched_triangle()
    m = compute_metrics(log)
    # errors |7 - 6|, 0, 0 on every tick: RMS = sqrt(1/3)
    assert m["formation_error_rms"] == pytest.approx(math.sqrt(1.0 / 3.0))
    assert m["min_separation"] == pytest.approx(6.0)
    # centroid (3.5, h/3) vs target (3.5, 0)
    assert m["centroid_error_rms"] == pytest.approx(h / 3.0)
    assert m["centroid_error_max"] == pytest.approx(h / 3.0)
    # nothing detected, no estimates, no setpoints
    assert m["target_visible_any"] == 0.0 and m["target_visible_all"] == 0.0
    assert m["lost_time_max"] == pytest.approx(5 * 0.04)
    assert m["pixel_error_rms"] is None
    assert m["target_estimate_error_rms"] is None
    assert m["setpoint_jerk_rms"] is None


def test_visibility_and_lost_time_hand_pattern():
    log, _ = stretched_triangle(T=10)
    log.detected[:, 0] = [1, 1, 0, 0, 0, 0, 1, 1, 1, 1]
    log.detected[:, 1] = [1, 0, 0, 0, 0, 0, 0, 1, 1, 1]
    log.detected[:, 2] = [1, 0, 0, 0, 0, 0, 0, 0, 1, 1]
    m = compute_metrics(log)
    assert m["target_visible_any"] == pytest.approx(0.6)  # ticks 0, 1, 6-9
    assert m["target_visible_all"] == pytest.approx(0.3)  # ticks 0, 8, 9
    assert m["lost_time_max"] == pytest.approx(4 * 0.04)  # ticks 2..5
    log.detected[:] = True
    m = compute_metrics(log)
    assert m["lost_time_max"] == 0.0 and m["target_visible_all"] == 1.0


def test_killed_uav_excluded():
    """uav3 dies after tick 1; its detections, position and estimates no longer count."""
    log = RunLog.empty(4, 3, side=6.0)
    log.positions[:] = [[0.0, 0.0, 7.0], [6.0, 0.0, 7.0], [3.0, 3.0, 7.0]]
    log.positions[2:, 2] = [0.0, 0.0, 7.5]  # dead uav3 drifts onto uav1
    log.alive[2:, 2] = False
    log.target[:] = [3.0, 1.0, 3.0]
    log.detected[:, 0] = [1, 1, 0, 1]
    log.detected[:, 1] = [1, 0, 0, 1]
    log.detected[:, 2] = [1, 1, 1, 1]
    log.pixel_error[log.detected] = [3.0, 4.0]  # norm 5
    log.pixel_error[0, 1] = [6.0, 8.0]  # norm 10
    log.pixel_error[2:, 2] = [300.0, 400.0]  # dead: ignored
    log.target_estimate[:, 0] = log.target + [0.3, 0.4, 0.0]  # error 0.5
    log.target_estimate[3, 1] = log.target[3] + [0.0, 0.0, 1.2]  # error 1.2
    log.target_estimate[2, 2] = log.target[2] + [10.0, 0.0, 0.0]  # dead: ignored
    m = compute_metrics(log)
    # tick 2: only the dead uav3 detects -> not visible
    assert m["target_visible_any"] == pytest.approx(0.75)
    # tick 0: all three; tick 3: both live ones
    assert m["target_visible_all"] == pytest.approx(0.5)
    assert m["lost_time_max"] == pytest.approx(0.04)
    # 7 live detections: six of norm 5, one of 10
    assert m["pixel_error_rms"] == pytest.approx(math.sqrt((6 * 25 + 100) / 7))
    # centroid (3, 1) on ticks 0-1 (error 0), (3, 0) on ticks 2-3 (error 1)
    assert m["centroid_error_rms"] == pytest.approx(math.sqrt(0.5))
    assert m["centroid_error_max"] == pytest.approx(1.0)
    # ticks 0-1: sides 6, sqrt 18, sqrt 18; ticks 2-3: the single pair uav1-uav2 = 6
    e = 6.0 - math.sqrt(18.0)
    assert m["formation_error_rms"] == pytest.approx(math.sqrt(4 * e * e / 8))
    assert m["min_separation"] == pytest.approx(math.sqrt(18.0))
    assert m["target_estimate_error_rms"] == pytest.approx(math.sqrt((4 * 0.25 + 1.44) / 5))


def test_ring_closes_over_a_lost_uav():
    """4 UAVs on a square of side 6; uav2 dies: the ring is 1-3-4 (1-3 is a diagonal)."""
    log = RunLog.empty(1, 4, side=6.0)
    log.positions[0] = [[0, 0, 7], [6, 0, 7], [6, 6, 7], [0, 6, 7]]
    log.target[:] = [3.0, 3.0, 3.0]
    assert compute_metrics(log)["formation_error_rms"] == pytest.approx(0.0)
    log.alive[0, 1] = False
    d = 6.0 * math.sqrt(2.0)
    m = compute_metrics(log)
    # pairs 1-3 (6 sqrt 2), 3-4 (6), 4-1 (6)
    assert m["formation_error_rms"] == pytest.approx(math.sqrt((d - 6.0) ** 2 / 3))
    assert m["min_separation"] == pytest.approx(6.0)
    # centroid of (0,0), (6,6), (0,6) = (2, 4) vs (3, 3)
    assert m["centroid_error_max"] == pytest.approx(math.sqrt(2.0))


def test_one_and_two_uavs():
    one = RunLog.empty(3, 1, side=6.0)
    one.positions[:] = [[1.0, 2.0, 7.0]]
    one.target[:] = [1.0, 6.0, 3.0]
    m = compute_metrics(one)
    assert m["formation_error_rms"] == 0.0
    assert m["min_separation"] is None
    assert m["centroid_error_rms"] == pytest.approx(4.0)
    two = RunLog.empty(3, 2, side=6.0)
    two.positions[:] = [[0.0, 0.0, 7.0], [7.0, 0.0, 7.0]]
    two.target[:] = [3.5, 0.0, 3.0]
    m = compute_metrics(two)
    assert m["formation_error_rms"] == pytest.approx(1.0)  # the single pair, |7 - 6|
    assert m["min_separation"] == pytest.approx(7.0)
    assert m["centroid_error_rms"] == pytest.approx(0.0)


def test_min_separation_is_3d():
    log = RunLog.empty(2, 2, side=6.0)
    log.positions[0] = [[0, 0, 7], [6, 0, 7]]
    log.positions[1] = [[0, 0, 7], [0, 0, 9]]  # stacked vertically, 2 m apart
    log.target[:] = [0.0, 0.0, 3.0]
    m = compute_metrics(log)
    assert m["min_separation"] == pytest.approx(2.0)
    assert m["formation_error_rms"] == pytest.approx(math.sqrt((0.0 + 16.0) / 2))


def test_setpoint_jerk():
    log, _ = stretched_triangle(T=4)
    log.setpoint[:, 0] = [[0, 0, 0], [1, 0, 0], [4, 0, 0], [9, 0, 0]]  # second diff 2, 2
    log.setpoint[:, 1] = [[1, 1, 0], [1, 1, 0], [np.nan] * 3, [1, 1, 0]]  # no three in a row
    log.setpoint[:, 2] = [[0, 0, 0], [0, 0, 1], [0, 0, 2], [0, 0, 3]]  # second diff 0, 0
    m = compute_metrics(log)
    assert m["setpoint_jerk_rms"] == pytest.approx(math.sqrt((4 + 4 + 0 + 0) / 4))
    log.alive[3, 2] = False  # the last triple of uav3 is gone
    m = compute_metrics(log)
    assert m["setpoint_jerk_rms"] == pytest.approx(math.sqrt((4 + 4 + 0) / 3))


def test_window():
    log, _ = stretched_triangle(T=10)
    log.t = np.arange(10) * 1.0
    log.dt = 1.0
    log.positions[5:] = [[0.0, 0.0, 7.0], [6.0, 0.0, 7.0], [3.0, math.sqrt(27.0), 7.0]]
    log.detected[:5, 0] = True
    whole = compute_metrics(log)
    assert whole["formation_error_rms"] == pytest.approx(math.sqrt(5 * 1.0 / 30))
    last = compute_metrics(log, window=(5.0, 9.0))
    assert last["formation_error_rms"] == pytest.approx(0.0, abs=1e-12)
    assert last["target_visible_any"] == 0.0
    assert last["lost_time_max"] == pytest.approx(5.0)
    first = compute_metrics(log, window=(0.0, 4.0))
    assert first["formation_error_rms"] == pytest.approx(math.sqrt(1.0 / 3.0))
    assert first["lost_time_max"] == 0.0
    empty = compute_metrics(log, window=(100.0, 200.0))
    assert empty["target_visible_any"] is None and empty["formation_error_rms"] is None


def test_times_rejected_and_json(tmp_path):
    log, _ = stretched_triangle()
    log.sim_time, log.wall_time = 60.0, 4.0
    log.rejected = {"detection": 3, "odometry": np.int64(1)}
    m = compute_metrics(log)
    assert m["realtime_factor"] == pytest.approx(15.0)
    assert m["rejected"] == {"detection": 3, "odometry": 1}
    assert (m["sim_time"], m["wall_time"]) == (60.0, 4.0)
    log.wall_time = 0.0
    assert compute_metrics(log)["realtime_factor"] is None
    p = write_metrics(tmp_path / "out" / "metrics.json", m,
                      extra={"scenario": {"seed": 0, "x": float("nan")}, "mode": "lockstep"})
    doc = json.loads(p.read_text())
    assert doc["formation_error_rms"] == pytest.approx(math.sqrt(1.0 / 3.0))
    assert doc["pixel_error_rms"] is None
    assert doc["scenario"] == {"seed": 0, "x": None} and doc["mode"] == "lockstep"
    assert list(doc)[: len(METRIC_KEYS)] == list(METRIC_KEYS)
    with pytest.raises(ValueError, match="min_separation"):
        write_metrics(tmp_path / "m.json", m, extra={"min_separation": 1.0})


def test_runlog_save_load_and_shapes(tmp_path):
    log, _ = stretched_triangle(T=6)
    log.detected[2, 1] = True
    log.pixel_error[2, 1] = [1.0, -2.0]
    log.rejected = {"detection": 2}
    log.sim_time, log.wall_time = 0.24, 0.01
    p = log.save(tmp_path / "run.npz")
    back = RunLog.load(p)
    assert back.size == 3 and back.side == 6.0 and back.rejected == {"detection": 2}
    assert np.array_equal(back.detected, log.detected)
    assert np.allclose(back.positions, log.positions)
    assert compute_metrics(back) == compute_metrics(log)
    with pytest.raises(ValueError, match="positions"):
        RunLog(t=np.zeros(2), positions=np.zeros((2, 3, 2)), alive=np.ones((2, 3)),
               detected=np.zeros((2, 3)), pixel_error=np.zeros((2, 3, 2)),
               target=np.zeros((2, 3)), target_estimate=np.zeros((2, 3, 3)),
               setpoint=np.zeros((2, 3, 3)), side=6.0, size=3)


def test_empty_log_defaults():
    log = RunLog.empty(3, 2, side=5.0)
    assert np.allclose(log.t, [0.0, 0.04, 0.08])
    assert log.alive.all() and not log.detected.any()
    assert np.isnan(log.setpoint).all() and log.ticks == 3


# -- issue 16: every pair, entries into the radius, bearings, avoided ticks -------------
def square_then_squeeze():
    """4 UAVs on a 6 m square round the target at the origin; UAVs 1 and 3 (opposite
    corners, not ring neighbours) come 1.5 m apart at ticks 2-3, apart at 4, 1.0 at 5."""
    log = RunLog.empty(6, 4, side=6.0)
    sq = np.array([[3.0, 3.0, 7.0], [-3.0, 3.0, 7.0], [-3.0, -3.0, 7.0], [3.0, -3.0, 7.0]])
    log.positions[:] = sq
    log.target[:] = [0.0, 0.0, 3.0]
    for k, gap in ((2, 1.5), (3, 1.5), (5, 1.0)):
        log.positions[k, 0] = [0.5 * gap, 0.0, 7.0]
        log.positions[k, 2] = [-0.5 * gap, 0.0, 7.0]
    return log


def test_min_separation_and_radius_entries_over_every_pair():
    log = square_then_squeeze()
    m = compute_metrics(log, radius=2.0)
    assert m["min_separation"] == pytest.approx(1.0)  # 1 and 3, no ring neighbours
    assert m["radius_entries"] == 2  # ticks 2 (stays at 3: once) and 5
    assert compute_metrics(log, radius=1.2)["radius_entries"] == 1
    # a UAV that is not live does not count: uav3 dead at the squeezes
    log.alive[2:, 2] = False
    m = compute_metrics(log, radius=2.0)
    assert m["radius_entries"] == 0
    # the others' nearest: uav1 at (0.75, 0) vs uav4 at (3, -3)
    assert m["min_separation"] == pytest.approx(math.hypot(2.25, 3.0))


def test_radius_entry_when_a_pair_comes_back_to_life():
    log = RunLog.empty(3, 2, side=6.0)
    log.positions[:] = [[0.0, 0.0, 7.0], [1.0, 0.0, 7.0]]  # always 1 m apart
    log.alive[1, 1] = False  # uav2 not live at tick 1: the pair enters again at tick 2
    assert compute_metrics(log, radius=2.0)["radius_entries"] == 2


def test_bearing_gap_max_hand_computed():
    log = square_then_squeeze()
    log.positions[:] = [[3.0, 3.0, 7.0], [-3.0, 3.0, 7.0], [-3.0, -3.0, 7.0], [3.0, -3.0, 7.0]]
    assert compute_metrics(log)["bearing_gap_max"] == pytest.approx(90.0)  # 360 / 4
    # fold: uav4 moves next to uav1 (bearing 45 -> 10 deg): gaps 35, 90, 90, 145
    log.positions[:, 3] = [math.cos(math.radians(10)), math.sin(math.radians(10)), 7.0]
    assert compute_metrics(log)["bearing_gap_max"] == pytest.approx(145.0)
    # the mean over the last 20 s only: a run of 30 s whose first 10 s are folded
    long = RunLog.empty(751, 4, side=6.0)
    long.target[:] = [0.0, 0.0, 3.0]
    long.positions[:] = [[3.0, 3.0, 7.0], [-3.0, 3.0, 7.0], [-3.0, -3.0, 7.0], [3.0, -3.0, 7.0]]
    long.positions[:250, 3] = log.positions[0, 3]
    assert compute_metrics(long)["bearing_gap_max"] == pytest.approx(90.0)


def test_avoided_ticks_counts_ticks_of_live_uavs():
    log = RunLog.empty(4, 3, side=6.0)
    log.avoided[1, 0] = log.avoided[1, 2] = True  # one tick, two UAVs: counts once
    log.avoided[3, 1] = True
    log.alive[3, 1] = False  # not live: does not count
    assert compute_metrics(log)["avoided_ticks"] == pytest.approx(0.25)


def test_avoided_survives_save_and_load(tmp_path):
    log = RunLog.empty(3, 2)
    log.avoided[2, 1] = True
    back = RunLog.load(log.save(tmp_path / "log.npz"))
    assert back.avoided.tolist() == log.avoided.tolist()


def test_separation_and_entries_against_a_loop_over_pairs():
    """Seven UAVs, some dead, one position missing: each pair's distance by hand."""
    from formation_follower.sim.analysis.metrics_pairs import radius_entries, separation

    rng = np.random.default_rng(3)
    pos = rng.uniform(-3.0, 3.0, size=(40, 7, 3))
    pos[5, 4] = np.nan
    alive = rng.random((40, 7)) > 0.15
    nearest, entries = math.inf, 0
    for a in range(7):
        for b in range(a + 1, 7):
            was_inside = False
            for t in range(40):
                dist = math.dist(pos[t, a], pos[t, b])
                live = alive[t, a] and alive[t, b] and math.isfinite(dist)
                if live:
                    nearest = min(nearest, dist)
                inside = live and dist < 1.5
                entries += inside and not was_inside
                was_inside = inside
    assert separation(pos, alive) == pytest.approx(nearest, abs=1e-12)
    assert radius_entries(pos, alive, 1.5) == entries
