"""Scenario loading, defaults, --set and validation (docs/running.md)."""

import json
import math
import sys
from pathlib import Path

import pytest
import yaml

from formation_follower import paths
from formation_follower.sim.scenario.checks import ScenarioError
from formation_follower.sim.scenario.load import Scenario, load_scenario
from formation_follower.sim.scenario.overrides import apply_sets
from formation_follower.sim.scenario.world import initial_formation
from formation_follower.sim.scenario.yaml_io import parse_yaml
from formation_follower.sim.world.speed_profile import ProfiledPath
from formation_follower.sim.world.terrain import FlatTerrain, HillTerrain

REPO = Path(__file__).resolve().parents[1]
DEFAULT = REPO / "config" / "scenarios" / "default.yaml"


@pytest.fixture
def pkg_config(tmp_path, monkeypatch):
    """An installed-looking package config folder (AMENT_PREFIX_PATH) holding mixing.yaml."""
    cfg = tmp_path / "prefix" / "share" / "formation_follower" / "config"
    cfg.mkdir(parents=True)
    (cfg / "mixing.yaml").write_text("/**:\n  ros__parameters: {}\n")
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path / "prefix"))
    return cfg


@pytest.fixture
def scen_dir(tmp_path, pkg_config):
    """A folder for scenario files (the package config folder is set up)."""
    d = tmp_path / "scen"
    d.mkdir()
    return d


def write(d: Path, data, name="x.yaml") -> Path:
    p = d / name
    p.write_text(yaml.safe_dump(data, sort_keys=False) if not isinstance(data, str) else data)
    return p


# --------------------------------------------------------------------------- paths


def test_config_dir_search_order(tmp_path, monkeypatch):
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    # without an ament prefix, the source checkout's config/ (no share/ in the venv)
    assert paths.config_dir() in {
        Path(sys.prefix) / "share" / "formation_follower" / "config",
        REPO / "config",
    }
    assert paths.package_root() == REPO / "formation_follower"
    # an ament prefix without the package is skipped, one with it wins
    empty = tmp_path / "empty"
    empty.mkdir()
    full = tmp_path / "full"
    (full / "share" / "formation_follower" / "config").mkdir(parents=True)
    monkeypatch.setenv("AMENT_PREFIX_PATH", f"{empty}:{full}")
    assert paths.config_dir() == full / "share" / "formation_follower" / "config"


def test_resolve_config(tmp_path, pkg_config):
    base = tmp_path / "base"
    base.mkdir()
    assert paths.resolve_config("mixing.yaml", base) == pkg_config / "mixing.yaml"
    (base / "mixing.yaml").write_text("{}")
    assert paths.resolve_config("mixing.yaml", base) == base / "mixing.yaml"  # scenario first
    assert paths.resolve_config("config/mixing.yaml") == pkg_config / "mixing.yaml"
    assert paths.resolve_config(str(base / "mixing.yaml")) == base / "mixing.yaml"
    with pytest.raises(FileNotFoundError) as err:
        paths.resolve_config("nope.yaml", base)
    assert "nope.yaml" in str(err.value) and "\n" not in str(err.value)


# --------------------------------------------------------------------------- default file


def test_default_file_is_the_design_example(pkg_config):
    s = load_scenario(DEFAULT)
    assert s.duration == 60.0 and s.seed == 0
    assert (s.formation.size, s.formation.side, s.formation.altitude) == (3, 6.0, 7.0)
    assert s.target.height == 3.0
    assert s.target.path["type"] == "waypoints"
    assert s.target.path["points"] == [[0.0, 0.0], [32.0, 0.0], [0.0, 0.0]]
    assert s.target.path["speed"] == 0.8 and s.target.path["pauses"] == [[40.0, 10.0]]
    assert s.terrain.type == "flat" and isinstance(s.build_terrain(), FlatTerrain)
    assert s.follower.file == pkg_config / "mixing.yaml"
    assert s.follower.overrides == {}
    assert (s.camera.noise_px, s.camera.rate, s.camera.render) == (0.0, 30.0, False)
    assert s.tracker.constraints == "medium"
    assert (s.faults.drop_rate, s.faults.latency, s.faults.outlier_rate) == (0.0, 0.0, 0.0)
    assert s.faults.kill == []
    assert s.source == DEFAULT
    assert s.target.path["max_accel"] == 2.0
    path = s.build_path()
    assert isinstance(path, ProfiledPath) and path.max_accel == 2.0
    # 0.8 m/s at 2 m/s^2: each start and each stop costs v / 2a = 0.2 s against the
    # instant timing; at (32, 0) at 40.4 s, away at 50.4 s, back at 0.8 m/s from 50.6 s
    assert path.position(55.0) == pytest.approx((32.0 - 0.8 * (55.0 - 50.6), 0.0))


