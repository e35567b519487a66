"""The acceleration-limited target paths (target.path.max_accel): the bound on the total
acceleration checked by differentiating the positions numerically, ramps, corners, stops
and pauses against hand values."""

import math
from pathlib import Path

import numpy as np
import pytest

from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.world.target import make_path
from formation_follower.sim.world.target_path import WaypointPath

TRACK = Path(__file__).resolve().parents[1] / "config" / "tracks" / "cyclist_loop.csv"

H = 1e-3  # s, the step of the numerical derivatives
WAYPOINTS = {"type": "waypoints", "speed": 6.0, "max_accel": 2.0,
             "points": [[0, 0], [40, 0], [40, 40], [45, 41], [0, 40], [0, 0], [30, 0]],
             "pauses": [[12.0, 2.0], [30.0, 1.0]]}
PATHS = {
    "waypoints": WAYPOINTS,
    "thesis_run": {"type": "waypoints", "points": [[0, 0], [32, 0], [0, 0]], "speed": 0.8,
                   "pauses": [[40.0, 10.0]], "max_accel": 2.0},
    "corner_radius": dict(WAYPOINTS, corner_radius=4.0, max_accel=3.0),
    "circle": {"type": "circle", "center": [3, -2], "radius": 5.0, "speed": 6.0,
               "max_accel": 2.0},
    "figure8": {"type": "figure8", "center": [1, 2], "size": 20.0, "speed": 6.0,
                "max_accel": 2.5},
    "random": {"type": "random", "speed": 6.0, "min_speed": 3.0, "min_radius": 8.0,
               "area": [80, 60], "length": 500.0, "seed": 3, "max_accel": 2.0},
    "file": {"type": "file", "file": str(TRACK), "max_accel": 2.0, "speed": 7.4},
}


