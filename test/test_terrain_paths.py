"""Terrain models and target paths against hand-computed values."""

import math

import numpy as np
import pytest

from formation_follower.sim.world.speed_profile import ProfiledPath
from formation_follower.sim.world.target import (
    DEFAULT_MAX_ACCEL,
    make_path,
    target_position,
    target_velocity,
)
from formation_follower.sim.world.target_path import CirclePath, Figure8Path, WaypointPath
from formation_follower.sim.world.terrain import (
    FlatTerrain,
    HillTerrain,
    PlaneTerrain,
    SpecError,
    make_terrain,
)

# --------------------------------------------------------------------------- terrain


def test_flat_terrain():
    t = FlatTerrain(z0=1.5)
    assert t.height(3.0, -4.0) == 1.5
    assert t.gradient(3.0, -4.0) == (0.0, 0.0)
    assert np.allclose(t.normal(3.0, -4.0), [0.0, 0.0, 1.0])
    assert np.allclose(t.heights([[0, 0], [10, 10]]), [1.5, 1.5])


def test_plane_terrain_by_hand():
    t = PlaneTerrain(slope=(0.1, -0.2), z0=2.0)
    # z = 2 + 0.1 * 10 - 0.2 * 5 = 2 + 1 - 1 = 2
    assert t.height(10.0, 5.0) == pytest.approx(2.0)
    assert t.height(4.0, 0.0) == pytest.approx(2.4)
    assert t.gradient(1.0, 1.0) == (0.1, -0.2)
    # normal = (-sx, -sy, 1) / norm = (-0.1, 0.2, 1) / sqrt(1.05)
    norm = math.sqrt(0.01 + 0.04 + 1.0)
    assert np.allclose(t.normal(7.0, 3.0), [-0.1 / norm, 0.2 / norm, 1.0 / norm])
    assert np.allclose(t.heights(np.array([[10.0, 5.0], [4.0, 0.0]])), [2.0, 2.4])


def test_hill_terrain_by_hand():
    t = HillTerrain(height=2.0, sigma=4.0, center=(1.0, 1.0))
    assert t.height(1.0, 1.0) == pytest.approx(2.0)
    # r = 4 = sigma -> z = 2 exp(-1/2)
    assert t.height(5.0, 1.0) == pytest.approx(2.0 * math.exp(-0.5))
    # dz/dx = -h (x - cx) / sigma^2 exp(-r^2 / 2 sigma^2) = -2 * 4 / 16 * e^-0.5
    gx, gy = t.gradient(5.0, 1.0)
    assert gx == pytest.approx(-0.5 * math.exp(-0.5))
    assert gy == pytest.approx(0.0)
    assert t.gradient(1.0, 1.0) == (0.0, 0.0)
    n = t.normal(5.0, 1.0)
    assert np.allclose(n, np.array([-gx, 0.0, 1.0]) / math.hypot(gx, 1.0))
    # vectorised form agrees with the scalar one
    xy = np.array([[5.0, 1.0], [1.0, -3.0], [0.0, 0.0]])
    assert np.allclose(t.heights(xy), [t.height(*p) for p in xy])


def test_hill_gradient_matches_finite_difference():
    t = HillTerrain(height=-3.0, sigma=5.0, center=(2.0, -1.0), z0=1.0)
    x, y, h = 4.0, 1.5, 1e-6
    gx, gy = t.gradient(x, y)
    assert gx == pytest.approx((t.height(x + h, y) - t.height(x - h, y)) / (2 * h), rel=1e-6)
    assert gy == pytest.approx((t.height(x, y + h) - t.height(x, y - h)) / (2 * h), rel=1e-6)


