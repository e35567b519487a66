"""The ROS-free parts of issue "only members fly the formation": who is trusted to publish
(core/security/graph.py) and which member reports are implausible (members.py), with the
input and peer buffers and collision avoidance that act on them. Expected values are
worked out by hand in the comments."""

from collections import Counter

import pytest
from hypothesis import given
from hypothesis import strategies as st

from formation_follower.core.avoidance.avoid import AvoidanceSettings, predicted_peers
from formation_follower.core.avoidance.peers import PeerBuffer
from formation_follower.core.inputs import InputBuffer
from formation_follower.core.params.follower_params import make_params
from formation_follower.core.security.graph import (
    DUPLICATE,
    LEVEL_ERROR,
    LEVEL_OK,
    UNIDENTIFIED,
    UNIDENTIFIED_GRACE,
    UNKNOWN_NODE,
    UNTRUSTED,
    Endpoint,
    GraphWatchState,
    TrustList,
    format_gid,
    member_nodes,
    strangers,
)
from formation_follower.core.security.members import IMPLAUSIBLE, MemberCheck, MemberSettings

P = make_params({})


def ep(node, ns="/", topic="/uav1/target_detection", gid="01"):
    return Endpoint(topic, node, ns, gid, "reliable, volatile")


def test_the_members_are_the_nodes_the_launch_starts():
    assert member_nodes(2, detector=False) == (
        "/uav1/mpc_tracker", "/uav1/camera_simulator", "/uav1/follower",
        "/uav2/mpc_tracker", "/uav2/camera_simulator", "/uav2/follower", "/target",
        "/recorder")
    assert "/uav3/detector" in member_nodes(3)


def test_a_gid_is_hex_in_groups_of_four_bytes():
    assert format_gid([1, 15, 120, 253, 169, 68, 66, 61, 0, 0, 0, 0, 0, 0, 36, 3]) == \
        "010f78fd.a944423d.00000000.00002403"


def test_the_trust_list_takes_names_namespaces_and_patterns():
    t = TrustList(["/uav1/follower", "/uav2/", "/uav[0-9]*/camera_simulator", "", "/target"])
    assert t.trusts("/uav1", "follower") and not t.trusts("/uav1", "mpc_tracker")
    assert t.trusts("/uav2", "anything") and not t.trusts("/uav2/sub", "x")
    assert t.trusts("/uav17", "camera_simulator") and not t.trusts("/uavX", "camera_simulator")
    assert t.trusts("/", "target") and not t.trusts("/", "intruder")
    assert len(t) == 4
    with pytest.raises(ValueError, match="'uav1/follower'.*starting with '/'"):
        TrustList(["uav1/follower"])


def test_strangers_are_the_untrusted_and_every_holder_of_a_name_seen_twice():
    t = TrustList(member_nodes(2))
    eps = [ep("camera_simulator", "/uav1", gid="a"), ep("intruder", gid="b"),
           ep("follower", "/uav2", gid="c"), ep("follower", "/uav2/", gid="d")]
    found = strangers(eps, t)
    assert [(s.endpoint.gid, s.reason) for s in found] == [
        ("b", UNTRUSTED), ("c", DUPLICATE), ("d", DUPLICATE)]
    line = found[0].describe()
    for part in ("/uav1/target_detection", "node /intruder", "namespace /", "GID b"):
        assert part in line
    assert strangers(eps[:1], t) == ()


@given(st.lists(st.tuples(st.sampled_from(["/", "/uav1", "/uav2", "/uav9"]),
                          st.sampled_from(["follower", "camera_simulator", "x", "target"])),
                max_size=6))
def test_clean_agrees_with_strangers(pairs):
    t = TrustList(member_nodes(2))
    eps = [ep(n, ns, gid=str(k)) for k, (ns, n) in enumerate(pairs)]
    assert t.clean(pairs) == (strangers(eps, t) == ())


def test_the_watch_state_says_what_appeared_and_left_and_the_diagnostic_names_it():
    state = GraphWatchState()
    t = TrustList(member_nodes(1))
    eps = [ep("camera_simulator", "/uav1", gid="g1"), ep("intruder", gid="g2")]
    appeared, left = state.update("/uav1/target_detection", eps, t, 0.0)
    assert [s.endpoint.gid for s in appeared] == ["g2"] and left == []
    assert state.update("/uav1/target_detection", eps, t, 0.5) == ([], [])
    level, message, values = state.status(13)
    assert level == LEVEL_ERROR and state.distrusted == {"/uav1/target_detection"}
    assert "1 stranger: /uav1/target_detection <- node /intruder (namespace /, GID g2" in message
    kv = dict(values)
    assert (kv["stranger0.topic"], kv["stranger0.node"], kv["stranger0.namespace"],
            kv["stranger0.gid"], kv["stranger0.reason"], kv["event"]) == (
        "/uav1/target_detection", "/intruder", "/", "g2", UNTRUSTED, "intruder")
    appeared, left = state.update("/uav1/target_detection", eps[:1], t, 1.0)
    assert appeared == [] and [s.endpoint.gid for s in left] == ["g2"]
    assert state.status(13)[:2] == (LEVEL_OK, "no strangers on 13 topics")
    state.update("/a", eps, t, 1.0)
    assert [s.endpoint.gid for s in state.forget(["/b"])] == ["g2"] and not state.distrusted


