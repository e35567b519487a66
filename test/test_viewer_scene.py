"""The viewer's geometry, series and events against hand computations, and the lockstep
tick hook against the run's own log (watching must not change the run)."""

import math

import numpy as np
import pytest

from formation_follower.core.follower import default_camera
from formation_follower.core.geometry import quat_from_euler
from formation_follower.core.params.follower_params import make_params
from formation_follower.paths import config_dir
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.sim.analysis.metrics_pairs import separation
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world
from formation_follower.sim.world.terrain import PlaneTerrain
from formation_follower.viewer.events import DiagnosticWatch, EventWatch, track_events
from formation_follower.viewer.scene_geometry import (
    camera_frusta,
    closest_pair,
    corner_rays,
    ground_hits,
    largest_gap,
    tick_series,
)
from formation_follower.viewer.stream import LockstepTap
from formation_follower.viewer.track import TrackBuilder, ViewSetup, ViewTrack, heading_quats

SCENARIO = config_dir() / "scenarios" / "default.yaml"


def _track(t, positions, target=None, alive=None, pixels=None, avoided=None, quats=None):
    T, N = positions.shape[:2]
    return ViewTrack(
        np.asarray(t, float), np.zeros((T, 3)) if target is None else target, positions,
        np.tile([0.0, 0.0, 0.0, 1.0], (T, N, 1)) if quats is None else quats,
        np.ones((T, N), bool) if alive is None else alive,
        np.full((T, N, 2), np.nan) if pixels is None else pixels, np.full((T, N, 3), np.nan),
        np.zeros((T, N), bool) if avoided is None else avoided)


def _setup(n, **kw):
    cam = default_camera(make_params({}))
    return ViewSetup(names=tuple(f"uav{i}" for i in range(1, n + 1)), cameras=(cam,) * n, **kw)


def test_footprint_near_edge_lies_where_the_bottom_ray_meets_the_ground():
    """A level UAV at height h, camera pitched down by p: the ray of the bottom corner
    (u, H) is, body frame (x ahead, y left, z up), (cos p - a sin p, -b, -sin p - a cos p)
    with a = (H - c_y) / f_y, b = (u - c_x) / f_x; it meets flat ground where its z has
    come down h (trigonometry, against the camera model's rotation matrices)."""
    cam = default_camera(make_params({"cx": 0.0, "cy": 0.0, "cz": 0.0}))
    ins, h, p = cam.intrinsics, 7.0, cam.mount.pitch
    setup = ViewSetup(names=("uav1",), cameras=(cam,))
    centre, feet = camera_frusta(_track([0.04], np.array([[[0.0, 0.0, h]]])), setup)
    a = (ins.height - ins.cy) / ins.fy
    scale = h / (math.sin(p) + a * math.cos(p))
    for corner, u in ((2, ins.width), (3, 0.0)):  # (W, H) and (0, H)
        b = (u - ins.cx) / ins.fx
        expected = [scale * (math.cos(p) - a * math.sin(p)), -scale * b, 0.0]
        assert feet[0, 0, corner] == pytest.approx(expected, abs=1e-9)
    assert feet[0, 0, 2, 0] == pytest.approx(h / math.tan(p + math.atan(a)))
    assert np.allclose(centre[0, 0], [0.0, 0.0, h])


def test_ground_hits_lie_on_a_sloped_plane_and_on_their_rays():
    terrain = PlaneTerrain(slope=(0.1, -0.05))
    origin = np.array([[1.0, 2.0, 9.0], [-3.0, 0.5, 6.0]])
    rays = np.array([[1.0, 0.2, -0.8], [-0.3, 0.4, -1.0]])
    hits = ground_hits(origin, rays, terrain)
    assert np.allclose(hits[:, 2], terrain.heights(hits[:, :2]), atol=1e-9)
    d = (hits - origin) / np.linalg.norm(hits - origin, axis=1, keepdims=True)
    assert np.allclose(d, rays / np.linalg.norm(rays, axis=1, keepdims=True), atol=1e-9)
    up = ground_hits(origin[:1], np.array([[1.0, 0.0, 0.1]]), terrain, max_range=25.0)
    assert np.linalg.norm(up[0] - origin[0]) == pytest.approx(25.0)