def test_make_terrain_both_forms():
    flat = make_terrain({"type": "flat"})
    assert isinstance(flat, FlatTerrain) and flat.z0 == 0.0
    assert isinstance(make_terrain(None), FlatTerrain)
    a = make_terrain({"type": "plane", "slope": [0.1, 0.0]})
    b = make_terrain({"type": "plane", "plane": {"slope": [0.1, 0.0]}})
    assert isinstance(a, PlaneTerrain) and a.slope == b.slope == (0.1, 0.0)
    h1 = make_terrain({"type": "hill", "height": 2, "sigma": 8, "center": [10, 0]})
    h2 = make_terrain({"type": "hill", "hill": {"height": 2, "sigma": 8, "center": [10, 0]}})
    assert isinstance(h1, HillTerrain)
    expected = (2.0, 8.0, (10.0, 0.0))
    assert (h1.peak, h1.sigma, h1.center) == (h2.peak, h2.sigma, h2.center) == expected
    # blocks and flat keys of the other types are ignored
    c = make_terrain({"type": "flat", "plane": {"slope": [1, 1]}, "hill": {"height": 1},
                      "sigma": 3})
    assert isinstance(c, FlatTerrain)
    # a nested value wins over the flat one
    d = make_terrain({"type": "plane", "slope": [1, 0], "plane": {"slope": [0, 0.5]}})
    assert d.slope == (0.0, 0.5)


@pytest.mark.parametrize(
    "spec, key",
    [
        ({"type": "mountain"}, "type"),
        ({}, "type"),
        ({"type": "plane"}, "slope"),
        ({"type": "plane", "slope": [0.1]}, "slope"),
        ({"type": "plane", "plane": {"slope": [0.1, "x"]}}, "plane.slope"),
        ({"type": "hill", "height": 1.0, "sigma": 0.0}, "sigma"),
        ({"type": "hill", "hill": {"height": 1.0, "sigma": -1.0}}, "hill.sigma"),
        ({"type": "flat", "slop": [1, 0]}, "slop"),
        ({"type": "hill", "height": 1, "sigma": 1, "hill": {"radius": 3}}, "hill.radius"),
        ({"type": "hill", "hill": [1, 2]}, "hill"),
    ],
)
def test_make_terrain_errors(spec, key):
    with pytest.raises(SpecError) as err:
        make_terrain(spec)
    assert err.value.key == key
    assert "\n" not in str(err.value)
    assert str(err.value).startswith(f"{key} = ")


# --------------------------------------------------------------------------- paths


def thesis_path():
    return WaypointPath([(0, 0), (32, 0), (0, 0)], speed=0.8, pauses=[(40.0, 10.0)])


def test_waypoint_path_thesis_run():
    p = thesis_path()
    assert p.position(0.0) == (0.0, 0.0)
    assert p.position(20.0) == pytest.approx((16.0, 0.0))  # 0.8 * 20
    assert p.position(40.0) == pytest.approx((32.0, 0.0))  # the turning point
    for t in (40.0, 42.5, 45.0, 49.99):
        assert p.position(t) == pytest.approx((32.0, 0.0))  # paused
        assert p.velocity(t) == (0.0, 0.0)
    assert p.position(55.0) == pytest.approx((28.0, 0.0))  # 32 - 0.8 * 5
    assert p.position(60.0) == pytest.approx((24.0, 0.0))
    assert p.velocity(20.0) == pytest.approx((0.8, 0.0))
    assert p.velocity(55.0) == pytest.approx((-0.8, 0.0))
    assert p.velocity(50.0) == pytest.approx((-0.8, 0.0))  # moving again, heading back
    # the end: 64 m at 0.8 m/s = 80 s moving + 10 s paused = 90 s, then it stays
    assert p.position(90.0) == pytest.approx((0.0, 0.0))
    assert p.position(200.0) == (0.0, 0.0)
    assert p.velocity(200.0) == (0.0, 0.0)
    assert p.position(-1.0) == (0.0, 0.0)
    assert p.length == 64.0


def test_waypoint_positions_vectorised_match_scalar():
    p = WaypointPath([(0, 0), (3, 4), (3, 10), (3, 10), (-1, 10)], speed=1.5,
                     pauses=[(2.0, 1.0), (2.5, 2.0), (9.0, 0.5)])
    ts = np.linspace(-1.0, 20.0, 211)
    got = p.positions(ts)
    assert got.shape == (211, 2)
    assert np.allclose(got, [p.position(t) for t in ts])
    # merged pause [2, 4.5): at t = 6 it moved 1.5 * (6 - 2.5) = 5.25 m: 5 m to (3, 4),
    # then 0.25 m up
    assert p.position(6.0) == pytest.approx((3.0, 4.25))