def test_a_publisher_without_a_node_is_a_stranger_only_after_the_grace():
    state, t = GraphWatchState(), TrustList(member_nodes(1))
    unknown = [ep(UNKNOWN_NODE, "_NODE_NAMESPACE_UNKNOWN_", gid="g3")]
    assert state.update("/x", unknown, t, 10.0) == ([], [])  # discovery under way
    assert state.update("/x", unknown, t, 10.0 + UNIDENTIFIED_GRACE - 0.01) == ([], [])
    appeared, _ = state.update("/x", unknown, t, 10.0 + UNIDENTIFIED_GRACE)
    assert [(s.endpoint.gid, s.reason) for s in appeared] == [("g3", UNIDENTIFIED)]
    # once its node is known (a member), it is no stranger and its clock is forgotten
    named = [ep("camera_simulator", "/uav1", gid="g3")]
    assert [s.endpoint.gid for s in state.update("/x", named, t, 20.0)[1]] == ["g3"]
    assert state.unknown["/x"] == {}


def check(quarantine=0.0, reject=True):
    keys = MemberSettings(reject, 10.0, 1.0, quarantine)
    return MemberCheck(keys, Counter())


def test_a_member_that_jumps_farther_than_it_can_fly_is_suspect_for_the_run():
    assert P.subset(MemberSettings) == MemberSettings(True, 10.0, 1.0, 0.0)
    m = check()
    m.report("uav2", "odometry", 1.00, (0.0, 0.0, 7.0))
    m.report("uav2", "odometry", 1.01, (0.05, 0.0, 7.0))  # 5 m/s: fine
    m.report("uav2", "odometry", 1.11, (1.95, 0.0, 7.0))  # 1.9 m <= 10 x 0.1 + 1 = 2 m
    assert not m.suspect("uav2", 1.2) and m.news == []
    m.report("uav2", "odometry", 1.12, (11.95, 0.0, 7.0))  # 10 m > 10 x 0.01 + 1 = 1.1 m
    assert m.suspect("uav2", 1.2) and m.suspect("uav2", 1e6) and m.suspects(2.0) == ["uav2"]
    assert m.news == ["uav2 is implausible: its odometry jumped 10.00 m in 0.010 s "
                      "(at most 1.10 m at memberMaxSpeed 10 m/s)"]
    assert m.rejected[IMPLAUSIBLE] == 1
    level, message, values = m.status(2.0)
    assert level == LEVEL_ERROR and message.startswith("uav2 implausible: its odometry")
    assert dict(values)["suspect0.name"] == "uav2"
    m.reset()
    assert not m.suspect("uav2", 2.0) and m.status(2.0)[0] == LEVEL_OK


def test_quarantine_ends_after_the_last_evidence_and_off_means_counted_only():
    m = check(quarantine=5.0)
    m.report("uav3", "peer_state", 0.0, (0.0, 0.0))
    m.report("uav3", "peer_state", 0.1, (0.0, 5.0))  # 5 m > 2 m
    assert m.suspect("uav3", 5.1) and not m.suspect("uav3", 5.2)
    off = check(reject=False)
    off.report("uav3", "peer_state", 0.0, (0.0, 0.0))
    off.report("uav3", "peer_state", 0.1, (0.0, 5.0))
    assert not off.suspect("uav3", 0.2) and off.rejected[IMPLAUSIBLE] == 1 and off.news == []


def test_an_observation_that_disagrees_with_the_report_is_evidence():
    m = check()
    m.report("uav2", "odometry", 3.0, (10.0, 0.0, 7.0))
    m.observe("uav2", 3.0, (10.4, 0.0, 7.0), tolerance=0.5)
    assert not m.suspect("uav2", 3.0)
    m.observe("uav2", 3.1, (12.6, 0.0), tolerance=0.5)  # 2.6 m > 0.5 + 10 x 0.1 = 1.5 m
    assert m.suspect("uav2", 3.1) and "2.60 m from where it was observed" in m.reasons["uav2"]


def test_the_input_buffer_never_follows_a_suspect_ring_member():
    m = check()
    buf = InputBuffer(0.8, left_ring=("uav2", "uav3"), right_ring=("uav4", "uav3"), members=m)
    for name, x in (("uav2", 0.0), ("uav3", 5.0), ("uav4", -5.0)):
        assert buf.add_neighbour_odometry(name, 1.0, 1.0, (x, 1.0, 7.0)) is None
    assert buf.neighbours(1.0) == ("uav2", "uav4")
    buf.add_neighbour_odometry("uav2", 1.01, 1.01, (10.0, 1.0, 7.0))  # a 10 m jump
    assert buf.neighbours(1.02) == ("uav3", "uav4")