def derivatives(path, t_end: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times, velocity and acceleration by central differences of the positions."""
    t = np.arange(0.0, t_end, H)
    x = path.positions(t)
    return t[1:-1], (x[2:] - x[:-2]) / (2 * H), (x[2:] - 2 * x[1:-1] + x[:-2]) / H**2


@pytest.mark.parametrize("name", sorted(PATHS))
def test_no_sample_above_max_accel(name):
    spec = dict(PATHS[name])
    top = spec.pop("speed") if name == "file" else spec["speed"]  # the track's fastest step
    path = make_path(spec)
    t, v, acc = derivatives(path, 90.0)
    norm = np.linalg.norm(acc, axis=1)
    # (1e-5: the rounding of positions at t ~ 100 s over H^2)
    assert norm.max() <= spec["max_accel"] * (1 + 1e-5)
    assert norm.max() >= 0.99 * spec["max_accel"]  # the bound is used, not merely kept
    # the velocity the path reports is the derivative of its positions
    assert np.abs(path.velocities(t) - v).max() < 1e-3 * spec["max_accel"]
    assert np.linalg.norm(v, axis=1).max() <= top + 1e-9
    # the scalar and the vectorised forms agree
    some = t[::997]
    assert np.allclose([path.position(float(s)) for s in some], path.positions(some),
                       atol=1e-12, rtol=0)
    assert np.allclose([path.velocity(float(s)) for s in some], path.velocities(some),
                       atol=1e-12, rtol=0)


@pytest.mark.parametrize("name", ["waypoints", "thesis_run", "circle"])
def test_the_instant_path_breaks_the_bound(name):
    """The same path with max_accel .inf (the thesis' instant starts) fails the check:
    the jumps of its speed, or 36 / 5 m/s^2 round the circle."""
    spec = {k: v for k, v in PATHS[name].items() if k != "corner_radius"}
    _, _, acc = derivatives(make_path(dict(spec, max_accel=math.inf)), 90.0)
    assert np.linalg.norm(acc, axis=1).max() > 3.0 * spec["max_accel"]


def test_ramp_0_to_5_in_v_over_a():
    path = make_path({"type": "waypoints", "points": [[0, 0], [100, 0]], "speed": 5.0,
                      "max_accel": 2.0})
    ramp = 5.0 / 2.0  # v / a
    assert path.velocity(ramp) == pytest.approx((5.0, 0.0), abs=1e-12)
    assert path.velocity(ramp - 0.01)[0] == pytest.approx(5.0 - 0.02)
    assert path.velocity(1.0) == pytest.approx((2.0, 0.0))  # a t
    assert path.position(ramp) == pytest.approx((6.25, 0.0))  # v^2 / 2a
    # it arrives at rest: 100 m at 5 m/s plus v / 2a for starting and for stopping
    end = 100.0 / 5.0 + ramp
    assert path.position(end) == pytest.approx((100.0, 0.0), abs=1e-9)
    assert path.velocity(end - 0.5)[0] == pytest.approx(1.0)
    assert path.velocity(end + 5.0) == (0.0, 0.0)


def test_pause_stops_at_its_place():
    # instant: at x = 5 when the pause starts at 5 s; limited: 0.25 s later for the start
    # and 0.25 s for the braking (v / 2a each), there until 8.5 s, 1 m/s again at 9 s
    path = make_path({"type": "waypoints", "points": [[0, 0], [20, 0]], "speed": 1.0,
                      "pauses": [[5.0, 3.0]], "max_accel": 2.0})
    for t in (5.5, 7.0, 8.5):
        assert path.position(t) == pytest.approx((5.0, 0.0), abs=1e-12)
        assert path.velocity(t) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert path.position(10.0) == pytest.approx((5.25 + 1.0, 0.0))
    assert path.velocity(9.0) == pytest.approx((1.0, 0.0))


def corner_path(**extra):
    return make_path({"type": "waypoints", "points": [[0, 0], [40, 0], [40, 40]],
                      "speed": 6.0, "max_accel": 2.0, **extra})


@pytest.mark.parametrize("radius, corner_speed", [(None, 6.0), (5.0, math.sqrt(10.0))])
def test_rounded_corner(radius, corner_speed):
    # default radius v^2 / a = 18 m: the corner at full speed; 5 m: at sqrt(a r)
    path = corner_path(**({} if radius is None else {"corner_radius": radius}))
    r = 18.0 if radius is None else radius
    t = np.arange(5.0, 12.0, 0.001)
    x = path.positions(t)
    gap = np.linalg.norm(x - [40.0, 0.0], axis=1)
    k = int(np.argmin(gap))
    assert gap[k] == pytest.approx(r * (math.sqrt(2.0) - 1.0), rel=1e-5)  # arc middle
    assert np.linalg.norm(path.velocity(float(t[k]))) == pytest.approx(corner_speed, rel=1e-5)


def test_circle_speed_capped_by_the_turn():
    path = make_path(PATHS["circle"])  # r = 5 m, 6 m/s asked, 2 m/s^2
    t = np.arange(20.0, 60.0, 0.1)
    speed = np.linalg.norm(path.velocities(t), axis=1)
    assert speed == pytest.approx(math.sqrt(2.0 * 5.0), rel=1e-12)  # sqrt(a r)
    assert np.linalg.norm(path.positions(t) - [3.0, -2.0], axis=1) == pytest.approx(5.0)
    assert path.position(0.0) == pytest.approx((8.0, -2.0))


def test_figure8_keeps_the_lemniscate():
    path = make_path(PATHS["figure8"])
    x = path.positions(np.arange(0.0, 60.0, 0.05)) - [1.0, 2.0]
    a = 20.0
    # the Gerono lemniscate: (y / a)^2 = (x / a)^2 (1 - (x / a)^2)
    u, w = x[:, 0] / a, x[:, 1] / a
    assert np.abs(w * w - u * u * (1.0 - u * u)).max() * a < 1e-3
    assert path.position(0.0) == pytest.approx((1.0, 2.0))
    # 6 m/s where the curve allows it, sqrt(a_max rho) in the tightest turns: the
    # curvature |x'y'' - y'x''| / |p'|^3 of (a sin phi, a sin phi cos phi)
    phi = np.linspace(0.0, 2.0 * math.pi, 100001)
    num = np.abs(-2.0 * np.cos(phi) * np.sin(2 * phi) + np.cos(2 * phi) * np.sin(phi))
    kappa = num / (np.hypot(np.cos(phi), np.cos(2 * phi)) ** 3 * a)
    speed = np.linalg.norm(path.velocities(np.arange(30.0, 90.0, 0.01)), axis=1)
    assert speed.max() == pytest.approx(6.0)
    assert speed.min() == pytest.approx(math.sqrt(2.5 / kappa.max()), rel=2e-3)


SCENARIOS = Path(__file__).resolve().parents[1] / "config" / "scenarios"
THESIS = ("fig", "baseline_alone", "reliability_n6")


@pytest.mark.parametrize("file", sorted(SCENARIOS.glob("*.yaml")), ids=lambda p: p.stem)
def test_shipped_scenarios_max_accel(file):
    """The thesis figures keep the instant starts (max_accel: .inf, their numbers
    unchanged); every other shipped scenario says 2 m/s^2, for each formation's target."""
    sc = load_scenario(file)
    if file.stem.startswith(THESIS):
        assert sc.target.path["max_accel"] == math.inf
        assert isinstance(sc.build_path(), WaypointPath)
        return
    if not sc.formations:
        assert sc.target.path["max_accel"] == 2.0
    for target in [entry.target for entry in sc.formations] or [sc.target]:
        assert target.build_path().max_accel == 2.0
