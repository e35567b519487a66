"""Several formations in one airspace (``formations:``): the scenario, the world, a
lockstep run and its metrics per formation, checked against the run's own log."""

import numpy as np
import pytest

from formation_follower.paths import config_dir
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.sim.analysis.metrics import compute_metrics
from formation_follower.sim.analysis.metrics_airspace import (
    across_separation,
    airspace_metrics,
    formation_log,
)
from formation_follower.sim.scenario.checks import ScenarioError
from formation_follower.sim.scenario.load import Scenario, load_scenario
from formation_follower.sim.scenario.world import build_world

SCENARIOS = config_dir() / "scenarios"

#: Two formations of three whose targets fly head-on along x and pass 2 m apart.
TWO = {
    "duration": 8.0,
    "formation": {"size": 3, "side": 6.0, "altitude": 7.0},
    "formations": [
        {"prefix": "a", "target": {"path": {"type": "waypoints", "speed": 1.0,
                                            "points": [[-9.0, 1.0], [30.0, 1.0]]}}},
        {"prefix": "b", "size": 4, "side": 5.0, "altitude": 8.0, "follower": {
            "file": "exact.yaml"}, "target": {"height": 2.0, "path": {
                "type": "waypoints", "speed": 1.0, "points": [[9.0, -1.0], [-30.0, -1.0]]}}},
    ],
}


def test_the_crossing_scenario_builds_24_uavs_that_avoid_each_other():
    w = build_world(load_scenario(SCENARIOS / "crossing_4x6.yaml"))
    assert [g.prefix for g in w.groups] == ["a", "b", "c", "d"]
    assert [u.index for u in w.uavs] == list(range(1, 25))
    assert [u.name for u in w.uavs[5:8]] == ["a/uav6", "b/uav1", "b/uav2"]
    u = w.uavs[6]  # b/uav1: its ring is b's, its peers every other UAV
    assert u.left_ring == ("b/uav6", "b/uav5") and u.right_ring == ("b/uav2", "b/uav3")
    assert sorted(u.peers.values()) == [i for i in range(1, 25) if i != 7]
    assert u.peers["a/uav1"] == 1 and u.peers["d/uav6"] == 24 and u.group == 1
    # each starts on its own target's ring: b's target starts at (0, -28)
    x, y = np.mean([v.start[:2] for v in w.uavs[6:12]], axis=0)
    assert (x, y) == pytest.approx((0.0, -28.0))


def test_each_formation_takes_the_top_level_values_it_does_not_give():
    sc = Scenario.from_dict(TWO)
    a, b = sc.formations
    assert (a.formation.size, a.formation.side, a.target.height) == (3, 6.0, 3.0)
    assert a.follower.file.name == "mixing.yaml" and b.follower.file.name == "exact.yaml"
    assert (b.formation.size, b.formation.altitude, b.target.height) == (4, 8.0, 2.0)
    again = Scenario.from_dict(sc.to_dict())
    assert [e.to_dict() for e in again.formations] == [e.to_dict() for e in sc.formations]
    assert "formations" not in load_scenario(SCENARIOS / "default.yaml").to_dict()


@pytest.mark.parametrize("change, message", [
    ({"prefix": "A"}, "formations[1].prefix = 'A': must be a lower-case name token"),
    ({"prefix": "a"}, "formations[1].prefix = 'a': used by an earlier formation"),
    ({"size": 0}, "formations[1].size = 0: must be >= 1"),
    ({"colour": 1}, "formations[1].colour = 1: unknown key"),
    ({"altitude": 1.0}, "formations[1].altitude = 1.0: must be above target.height = 2.0"),
])
def test_a_wrong_formation_is_refused_in_one_line(change, message):
    raw = {**TWO, "formations": [TWO["formations"][0], {**TWO["formations"][1], **change}]}
    with pytest.raises(ScenarioError) as err:
        Scenario.from_dict(raw)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_a_kill_numbers_the_uavs_over_the_formations():
    with pytest.raises(ScenarioError, match=r"faults.kill\[0\].uav = 8: must be in 1..7"):
        Scenario.from_dict({**TWO, "faults": {"kill": [{"uav": 8, "at": 1.0}]}})


def test_two_formations_film_their_own_targets_and_are_measured_apart():
    w = build_world(Scenario.from_dict(TWO))
    log = LockstepSim(w).run()
    assert list(log.groups) == [0, 0, 0, 1, 1, 1, 1] and log.targets.shape == (2, 200, 3)
    # each formation's target as the world moves it (the log samples the 50 Hz stream)
    for k in (0, 1):
        want = np.array([w.target_at(round(t * 50) / 50, k) for t in log.t])
        np.testing.assert_allclose(log.targets[k][1:], want[1:], atol=1e-9)
    b = formation_log(log, 1)
    assert b.size == 4 and b.side == 5.0 and b.positions.shape == (200, 4, 3)
    assert b.detected[50:].any(axis=1).all()  # b's cameras see b's target
    # the closest pair of different formations, by brute force over the ticks
    d = np.linalg.norm(log.positions[:, :3, None] - log.positions[:, None, 3:], axis=3)
    assert across_separation(log) == pytest.approx(float(d.min()))
    m = airspace_metrics(log, ["a", "b"], w.constraints)
    assert set(m["formations"]) == {"a", "b"}
    assert m["formations"]["b"] == compute_metrics(b, constraints=w.constraints)
    assert m["target_visible_all"] == min(f["target_visible_all"]
                                          for f in m["formations"].values())
    assert m["min_separation"] == compute_metrics(log)["min_separation"] <= (
        m["min_separation_across"])


#: Two rings of three whose targets meet head-on at 4 m/s, 1 m apart (the shipped mixing
#: file: the feed-forward on, each ring leading by its own target's motion).
HEAD_ON = {
    "duration": 24.0,
    "formation": {"size": 3, "side": 6.0, "altitude": 7.0},
    "tracker": {"constraints": "fast"},
    "formations": [
        {"prefix": "a", "target": {"path": {"type": "waypoints", "speed": 4.0,
                                            "points": [[-40.0, 0.0], [40.0, 0.0]]}}},
        {"prefix": "b", "target": {"path": {"type": "waypoints", "speed": 4.0,
                                            "points": [[40.0, 1.0], [-40.0, 1.0]]}}},
    ],
}


def test_fast_formations_meeting_head_on_keep_apart():
    """Each follower's avoidance takes the other formation's UAVs as not moving with its
    own target's frame (FF3 on the whole motion): measured 2.55 m at the closest. Told
    that every peer is a mate (``core.mates`` None, the frame shared by all), the same
    run comes to 0.99 m: the crossing is a real test of the rule."""
    closest = {}
    for mates_known in (True, False):
        sim = LockstepSim(build_world(Scenario.from_dict(HEAD_ON)))
        if not mates_known:
            for a in sim.agents:
                a.core.mates = None
        closest[mates_known] = across_separation(sim.run())
    assert closest[True] >= 2.0, closest
    assert closest[False] < 2.0, closest