def test_corner_rays_reproject_to_the_image_corners():
    cam = default_camera(make_params({}))
    K, ins = cam.intrinsics.K, cam.intrinsics
    uv = corner_rays(cam) @ K.T
    assert np.allclose(uv[:, :2] / uv[:, 2:], [[0, 0], [ins.width, 0],
                                               [ins.width, ins.height], [0, ins.height]])


def test_largest_gap_of_three_uavs_on_a_half_circle():
    pos = np.array([[5.0, 0.0, 7.0], [0.0, 5.0, 7.0], [-5.0, 0.0, 7.0]])
    start, width = largest_gap(pos, np.ones(3, bool), np.zeros(3))
    assert (start, width) == pytest.approx((180.0, 180.0))
    assert largest_gap(pos, np.array([True, False, False]), np.zeros(3)) is None


def test_tick_series_by_hand():
    # two UAVs 3 m then 4 m apart, the target moving 1 m per 0.04 s tick, one camera on it
    pos = np.array([[[0, 0, 7], [3, 0, 7]], [[0, 0, 7], [0, 4, 7]]], float)
    target = np.array([[0, -10, 0], [1, -10, 0]], float)
    pixels = np.full((2, 2, 2), np.nan)
    pixels[1, 0] = (600, 300)
    s = tick_series(_track([0.04, 0.08], pos, target=target, pixels=pixels))
    assert s["separation"] == pytest.approx([3.0, 4.0])
    assert s["visible"].tolist() == [0.0, 1.0]
    assert s["visible_fraction"][1] == pytest.approx(0.5)
    assert math.isnan(s["speed_target"][0]) and s["speed_target"][1] == pytest.approx(25.0)
    assert s["speed_uav_max"][1] == pytest.approx(5.0 / 0.04)  # (3, 0) -> (0, 4)
    assert s["gap_even"].tolist() == [180.0, 180.0]


def test_closest_pair_per_tick_has_the_run_separation_as_its_minimum():
    rng = np.random.default_rng(3)
    pos = rng.normal(0.0, 5.0, (40, 5, 3))
    live = rng.random((40, 5)) > 0.3
    live[7] = [True, False, False, False, False]  # one live UAV: no pair
    per_tick = closest_pair(pos, live)
    assert np.isnan(per_tick[7])
    assert np.nanmin(per_tick) == pytest.approx(separation(pos, live))
    for k in (0, 11, 39):
        js = np.flatnonzero(live[k])
        pairs = [np.linalg.norm(pos[k, a] - pos[k, b]) for a in js for b in js if a < b]
        assert per_tick[k] == pytest.approx(min(pairs))


def test_events_of_a_made_up_run():
    t = np.arange(1, 101) * 0.04  # 4 s
    T, N = len(t), 3
    alive = np.ones((T, N), bool)
    alive[60:, 1] = False  # uav2 silent from 2.44 s: a drop-out (no kill), heard at tick 80
    alive[80:, 1] = True
    alive[40:, 2] = False  # uav3 killed at 1.1 s (scenario)
    avoided = np.zeros((T, N), bool)
    avoided[10:15, 0] = avoided[20:22, 0] = True  # 0.2 s apart: one manoeuvre
    avoided[50, 0] = True  # a second one
    pixels = np.full((T, N, 2), 600.0)
    pixels[30:60, 0] = np.nan  # uav1 blind 1.2 s
    setup = _setup(N, kills={3: 1.1}, blackouts=((3.0, 0.5),))
    ev = track_events(_track(t, np.zeros((T, N, 3)), alive=alive, pixels=pixels,
                             avoided=avoided), setup)
    got = [(e.kind, e.uav, round(e.t, 2)) for e in ev]
    assert ("kill", 3, 1.1) in got and not any(k == "dropout" and u == 3 for k, u, _ in got)
    assert ("dropout", 2, round(t[60] - 0.5, 2)) in got
    assert ("rejoin", 2, round(t[80], 2)) in got
    assert [x for x in got if x[0] == "avoidance"] == [("avoidance", 1, round(t[10], 2)),
                                                       ("avoidance", 1, round(t[50], 2))]
    assert [x for x in got if x[0] == "target_lost"] == [("target_lost", 1, round(t[30], 2))]
    assert ("blackout", None, 3.0) in got
    # the same events tick by tick as at once
    watch = EventWatch(setup)
    track = _track(t, np.zeros((T, N, 3)), alive=alive, pixels=pixels, avoided=avoided)
    pieces = [e for k in range(0, T, 7) for e in watch.update(track.rows(k, k + 7))]
    assert sorted((e.kind, e.uav, e.t) for e in pieces) == sorted((e.kind, e.uav, e.t)
                                                                  for e in ev)


