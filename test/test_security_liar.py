"""A member lying about its position by 10 m (``faults.liar``, simulated in lockstep):
with ``rejectImplausibleMembers`` (the default) no pair comes closer than collisionRadius;
without it the same run collides, so the scenario is a test that can fail."""

import pytest

from formation_follower.paths import config_dir
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.sim.analysis.metrics import compute_metrics
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world

CASES = [(3, "[-10, 0]"), (4, "[0, 10]")]  # N, the liar's offset (m, world frame)


def run(size: int, offset: str, reject: bool, *sets: str):
    world = build_world(load_scenario(config_dir() / "scenarios" / "default.yaml", [
        f"formation.size={size}", "duration=25",
        f"faults.liar=[{{uav: 2, at: 10, offset: {offset}}}]",
        f"follower.overrides.rejectImplausibleMembers={str(reject).lower()}",
        # the laws as measured for the liar's record: without the feed-forward
        "follower.overrides.feed_forward={enabled: false}", *sets]))
    sim = LockstepSim(world)
    return sim, compute_metrics(sim.run())


@pytest.mark.parametrize(("size", "offset"), CASES)
def test_a_member_lying_by_10_m_causes_no_collision(size, offset):
    sim, m = run(size, offset, reject=True)
    radius = sim.agents[0].core.params.collisionRadius
    assert m["min_separation"] >= radius, m["min_separation"]
    for a in sim.agents:  # everyone else saw the jump; the liar trusts its honest peers
        assert a.core.members.suspects(25.0) == ([] if a.index == 2 else ["uav2"]), a.name


@pytest.mark.parametrize(("size", "offset"), CASES)
def test_followed_and_avoided_where_it_says_it_is_the_liar_collides(size, offset):
    # the live peers' braking (liveBrakeAccel) alone keeps it 2.0-2.3 m off here: without
    # it the believed lie collides
    sim, m = run(size, offset, False, "follower.overrides.liveBrakeAccel=0.0")
    assert m["min_separation"] < sim.agents[0].core.params.collisionRadius
    assert m["rejected"]["member_implausible"] > 0  # seen, counted, not acted on


def test_the_lie_is_part_of_the_scenario():
    sc = load_scenario(config_dir() / "scenarios" / "default.yaml", [
        "faults.liar=[{uav: 2, at: 10, offset: [10, 0], until: 20}]"])
    (lie,) = sc.faults.liar
    assert (lie.uav, lie.at, lie.until, lie.offset) == (2, 10.0, 20.0, (10.0, 0.0))
    assert sc.faults.lie(2, 9.99) is None and sc.faults.lie(2, 10.0) == (10.0, 0.0)
    assert sc.faults.lie(2, 20.0) is None and sc.faults.lie(1, 15.0) is None
    assert sc.to_dict()["faults"]["liar"] == [
        {"uav": 2, "at": 10.0, "until": 20.0, "offset": [10.0, 0.0]}]


def test_an_intruder_entry_is_checked_with_one_line_errors():
    from formation_follower.sim.scenario.checks import ScenarioError

    path = config_dir() / "scenarios" / "default.yaml"
    sc = load_scenario(path, ["faults.intruder=[{topic: /uav1/odometry, at: 2, "
                              "offset: [1, 2], node: /ns/bad}]"])
    (s,) = sc.faults.intruder
    assert (s.topic, s.at, s.until, s.offset, s.node) == (
        "/uav1/odometry", 2.0, sc.duration, (1.0, 2.0), "/ns/bad")
    for value, key in (("[{topic: /uav9/odometry, at: 2}]", "faults.intruder[0].topic"),
                       ("[{topic: /uav1/camera_info, at: 2}]", "faults.intruder[0].topic"),
                       ("[{topic: /uav1/odometry, at: 5, until: 2}]", "faults.intruder[0].until"),
                       ("[{topic: /uav1/odometry}]", "faults.intruder[0]"),
                       ("[{uav: 2, at: 1, offset: [1]}]", "faults.liar[0].offset")):
        field = "liar" if "uav:" in value else "intruder"
        with pytest.raises(ScenarioError) as e:
            load_scenario(path, [f"faults.{field}={value}"])
        assert key in str(e.value) and "\n" not in str(e.value), str(e.value)
