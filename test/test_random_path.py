"""The seeded random path (target.path.type: random): its seed, its bounds on the area,
curvature and speed, and the scenario's seed as its default."""

import numpy as np
import pytest

from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world, target_parameters
from formation_follower.sim.world.target import make_path
from formation_follower.sim.world.terrain import SpecError

SPEC = {"type": "random", "speed": 6.0, "min_speed": 2.0, "min_radius": 8.0,
        "area": [80.0, 50.0], "center": [10.0, -5.0], "length": 800.0, "max_accel": 2.0}
T = np.arange(0.0, 400.0, 0.05)


@pytest.mark.parametrize("seed", [0, 1, 2, 7])
def test_bounds(seed):
    path = make_path(dict(SPEC, seed=seed))
    x = path.positions(T)
    assert np.all(np.abs(x[:, 0] - 10.0) <= 40.0) and np.all(np.abs(x[:, 1] + 5.0) <= 25.0)
    assert path.position(0.0) == pytest.approx((10.0, -5.0))
    curv = np.abs(np.asarray(path.spline.k))
    assert curv.max() <= 1.0 / 8.0 * (1 + 1e-12)  # min_radius
    assert curv.max() > 0.0  # it turns
    assert path.spline.length == pytest.approx(800.0)  # length
    cruise = {v for _, _, v in path.profile.cells}
    assert min(cruise) >= 2.0 and max(cruise) <= 6.0 and len(cruise) > 3
    speed = np.linalg.norm(path.velocities(T), axis=1)
    assert speed.max() <= 6.0 + 1e-9 and speed[-1] < 1e-9  # it stops at the end


def test_seeded():
    a, b = make_path(dict(SPEC, seed=4)), make_path(dict(SPEC, seed=4))
    assert np.array_equal(a.positions(T), b.positions(T))
    c = make_path(dict(SPEC, seed=5))
    assert np.abs(a.positions(T) - c.positions(T)).max() > 1.0
    # without its own seed the path takes the one it is given (the scenario's)
    assert np.array_equal(make_path(SPEC, seed=4).positions(T), a.positions(T))


def test_scenario_seed_and_the_target_node(tmp_path):
    sc = tmp_path / "roam.yaml"
    sc.write_text("seed: 3\ntarget:\n  path: {type: random, speed: 4.0}\n", encoding="utf-8")
    three, four = load_scenario(sc), load_scenario(sc, ["seed=4"])
    t = np.arange(0.0, 60.0, 0.5)
    assert np.array_equal(three.build_path().positions(t),
                          make_path({"type": "random", "speed": 4.0}, seed=3).positions(t))
    assert not np.array_equal(three.build_path().positions(t), four.build_path().positions(t))
    # the ROS target node gets the seed with the block
    import yaml
    node = yaml.safe_load(target_parameters(build_world(three))["path"])
    assert node["seed"] == 3 and np.array_equal(make_path(node).positions(t),
                                                three.build_path().positions(t))


@pytest.mark.parametrize("extra, key", [
    ({"area": [30, 100]}, "area"),
    ({"min_speed": 7.0}, "min_speed"),
    ({"min_radius": -1.0}, "min_radius"),
    ({"seed": -1}, "seed"),
    ({"seed": 1.5}, "seed"),
    ({"max_accel": float("inf")}, "max_accel"),
    ({"length": 0}, "length"),
])
def test_errors(extra, key):
    with pytest.raises(SpecError) as err:
        make_path(dict(SPEC, **extra))
    assert err.value.key == key