def test_a_diagnostic_error_is_an_event_once_and_clears():
    w = DiagnosticWatch()
    values = {"event": "intruder", "topic": "/uav1/target_detection", "node": "/spy"}
    first = w.update(6.0, 2, "uav1/follower/graph", "foreign publisher", values)
    assert (first.kind, first.uav, first.level) == ("intruder", 1, "ERROR")
    assert "/spy" in first.text and "/uav1/target_detection" in first.text
    assert w.update(6.5, 2, "uav1/follower/graph", "foreign publisher", values) is None
    assert w.update(7.0, 1, "uav2/follower/rejected", "3 inputs dropped", {}) is None
    done = w.update(9.0, 0, "uav1/follower/graph", "clean", {})
    assert (done.kind, done.t) == ("cleared", 9.0)
    other = w.update(9.5, 2, "recorder", "disk full", {})
    assert other.kind == "error" and other.uav is None
    # the graph watch's own status (nodes/graph_watch.py): named .../graph, no event value
    graph = w.update(10.0, 2, "uav3/follower/graph", "1 stranger: /uav3/odometry <- /spy",
                     {"stranger0.node": "/spy", "watched_topics": "9"})
    assert (graph.kind, graph.uav) == ("intruder", 3) and "/spy" in graph.text
    liar = w.update(11.0, 2, "uav1/uav1/follower/members", "uav4 implausible",
                    {"event": "implausible", "member0.name": "uav4"})
    assert liar.kind == "implausible" and "uav4" in liar.text


def test_heading_quats_look_at_the_aim():
    pos = np.array([[[0.0, 0.0, 7.0], [2.0, 2.0, 7.0]]])
    q = heading_quats(pos, np.array([[2.0, 0.0, 0.0]]))
    assert np.allclose(q[0, 0], quat_from_euler(0.0, 0.0, 0.0))
    assert np.allclose(q[0, 1], quat_from_euler(0.0, 0.0, -math.pi / 2))


@pytest.fixture(scope="module")
def watched():
    """A short default run with noise, drops and a kill, without and with the tap."""
    sets = ["duration=6", "faults.kill=[[2, 3.0]]", "camera.noise_px=1.0",
            "faults.drop_rate=0.05"]
    sc = load_scenario(SCENARIO, sets)
    plain = LockstepSim(build_world(sc)).run()
    tap = LockstepTap(TrackBuilder(sc.formation.size))
    log = LockstepSim(build_world(sc)).run(on_tick=tap)
    return plain, log, tap.builder.track()


def test_watching_does_not_change_the_run(watched):
    plain, log, _ = watched
    for field in ("positions", "alive", "detected", "target_estimate", "setpoint"):
        assert np.array_equal(getattr(plain, field), getattr(log, field), equal_nan=True), field


def test_the_tap_sees_what_the_log_records(watched):
    _, log, track = watched
    assert np.allclose(track.t, log.t)
    assert np.array_equal(track.positions, log.positions, equal_nan=True)
    assert np.array_equal(track.target, log.target)
    assert np.array_equal(track.alive, log.alive)
    assert np.array_equal(track.estimates, log.target_estimate, equal_nan=True)
    assert np.array_equal(track.avoided, log.avoided)
    assert not track.alive[-1, 1] and track.alive[:70, 1].all()  # uav2 killed at 3 s
    # the tap keeps a detection until it is older than the timeout, the log only when
    # stamped before the tick: they agree on all but a few ticks
    agree = np.mean(track.detected == log.detected)
    assert agree > 0.9, agree
    q = np.linalg.norm(track.quats[track.alive], axis=1)
    assert np.allclose(q, 1.0)