def test_default_file_with_the_real_package_config(monkeypatch):
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    assert (REPO / "config" / "mixing.yaml").is_file()
    s = load_scenario(DEFAULT)
    assert s.follower.file.name == "mixing.yaml"


def test_empty_file_gives_the_defaults(scen_dir):
    a = load_scenario(write(scen_dir, ""))
    b = load_scenario(DEFAULT)
    assert a.to_dict()["formation"] == b.to_dict()["formation"]
    assert a.target.path == {"type": "waypoints", "points": [[0.0, 0.0], [32.0, 0.0], [0.0, 0.0]],
                             "speed": 0.8, "pauses": [[40.0, 10.0]]}
    assert a.follower.file == b.follower.file
    assert a.duration == 60.0 and a.tracker.constraints == "medium"


def test_follower_file_next_to_the_scenario_wins(scen_dir):
    (scen_dir / "mine.yaml").write_text("{}")
    s = load_scenario(write(scen_dir, {"follower": {"file": "mine.yaml",
                                                    "overrides": {"alpha": 1.5}}}))
    assert s.follower.file == scen_dir / "mine.yaml"
    assert s.follower.overrides == {"alpha": 1.5}


def test_to_dict_round_trip_and_json(scen_dir):
    s = load_scenario(DEFAULT, ["faults.kill=[{uav: 2, at: 30.0}]", "terrain.type=hill"])
    d = s.to_dict()
    json.dumps(d, allow_nan=False)
    assert d["faults"]["kill"] == [{"uav": 2, "at": 30.0}]
    assert d["follower"]["file"] == str(s.follower.file)
    again = Scenario.from_dict(d)
    assert again.to_dict() == d
    assert isinstance(again.build_terrain(), HillTerrain)


def test_kill_list_forms(scen_dir):
    s = load_scenario(write(scen_dir, {"faults": {"kill": [{"uav": 3, "at": 12.5}, [1, 0]]}}))
    assert s.faults.kill == [(3, 12.5), (1, 0.0)]


# --------------------------------------------------------------------------- --set


def test_apply_sets():
    raw = {"formation": {"size": 3}, "follower": {"file": "mixing.yaml"}}
    out = apply_sets(raw, ["formation.size=6", "follower.overrides.alpha=1.25",
                           "camera.render=true", "faults.latency=1e-3", "duration=30"])
    assert out["formation"]["size"] == 6
    assert out["follower"] == {"file": "mixing.yaml", "overrides": {"alpha": 1.25}}
    assert out["camera"] == {"render": True}
    assert out["faults"]["latency"] == 0.001
    assert out["duration"] == 30
    assert raw == {"formation": {"size": 3}, "follower": {"file": "mixing.yaml"}}  # untouched


def test_default_file_switches_type_with_one_set(pkg_config):
    s = load_scenario(DEFAULT, ["target.path.type=circle"])
    assert s.build_path().position(0.0) == pytest.approx((0.0, 0.0))  # circle around (-10, 0)
    f = load_scenario(DEFAULT, ["target.path.type=figure8", "terrain.type=plane"])
    assert f.build_path().position(0.0) == pytest.approx((0.0, 0.0))
    assert f.build_terrain().height(10.0, 0.0) == pytest.approx(1.0)  # slope 0.1


def test_load_with_sets(pkg_config):
    s = load_scenario(DEFAULT, ["formation.size=6", "follower.overrides.alpha=1.25",
                                "target.path={type: circle, radius: 10, speed: 1}"])
    assert s.formation.size == 6
    assert s.follower.overrides == {"alpha": 1.25}
    assert s.build_path().position(0.0) == pytest.approx((10.0, 0.0))


@pytest.mark.parametrize(
    "item, needle",
    [
        ("formation.size", "expected dotted.key=value"),
        ("=3", "expected dotted.key=value"),
        ("formation..size=3", "expected dotted.key=value"),
        ("formatoin.size=6", "formatoin.size = 6: unknown top-level key 'formatoin'"),
        ("duration.x=1", "duration = 60.0: is not a mapping"),
        ("formation.size=[1", "formation.size = '[1': value is not valid YAML"),
    ],
)
def test_apply_sets_errors(item, needle):
    with pytest.raises(ScenarioError) as err:
        apply_sets({"duration": 60.0}, [item], source="x.yaml")
    msg = str(err.value)
    assert "\n" not in msg
    assert msg.startswith("scenario x.yaml: ")
    assert needle in msg


