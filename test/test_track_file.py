"""Recorded tracks (target.path: {type: file}): a good CSV against hand values, every
kind of bad file refused with its exact one-line message, the path relative to the
scenario."""

import math

import numpy as np
import pytest

from formation_follower.sim.scenario.checks import ScenarioError
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.world.target import make_path, target_position, target_velocity
from formation_follower.sim.world.terrain import FlatTerrain, SpecError
from formation_follower.sim.world.track_file import TrackError, TrackPath, read_track

GOOD = "# a walk\nT, x, y\n10, 0, 0\n\n11, 2, 0\n13, 2, 4\n"


def write(tmp_path, text, name="track.csv"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_good_track_instant_is_the_samples_joined(tmp_path):
    path = make_path({"type": "file", "file": str(write(tmp_path, GOOD)), "max_accel": math.inf})
    assert isinstance(path, TrackPath)
    # the first sample is t = 0; 2 m/s along +x for 1 s, then 2 m/s along +y for 2 s
    assert path.position(0.0) == (0.0, 0.0) and path.position(-1.0) == (0.0, 0.0)
    assert path.position(0.5) == pytest.approx((1.0, 0.0))
    assert path.position(2.0) == pytest.approx((2.0, 2.0))
    assert path.velocity(0.5) == pytest.approx((2.0, 0.0))
    assert path.velocity(2.0) == pytest.approx((0.0, 2.0))
    assert path.position(10.0) == (2.0, 4.0) and path.velocity(10.0) == (0.0, 0.0)
    assert path.lift(1.0) == (0.0, 0.0)


def test_track_with_z_lifts_the_target(tmp_path):
    text = "t,x,y,z\n0,0,0,100\n2,4,0,101\n4,4,4,101\n"
    path = make_path({"type": "file", "file": str(write(tmp_path, text)), "max_accel": math.inf})
    ground = FlatTerrain(z0=5.0)
    # z is the rise since the first sample, on top of the height above the ground
    assert target_position(path, ground, 1.5, 1.0) == pytest.approx((2.0, 0.0, 5.0 + 1.5 + 0.5))
    assert target_velocity(path, ground, 1.0) == pytest.approx((2.0, 0.0, 0.5))
    assert target_velocity(path, ground, 3.0) == pytest.approx((0.0, 2.0, 0.0))


def test_good_track_acceleration_limited(tmp_path):
    path = make_path({"type": "file", "file": str(write(tmp_path, GOOD)), "max_accel": 2.0})
    assert path.position(0.0) == (0.0, 0.0) and path.velocity(0.0) == (0.0, 0.0)
    assert path.position(60.0) == pytest.approx((2.0, 4.0))
    speeds = np.linalg.norm(path.velocities(np.arange(0.0, 10.0, 0.01)), axis=1)
    assert speeds.max() <= 2.0 + 1e-12  # the recorded 2 m/s is the top speed


@pytest.mark.parametrize("text, line, reason", [
    ("t,x,y\n0,0,0\n1,abc,0\n", 3, "x is not a number ('abc')"),
    ("t,x,y\n0,0,0\n1,nan,0\n", 3, "x is not finite ('nan')"),
    ("0,0,0\n1,1,0\n", 1, "no header, expected t,x,y or t,x,y,z"),
    ("time,east,north\n0,0,0\n1,1,0\n", 1, "header 'time,east,north', expected t,x,y or t,x,y,z"),
    ("t,x,y\n0,0,0\n2,1,0\n1,2,0\n", 4, "times go backwards (t = 1 after 2)"),
    ("t,x,y\n0,0,0\n0,1,0\n", 3, "t = 0 repeats the previous time"),
    ("t,x,y\n0,0,0\n1,1\n", 3, "2 values, the header has 3"),
    ("t,x,y\n0,0,0\n1,9,0\n", 3, "a jump at 9 m/s from the previous sample, faster than any "
                                 "vehicle here (8 m/s, the fast constraint set)"),
])
def test_bad_lines(tmp_path, text, line, reason):
    p = write(tmp_path, text)
    with pytest.raises(TrackError) as err:
        read_track(p)
    assert str(err.value) == f"{p} line {line}: {reason}"


@pytest.mark.parametrize("text, reason", [
    ("t,x,y\n0,0,0\n", "one sample only, a track needs two or more"),
    ("t,x,y\n", "no samples, a track needs two or more"),
    ("\n# nothing\n", "empty (a header t,x,y[,z] and two samples or more)"),
])
def test_bad_files(tmp_path, text, reason):
    p = write(tmp_path, text)
    with pytest.raises(TrackError) as err:
        read_track(p)
    assert str(err.value) == f"{p}: {reason}"


def test_missing_file(tmp_path):
    p = tmp_path / "nowhere.csv"
    with pytest.raises(SpecError) as err:
        make_path({"type": "file", "file": str(p)})
    assert str(err.value) == f"file = {str(p)!r}: {p}: file not found"


def scenario_with(tmp_path, name):
    (tmp_path / "sc").mkdir(exist_ok=True)
    sc = tmp_path / "sc" / "walk.yaml"
    sc.write_text(f"target:\n  path: {{type: file, file: {name}}}\n", encoding="utf-8")
    return sc


def test_file_relative_to_the_scenario(tmp_path, monkeypatch):
    write(tmp_path, GOOD, "walk.csv")
    monkeypatch.chdir("/")  # not the folder the file is named from
    sc = load_scenario(scenario_with(tmp_path, "../walk.csv"))
    assert sc.target.path["file"] == str((tmp_path / "walk.csv").resolve())
    assert sc.build_path().position(60.0) == pytest.approx((2.0, 4.0))


def test_bad_file_refused_when_the_scenario_loads(tmp_path):
    p = write(tmp_path, "t,x,y\n0,0,0\n1,abc,0\n", "walk.csv")
    sc = scenario_with(tmp_path, "../walk.csv")
    with pytest.raises(ScenarioError) as err:
        load_scenario(sc)
    assert str(err.value) == (f"scenario {sc}: target.path.file = '../walk.csv': "
                              f"{p.resolve()} line 3: x is not a number ('abc')")