def test_waypoint_velocity_matches_finite_difference():
    p = WaypointPath([(0, 0), (3, 4), (3, 10)], speed=2.0)
    assert p.velocity(1.0) == pytest.approx((1.2, 1.6))  # 2 * (3, 4) / 5
    assert p.velocity(3.0) == pytest.approx((0.0, 2.0))
    assert p.velocity(2.5) == pytest.approx((0.0, 2.0))  # at the corner: the segment ahead


def test_single_point_and_zero_speed():
    p = WaypointPath([(1.0, 2.0)], speed=1.0)
    assert p.position(10.0) == (1.0, 2.0)
    assert p.velocity(10.0) == (0.0, 0.0)
    assert np.allclose(p.positions([0.0, 5.0]), [[1.0, 2.0], [1.0, 2.0]])
    q = WaypointPath([(0, 0), (5, 0)], speed=0.0)
    assert q.position(10.0) == (0.0, 0.0) and q.velocity(10.0) == (0.0, 0.0)


def test_circle_path():
    c = CirclePath(center=(1.0, 2.0), radius=5.0, speed=2.0)
    assert c.position(0.0) == pytest.approx((6.0, 2.0))
    # a quarter turn takes (pi/2 * 5) / 2 s
    tq = math.pi * 5.0 / 4.0
    assert c.position(tq) == pytest.approx((1.0, 7.0))
    assert c.velocity(0.0) == pytest.approx((0.0, 2.0))
    for t in np.linspace(0.0, 30.0, 13):
        assert math.hypot(*c.velocity(t)) == pytest.approx(2.0)
    ts = np.linspace(0.0, 30.0, 3001)
    pts = c.positions(ts)
    speed = np.linalg.norm(np.diff(pts, axis=0), axis=1) / np.diff(ts)
    assert np.allclose(speed, 2.0, rtol=1e-4)
    assert np.allclose(c.velocities(ts[:5]), [c.velocity(t) for t in ts[:5]])


def test_figure8_path_speed_and_shape():
    f = Figure8Path(center=(2.0, -1.0), size=10.0, speed=1.5)
    assert f.position(0.0) == pytest.approx((2.0, -1.0))
    assert f.length == pytest.approx(60.972, rel=1e-4)  # 6.0972 a (Gerono lemniscate)
    ts = np.linspace(0.0, 2.0 * f.length / 1.5, 8001)
    pts = f.positions(ts)
    speed = np.linalg.norm(np.diff(pts, axis=0), axis=1) / np.diff(ts)
    assert np.allclose(speed, 1.5, rtol=2e-3)
    for t in ts[::400]:
        assert math.hypot(*f.velocity(t)) == pytest.approx(1.5)
    assert np.allclose(pts, [f.position(t) for t in ts], atol=1e-9)
    assert pts[:, 0].max() == pytest.approx(12.0, abs=1e-3)
    assert pts[:, 0].min() == pytest.approx(-8.0, abs=1e-3)
    assert pts[:, 1].max() == pytest.approx(-1.0 + 5.0, abs=1e-3)
    # the velocity is the derivative of the position
    t, h = 7.3, 1e-4
    (x0, y0), (x1, y1) = f.position(t - h), f.position(t + h)
    assert f.velocity(t) == pytest.approx(((x1 - x0) / (2 * h), (y1 - y0) / (2 * h)), rel=1e-3)
    # one lap later it is back at the centre
    assert f.position(f.length / 1.5) == pytest.approx((2.0, -1.0), abs=1e-9)