# --------------------------------------------------------------------------- validation


BAD = [
    ({"duration": -1.0}, "duration = -1.0: must be > 0"),
    ({"duration": 0}, "duration = 0: must be > 0"),
    ({"seed": -3}, "seed = -3: must be >= 0"),
    ({"seed": 1.5}, "seed = 1.5: must be an integer"),
    ({"speed": 1}, "speed = 1: unknown top-level key"),
    ({"formation": {"size": 0}}, "formation.size = 0: must be >= 1"),
    ({"formation": {"size": "three"}}, "formation.size = 'three': must be an integer"),
    ({"formation": {"side": -6.0}}, "formation.side = -6.0: must be > 0"),
    ({"formation": {"altitude": -7.0}}, "formation.altitude = -7.0: must be > 0"),
    ({"formation": {"sides": 6}}, "formation.sides = 6: unknown key"),
    ({"formation": {"altitude": 3.0}}, "formation.altitude = 3.0: must be above target.height"),
    ({"formation": {"altitude": 2.0}}, "formation.altitude = 2.0: must be above target.height"),
    ({"formation": 3}, "formation = 3: must be a mapping"),
    ({"target": {"height": -1}}, "target.height = -1: must be >= 0"),
    ({"target": {"path": {"type": "spiral"}}}, "target.path.type = 'spiral': unknown path type"),
    ({"target": {"path": {"type": "waypoints", "points": [[0, 0]], "speed": -0.8}}},
     "target.path.speed = -0.8: must be >= 0"),
    ({"target": {"path": {"type": "circle", "circle": {"radius": 0, "speed": 1}}}},
     "target.path.circle.radius = 0: must be > 0"),
    ({"target": {"path": {"type": "figure8", "size": 5, "speed": -1}}},
     "target.path.speed = -1: must be >= 0"),
    ({"target": {"path": "circle"}}, "target.path = 'circle': must be a mapping"),
    ({"terrain": {"type": "mountain"}}, "terrain.type = 'mountain': unknown terrain type"),
    ({"terrain": {"type": "hill", "hill": {"height": 2, "sigma": -1}}},
     "terrain.hill.sigma = -1: must be > 0"),
    ({"terrain": {"type": "plane"}}, "terrain.slope = None: required for terrain type plane"),
    ({"follower": {"file": "missing.yaml"}}, "follower.file = 'missing.yaml': file not found"),
    ({"follower": {"overrides": [1, 2]}}, "follower.overrides = [1, 2]: must be a mapping"),
    ({"camera": {"rate": -30}}, "camera.rate = -30: must be > 0"),
    ({"camera": {"noise_px": -0.5}}, "camera.noise_px = -0.5: must be >= 0"),
    ({"camera": {"render": "yes please"}}, "camera.render = 'yes please': must be true or false"),
    ({"tracker": {"constraints": "turbo"}},
     "tracker.constraints = 'turbo': must be one of slow|medium|fast"),
    ({"faults": {"drop_rate": 1.5}}, "faults.drop_rate = 1.5: must be in [0, 1]"),
    ({"faults": {"drop_rate": -0.1}}, "faults.drop_rate = -0.1: must be >= 0"),
    ({"faults": {"outlier_rate": 2}}, "faults.outlier_rate = 2: must be in [0, 1]"),
    ({"faults": {"latency": -0.2}}, "faults.latency = -0.2: must be >= 0"),
    ({"faults": {"kill": [{"uav": 4, "at": 30.0}]}}, "faults.kill[0].uav = 4: must be in 1..3"),
    ({"faults": {"kill": [{"uav": 0, "at": 30.0}]}}, "faults.kill[0].uav = 0: must be in 1..3"),
    ({"faults": {"kill": [{"uav": 2, "at": 61.0}]}},
     "faults.kill[0].at = 61.0: must be in [0, 60]"),
    ({"faults": {"kill": [{"uav": 2, "at": -1.0}]}}, "faults.kill[0].at = -1.0: must be >= 0"),
    ({"faults": {"kill": [{"uav": 2}]}}, "faults.kill[0] = {'uav': 2}: must be {uav: i, at: t}"),
    ({"faults": {"kill": {"uav": 2, "at": 1}}},
     "faults.kill = {'uav': 2, 'at': 1}: must be a list"),
]