def test_a_suspect_peer_is_avoided_where_it_says_it_is_with_the_largest_margin():
    m = check()
    buf = PeerBuffer({"uav2": 2, "uav3": 3}, 0.8, members=m)
    buf.add("uav2", 1.0, 1.0, (0.0, 0.0), (1.0, 0.0))
    buf.add("uav3", 1.0, 1.0, (5.0, 0.0), (0.0, 0.0))
    assert [s.suspect for s in buf.states(1.0)] == [False, False]
    buf.add("uav2", 1.1, 1.1, (10.0, 0.0), (1.0, 0.0))  # 10 m in 0.1 s
    s2, s3 = buf.states(1.2)
    assert s2.suspect and not s3.suspect
    keys = P.subset(AvoidanceSettings)
    (u2, q2, r2, share2), (u3, q3, r3, share3) = predicted_peers((s2, s3), 1.2, keys)
    # half = 2 / 2 + 0.25 = 1.25 m; the suspect: 2 x 1.25 + peerMarginMax 0.5 = 3 m, held
    # at its reported (10, 0), not moved on by its claimed velocity; uav3: 0.2 s old, its
    # margin 0.5 x 2 x 0.2^2 = 0.04 m
    assert (u2, q2, r2, share2) == (2, (10.0, 0.0), pytest.approx(3.0), 1.0)
    assert (u3, q3, share3) == (3, (5.0, 0.0), 0.5) and r3 == pytest.approx(1.29)


def test_with_its_camera_distrusted_a_follower_faces_the_rings_centre():
    from formation_follower.core.follower import FollowerCore
    from formation_follower.core.follower_io import FollowerInputs, NeighbourInput

    core = FollowerCore(make_params({"yawRule": "target", "formationSize": 4}))
    # the ring's centre straight ahead along +x: the left neighbour ahead on the left, the
    # right one ahead on the right (chord L - R = (0, 10.4), turned by -90 deg: +x, psi 0)
    left, right = NeighbourInput((3.0, 5.2, 0.0)), NeighbourInput((3.0, -5.2, 0.0))

    def heading(distrusted: bool) -> float:
        core.reset()
        inp = FollowerInputs(1.0, (0.0, 0.0, 7.0), yaw=1.0, left=left, right=right,
                             camera_distrusted=distrusted)
        return core.step(inp).heading_change

    # gamma (yawDifferenceConstant 0.13) x (0 - 1.0) rad, within maxHeadingChange 0.5
    assert heading(True) == pytest.approx(-0.13)
    assert heading(False) == 0.0  # yawRule target, no estimate: the heading is kept


def test_with_its_camera_distrusted_a_follower_faces_the_shared_estimate_when_there_is_one():
    from formation_follower.core.estimation.fusion import TargetEstimate
    from formation_follower.core.follower import FollowerCore
    from formation_follower.core.follower_io import FollowerInputs, NeighbourInput

    core = FollowerCore(make_params({"yawRule": "target", "formationSize": 4,
                                     "feed_forward": {"enabled": True}}))
    core.uav = 1
    peer = TargetEstimate(2, 1.0, (0.0, 10.0, 3.0), (0.0, 0.0, 0.0), 0.1, 0.1)
    inp = FollowerInputs(1.0, (0.0, 0.0, 7.0), yaw=1.0, left=NeighbourInput((3.0, 5.2, 0.0)),
                         right=NeighbourInput((3.0, -5.2, 0.0)), camera_distrusted=True,
                         target_estimates=(peer,))
    # the fused estimate is uav2's, due north: 0.13 x (pi / 2 - 1.0) rad, not the centre's
    assert core.step(inp).heading_change == pytest.approx(0.13 * (3.141592653589793 / 2 - 1.0))


def test_a_suspect_members_shared_estimate_is_left_out():
    from formation_follower.core.estimation.estimate_buffer import EstimateBuffer

    m = check()
    buf = EstimateBuffer({"uav2": 2, "uav3": 3}, 0.8, members=m)
    for name in ("uav2", "uav3"):
        assert buf.add(name, 1.0, 1.0, (1.0, 2.0, 3.0), (0.0, 0.0, 0.0), 0.1, 0.1) is None
    assert [e.source for e in buf.estimates(1.0)] == [2, 3]
    m.report("uav3", "odometry", 1.0, (0.0, 0.0, 7.0))
    m.report("uav3", "odometry", 1.01, (10.0, 0.0, 7.0))
    assert [e.source for e in buf.estimates(1.1)] == [2]