def test_make_path_forms():
    inf = math.inf  # max_accel: .inf, the thesis' instant starts
    p = make_path({"type": "waypoints", "points": [[0, 0], [32, 0], [0, 0]], "speed": 0.8,
                   "pauses": [[40.0, 10.0]], "max_accel": inf})
    assert isinstance(p, WaypointPath) and p.position(55.0) == pytest.approx((28.0, 0.0))
    c1 = make_path({"type": "circle", "center": [0, 0], "radius": 3, "speed": 1,
                    "max_accel": inf})
    c2 = make_path({"type": "circle", "max_accel": inf,
                    "circle": {"center": [0, 0], "radius": 3, "speed": 1}})
    assert isinstance(c1, CirclePath) and c1.position(2.0) == c2.position(2.0)
    f = make_path({"type": "figure8", "size": 4, "speed": 1, "max_accel": inf})
    assert isinstance(f, Figure8Path) and f.center == (0.0, 0.0)
    # blocks of other types are ignored
    w = make_path({"type": "waypoints", "points": [[0, 0]], "speed": 1,
                   "circle": {"radius": 1}})
    assert isinstance(w, WaypointPath)  # one point: it never moves
    # switching the type keeps the flat keys it shares; the nested block wins
    c3 = make_path({"type": "circle", "points": [[0, 0]], "speed": 0.8, "pauses": [[1, 1]],
                    "max_accel": inf,
                    "circle": {"center": [-10, 0], "radius": 10, "speed": 2.0}})
    assert isinstance(c3, CirclePath) and c3.speed == 2.0 and c3.position(0.0) == (0.0, 0.0)
    # without max_accel every path is acceleration-limited at 2 m/s^2
    for spec in ({"type": "waypoints", "points": [[0, 0], [1, 0]], "speed": 1},
                 {"type": "circle", "radius": 3, "speed": 1},
                 {"type": "figure8", "size": 4, "speed": 1}):
        path = make_path(spec)
        assert isinstance(path, ProfiledPath) and path.max_accel == DEFAULT_MAX_ACCEL == 2.0
        assert path.position(0.0) == pytest.approx(make_path({**spec, "max_accel": inf})
                                                   .position(0.0))


@pytest.mark.parametrize(
    "spec, key",
    [
        ({"type": "spiral", "speed": 1}, "type"),
        ({"type": "waypoints", "speed": 1}, "points"),
        ({"type": "waypoints", "points": [], "speed": 1}, "points"),
        ({"type": "waypoints", "points": [[0, 0], [1]], "speed": 1}, "points[1]"),
        ({"type": "waypoints", "points": [[0, 0]], "speed": -0.8}, "speed"),
        ({"type": "waypoints", "points": [[0, 0]], "speed": 1, "pauses": [[-1, 2]]}, "pauses[0]"),
        ({"type": "circle", "center": [0, 0], "radius": 0, "speed": 1}, "radius"),
        ({"type": "circle", "circle": {"radius": 1, "speed": -1}}, "circle.speed"),
        ({"type": "figure8", "size": -2, "speed": 1}, "size"),
        ({"type": "circle", "radius": 1, "speed": 1, "radius_m": 2}, "radius_m"),
        ({"type": "circle", "radius": 1, "speed": 1, "max_accel": 0}, "max_accel"),
        ({"type": "circle", "radius": 1, "speed": 1, "max_accel": None}, "max_accel"),
        ({"type": "circle", "radius": 1, "speed": 1, "max_accel": "fast"}, "max_accel"),
        ({"type": "waypoints", "points": [[0, 0]], "speed": 1, "corner_radius": -1},
         "corner_radius"),
        ({"type": "waypoints", "points": [[0, 0]], "speed": 1, "corner_radius": 3,
          "max_accel": math.inf}, "corner_radius"),
    ],
)
def test_make_path_errors(spec, key):
    with pytest.raises(SpecError) as err:
        make_path(spec)
    assert err.value.key == key
    assert "\n" not in str(err.value)


def test_target_position_and_velocity_on_terrain():
    path = WaypointPath([(0, 0), (10, 0)], speed=1.0)
    plane = PlaneTerrain(slope=(0.5, 0.0), z0=1.0)
    # at t = 4: (4, 0), ground 1 + 2 = 3, target 3 m above it
    assert target_position(path, plane, 3.0, 4.0) == pytest.approx((4.0, 0.0, 6.0))
    assert target_velocity(path, plane, 4.0) == pytest.approx((1.0, 0.0, 0.5))
    assert target_position(path, FlatTerrain(), 0.5, 20.0) == pytest.approx((10.0, 0.0, 0.5))