@pytest.mark.parametrize("data, expected", BAD)
def test_validation_errors(scen_dir, data, expected):
    p = write(scen_dir, data)
    with pytest.raises(ScenarioError) as err:
        load_scenario(p)
    msg = str(err.value)
    assert "\n" not in msg
    assert msg.startswith(f"scenario {p}: ")
    assert expected in msg


def test_validation_error_names_the_file_as_given(scen_dir, monkeypatch):
    monkeypatch.chdir(scen_dir.parent)
    write(scen_dir, {"formation": {"size": 0}})
    with pytest.raises(ScenarioError) as err:
        load_scenario("scen/x.yaml")
    assert str(err.value) == "scenario scen/x.yaml: formation.size = 0: must be >= 1"
    assert err.value.key == "formation.size" and err.value.value == 0


def test_kill_time_bound_follows_duration_set(scen_dir):
    p = write(scen_dir, {"faults": {"kill": [{"uav": 2, "at": 61.0}]}})
    with pytest.raises(ScenarioError):
        load_scenario(p)
    assert load_scenario(p, ["duration=90"]).faults.kill == [(2, 61.0)]


def test_file_and_yaml_errors(scen_dir):
    with pytest.raises(ScenarioError) as err:
        load_scenario(scen_dir / "nope.yaml")
    assert "file not found" in str(err.value)
    with pytest.raises(ScenarioError) as err:
        load_scenario(write(scen_dir, "formation: {size: 3\n"))
    assert "invalid YAML" in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(ScenarioError) as err:
        load_scenario(write(scen_dir, "- 1\n- 2\n"))
    assert "must be a mapping" in str(err.value)


def test_parse_yaml_reads_exponent_floats():
    assert parse_yaml("a: 1e-3\nb: 2\nc: 1.5\nd: .inf") == {"a": 0.001, "b": 2, "c": 1.5,
                                                           "d": math.inf}


# --------------------------------------------------------------------------- start


def test_initial_triangle_by_hand():
    # N = 3, a = 6: R = 6 / (2 sin 60 deg) = 2 sqrt(3); uav1 at angle pi, uav2 at 5 pi / 3,
    # uav3 at 7 pi / 3 = pi / 3, around the start (1, 2)
    poses = initial_formation(3, 6.0, (1.0, 2.0))
    r3 = math.sqrt(3.0)
    expected = [
        (1.0 - 2.0 * r3, 2.0, 0.0),
        (1.0 + r3, -1.0, 2.0 * math.pi / 3.0),
        (1.0 + r3, 5.0, -2.0 * math.pi / 3.0),
    ]
    for got, exp in zip(poses, expected, strict=True):
        assert got == pytest.approx(exp, abs=1e-12)
    # sides are a, everyone faces the centre
    for i in range(3):
        (x0, y0, _), (x1, y1, _) = poses[i], poses[(i + 1) % 3]
        assert math.hypot(x1 - x0, y1 - y0) == pytest.approx(6.0)
        x, y, yaw = poses[i]
        bearing = math.atan2(2.0 - y, 1.0 - x)
        assert math.remainder(bearing - yaw, 2.0 * math.pi) == pytest.approx(0.0, abs=1e-12)


def test_initial_ring_order_left_neighbour_is_previous():
    poses = initial_formation(5, 7.0, (0.0, 0.0))
    for i in range(5):
        x, y, yaw = poses[i]
        xl, yl, _ = poses[i - 1]  # uav i's left neighbour is uav i-1
        # left of the heading: positive cross product heading x (neighbour - self)
        cross = math.cos(yaw) * (yl - y) - math.sin(yaw) * (xl - x)
        assert cross > 0.0
        xn, yn, _ = poses[(i + 1) % 5]
        assert math.hypot(xn - x, yn - y) == pytest.approx(7.0)


def test_initial_one_and_two_uavs():
    (p,) = initial_formation(1, 6.0, (3.0, 0.0))
    assert p == pytest.approx((-3.0, 0.0, 0.0), abs=1e-12)
    a, b = initial_formation(2, 6.0, (0.0, 0.0))
    assert a == pytest.approx((-3.0, 0.0, 0.0), abs=1e-12)
    assert b[:2] == pytest.approx((3.0, 0.0), abs=1e-12)
    assert abs(b[2]) == pytest.approx(math.pi)
