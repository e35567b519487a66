"""core/avoidance/voronoi.py: the buffered Voronoi cell, its exact projection, the right-hand rule,
the peers' prediction and margins, against independently computed values (issue 16)."""

import math
import random
from dataclasses import replace

import numpy as np
import pytest

from formation_follower.core.avoidance.avoid import AvoidanceSettings, avoid, horizon_segment
from formation_follower.core.avoidance.peers import PeerBuffer
from formation_follower.core.avoidance.voronoi import (
    HeldSides,
    PeerState,
    cell_halfplanes,
    peer_margin,
    predict_peer,
    project_halfplanes,
    right_hand,
)
from formation_follower.core.laws.formation import peer_names

P = AvoidanceSettings(collisionRadius=2.0, avoidanceMargin=0.0, peerTimeout=0.5,
                    peerMaxSpeed=4.0, peerMaxAccel=2.0, peerMarginMax=1.0,
                    avoidanceRightShift=0.0, avoidanceHorizon=0.25, peerForgetTime=0.0,
                    avoidanceHeldShift=0.0, avoidanceSideHold=1.0)


def dykstra(g, planes, iters=3000):
    """Dykstra's alternating projections: converges to the projection onto the
    intersection (an independent method)."""
    x = np.array(g, dtype=float)
    incs = [np.zeros(2) for _ in planes]
    for _ in range(iters):
        for k, (ax, ay, b) in enumerate(planes):
            a = np.array([ax, ay])
            y = x + incs[k]
            s = a @ y - b
            z = y - max(s, 0.0) * a
            incs[k] = y - z
            x = z
    return x


def random_planes(rng, m):
    """m half-planes that all contain the disc of radius 0.5 at the origin."""
    out = []
    for _ in range(m):
        th = rng.uniform(0, 2 * math.pi)
        out.append((math.cos(th), math.sin(th), rng.uniform(0.5, 3.0)))
    return out


@pytest.mark.parametrize("seed", range(8))
def test_projection_equals_dykstra_and_beats_a_grid(seed):
    rng = random.Random(seed)
    planes = random_planes(rng, rng.randint(2, 7))
    g = (rng.uniform(-6, 6), rng.uniform(-6, 6))
    x = project_halfplanes(g, planes)
    assert x is not None
    ref = dykstra(g, planes)
    assert np.allclose(x, ref, atol=1e-6), (x, ref)
    # no feasible point of a fine grid is nearer to g than the projection
    xs = np.linspace(-6, 6, 601)
    X, Y = np.meshgrid(xs, xs)
    ok = np.ones_like(X, dtype=bool)
    for ax, ay, b in planes:
        ok &= ax * X + ay * Y <= b
    d_grid = np.min(np.hypot(X[ok] - g[0], Y[ok] - g[1]))
    assert math.hypot(x[0] - g[0], x[1] - g[1]) <= d_grid + 1e-9


def test_projection_inside_is_the_point_and_empty_is_none():
    planes = [(1.0, 0.0, 1.0), (0.0, 1.0, 1.0)]
    g = (0.5, -3.0)
    assert project_halfplanes(g, planes) is g
    assert project_halfplanes((3.0, 3.0), planes) == (1.0, 1.0)  # the vertex
    assert project_halfplanes((0.0, 0.0), [(1.0, 0.0, -1.0), (-1.0, 0.0, -1.0)]) is None


def test_cell_of_a_peer_is_the_buffered_bisector():
    # peer 6 m east: the goal may go at most 3 - 1 = 2 m east
    (ax, ay, b), = cell_halfplanes((10.0, 5.0), 1, [(2, (16.0, 5.0), 1.0, 0.5)])
    assert (ax, ay, b) == (1.0, 0.0, 2.0)
    # a peer that may not yield: the whole 2 m are kept from its position, 6 - 2
    assert cell_halfplanes((10.0, 5.0), 1, [(2, (16.0, 5.0), 2.0, 1.0)]) == [(1.0, 0.0, 4.0)]
    # the same spot: the lower index keeps the peer east (goes west), the higher goes east
    assert cell_halfplanes((0.0, 0.0), 1, [(2, (0.0, 0.0), 1.0, 0.5)])[0][:2] == (1.0, 0.0)
    assert cell_halfplanes((0.0, 0.0), 2, [(1, (0.0, 0.0), 1.0, 0.5)])[0][:2] == (-1.0, 0.0)


def test_margin_grows_with_age_and_is_capped():
    ages = np.linspace(0.0, 3.0, 301)
    m = [peer_margin(a, 0.5, 4.0, 2.0, 1.0) for a in ages]
    assert m[0] == 0.0
    assert all(b >= a for a, b in zip(m, m[1:], strict=False))  # non-decreasing
    assert peer_margin(0.2, 0.5, 4.0, 2.0, 1.0) == pytest.approx(0.5 * 2.0 * 0.04)
    assert peer_margin(0.6, 0.5, 4.0, 2.0, 9.0) == pytest.approx(2.4)  # held: v_max * age
    assert m[-1] == 1.0
    assert peer_margin(-1.0, 0.5, 4.0, 2.0, 1.0) == 0.0


def test_prediction_bounded_and_held_after_timeout():
    s = PeerState(3, 10.0, (1.0, 2.0), (3.0, 4.0))  # 5 m/s
    assert predict_peer(s, 10.2, 0.5, 10.0) == pytest.approx((1.6, 2.8))
    assert predict_peer(s, 10.2, 0.5, 2.5) == pytest.approx((1.3, 2.4))  # scaled to 2.5 m/s
    assert predict_peer(s, 11.0, 0.5, 10.0) == (1.0, 2.0)  # unheard: its last position


def test_head_on_is_cut_at_the_cell_and_turns_right():
    peer = (PeerState(2, 0.0, (4.0, 0.0), (0.0, 0.0)),)
    x, changed = avoid((5.0, 0.0), (0.0, 0.0), 1, peer, 0.0, P)
    assert changed and x == pytest.approx((1.0, 0.0))  # 4 / 2 - 1
    q = replace(P, avoidanceRightShift=0.5)
    x, _ = avoid((5.0, 0.0), (0.0, 0.0), 1, peer, 0.0, q)
    # speed unknown: 5 m commands the top speed 4 m/s, the horizon's segment is all of it
    # (4 x 0.25 + 16 / 4 = 5 m); slid right (south, facing east) by 0.5 * 4 along the boundary x = 1
    assert x == pytest.approx((1.0, -2.0))
    # the peer's view: it faces west, its right is north: the two pass each other
    mirror = (PeerState(1, 0.0, (0.0, 0.0), (0.0, 0.0)),)
    y, _ = avoid((-5.0, 0.0), (4.0, 0.0), 2, mirror, 0.0, q)
    assert y == pytest.approx((-1.0, 2.0))
    assert avoid((5.0, 0.0), (0.0, 0.0), 1, peer, 0.0, q) == avoid(
        (5.0, 0.0), (0.0, 0.0), 1, peer, 0.0, q)  # deterministic


# the defaults of the parameter object: margin 0.25 m, horizon 0.25 s, 4 m/s, 2 m/s^2
Q = replace(P, avoidanceMargin=0.25)


def test_horizon_segment_is_the_distance_flown_before_stopping():
    # at 1 m/s: 0.25 s later at most 1.5 m/s, then 1.5^2 / 4 to brake: 0.375 + 0.5625 m
    assert horizon_segment((3.0, 0.0), Q, 1.0) == pytest.approx((0.9375, 0.0))
    # at rest: 0.5 m/s, 0.125 + 0.0625 m; speed unknown: the commanded 1 m/s (1 m), 0.9375 m
    assert horizon_segment((0.0, -1.5), Q, 0.0) == pytest.approx((0.0, -0.1875))
    assert horizon_segment((0.0, -1.0), Q) == pytest.approx((0.0, -0.9375))
    # at the top speed: 4 x 0.25 + 16 / 4 = 5 m
    assert horizon_segment((6.0, 0.0), Q, 4.0) == pytest.approx((5.0, 0.0))
    x = (3.0, 4.0)
    assert horizon_segment(x, Q, 4.0) is x


def test_long_setpoint_towards_a_peer_6_m_away_is_left_unchanged():
    # the cell boundary: 6 / 2 - (1 + 0.25) = 1.75 m; the goal 2 m away lies beyond it, the
    # 0.9375 m a UAV at 1 m/s flies before it can stop does not
    peer = (PeerState(2, 0.0, (6.0, 0.0), (0.0, 0.0)),)
    assert avoid((2.0, 0.0), (0.0, 0.0), 1, peer, 0.0, Q, 1.0) == ((2.0, 0.0), False)
    oblique = (1.2, 1.6)  # 2 m at 53 degrees from the line of centres
    assert avoid(oblique, (0.0, 0.0), 1, peer, 0.0, Q, 1.0) == (oblique, False)
    # at the top speed the UAV cannot stop in the cell: cut as before
    assert avoid((2.0, 0.0), (0.0, 0.0), 1, peer, 0.0, Q, 4.0) == ((1.75, 0.0), True)


def test_the_same_setpoint_towards_a_peer_3_m_away_is_cut_into_the_cell():
    # half-plane by hand: n = (1, 0), b = 3 / 2 - (1 + 0.25) = 0.25: x . n <= 0.25
    peer = (PeerState(2, 0.0, (3.0, 0.0), (0.0, 0.0)),)
    x, changed = avoid((2.0, 0.0), (0.0, 0.0), 1, peer, 0.0, Q, 1.0)
    assert changed and x == pytest.approx((0.25, 0.0))
    # oblique: the 0.9375 m segment (0.5625, 0.75) projected onto x <= 0.25 keeps its y
    x, changed = avoid((1.2, 1.6), (0.0, 0.0), 1, peer, 0.0, Q, 1.0)
    assert changed and x == pytest.approx((0.25, 0.75))
    assert x[0] <= 0.25 + 1e-9  # the goal is in the cell


def test_a_silent_peer_is_held_until_the_forget_time():
    # a peer last heard at t = 0, 6 m east, and silent since: held where it was, the whole
    # distance this UAV's: x . n <= 6 - (2 x 1.25 + 1.0) = 2.5 m (peerMarginMax 1 m)
    peer = (PeerState(2, 0.0, (6.0, 0.0), (0.0, 0.0)),)
    held = ((2.5, 0.0), True)
    assert avoid((5.0, 0.0), (0.0, 0.0), 1, peer, 5.0, Q, 4.0) == held  # 0: never forgotten
    for forget, t, expected in ((10.0, 5.0, held), (2.0, 1.5, held),
                                (2.0, 2.0, held), (2.0, 5.0, ((5.0, 0.0), False))):
        q = replace(Q, peerForgetTime=forget)
        out, changed = avoid((5.0, 0.0), (0.0, 0.0), 1, peer, t, q, 4.0)
        assert (out, changed) == (pytest.approx(expected[0]), expected[1]), (forget, t)


def test_a_held_peer_is_passed_on_the_goal_side_a_live_one_on_the_right():
    # By hand: Q's margins, avoidanceRightShift 0.2, avoidanceHeldShift 1, own speed 4 m/s,
    # so the horizon's segment is 4 x 0.25 + 4^2 / (2 x 2) = 5 m of the goal x = (6, +-1)
    # or (6, 0). A peer held since t = 0 (now 5 s: margin min(4 x 5, 1) = 1 m) 5.5 m east:
    # x . n <= 5.5 - (2 x 1.25 + 1) = 2; a live peer (heard now) 6.5 m east: 6.5 / 2 -
    # 1.25 = 2. The segment (5 / |x|) x is cut to (2, y_h) and slid along the boundary
    # x = 2 by the cut |x - (2, y_h)| times 0.2 always south (right) for the live peer,
    # times 1 for the held one and to the goal's side (south when the goal is straight
    # behind it).
    q = replace(Q, avoidanceRightShift=0.2, avoidanceHeldShift=1.0)
    held = (PeerState(2, 0.0, (5.5, 0.0), (0.0, 0.0)),)
    live = (PeerState(2, 5.0, (6.5, 0.0), (0.0, 0.0)),)
    for goal, side_held in (((6.0, 1.0), 1.0), ((6.0, -1.0), -1.0), ((6.0, 0.0), -1.0)):
        y_h = goal[1] * 5.0 / math.hypot(*goal)
        cut = math.hypot(goal[0] - 2.0, goal[1] - y_h)
        out, changed = avoid(goal, (0.0, 0.0), 1, held, 5.0, q, 4.0)
        assert changed and out == pytest.approx((2.0, y_h + side_held * cut)), goal
        out, changed = avoid(goal, (0.0, 0.0), 1, live, 5.0, q, 4.0)
        assert changed and out == pytest.approx((2.0, y_h - 0.2 * cut)), goal


def test_the_side_of_a_held_peer_is_kept_for_the_dwell_time():
    # The peer of the test above, held 5.5 m east (boundary x = 2), slide 1 x the cut.
    # The goal swings from north of the line to the peer (pass north, on the left) to
    # south of it: with HeldSides the north side chosen at 5 s is kept for
    # avoidanceSideHold (1 s), then the side is chosen afresh (south); without it the
    # side follows the goal every tick.
    q = replace(Q, avoidanceHeldShift=1.0, avoidanceSideHold=1.0)
    held = (PeerState(2, 0.0, (5.5, 0.0), (0.0, 0.0)),)
    sides = HeldSides()

    def north(goal, t, memory):
        y = avoid(goal, (0.0, 0.0), 1, held, t, q, 4.0, memory)[0][1]
        y_h = goal[1] * 5.0 / math.hypot(*goal)
        assert abs(y - y_h) == pytest.approx(math.hypot(goal[0] - 2.0, goal[1] - y_h))
        return y > y_h

    assert north((6.0, 0.5), 5.0, sides)  # the goal north: the north side, chosen at 5 s
    for t in (5.04, 5.08, 5.12, 6.0):  # within 1 s of the choice: kept
        assert north((6.0, -0.3), t, sides), t
        assert not north((6.0, -0.3), t, None), t  # no memory: the goal's side, south
    assert not north((6.0, -0.3), 6.04, sides)  # 1.04 s after the choice: south now
    assert sides.sides == {2: (1, 6.04)}  # +1: right (south), chosen at 6.04 s
    assert north((6.0, 0.5), 6.5, sides) is False  # and kept for the next second


def test_right_hand_stays_in_the_cell():
    planes = [(1.0, 0.0, 1.0), (0.0, -1.0, 0.5)]  # x <= 1 and y >= -0.5
    x = right_hand((5.0, 0.0), (1.0, 0.0), planes, 0.5)
    assert x == pytest.approx((1.0, -0.5))


def test_peer_inside_the_radius_pushes_away():
    peer = (PeerState(2, 0.0, (1.0, 0.0), (0.0, 0.0)),)
    x, changed = avoid((0.0, 0.0), (0.0, 0.0), 1, peer, 0.0, P)
    assert changed and x == pytest.approx((-0.5, 0.0))  # 1/2 - 1: half the missing 1 m
    # boxed in on both sides: each pushes by its missing length
    two = peer + (PeerState(3, 0.0, (-0.5, 0.0), (0.0, 0.0)),)
    x, _ = avoid((0.0, 0.0), (0.0, 0.0), 1, two, 0.0, P)
    assert x == pytest.approx((-0.5 + 0.75, 0.0))


def test_far_peers_do_not_change_the_setpoint():
    peers = tuple(PeerState(i, 0.0, (20.0 * i, 0.0), (0.0, 0.0)) for i in range(2, 6))
    assert avoid((1.0, 1.0), (0.0, 0.0), 1, peers, 0.0, P) == ((1.0, 1.0), False)


def test_pruning_gives_the_unpruned_answer():
    rng = random.Random(4)
    for _ in range(50):
        own = (rng.uniform(-1, 1), rng.uniform(-1, 1))
        peers = tuple(PeerState(i, 0.0, (rng.uniform(-12, 12), rng.uniform(-12, 12)),
                                (0.0, 0.0)) for i in range(2, 14))
        x = (rng.uniform(-4, 4), rng.uniform(-4, 4))
        got, _ = avoid(x, own, 1, peers, 0.0, P)
        planes = cell_halfplanes(own, 1, [(s.uav, s.position, 1.0, 0.5) for s in peers])
        x_h = horizon_segment(x, P)
        want = project_halfplanes(x_h, planes)
        if want is not None and all(b >= 0 for *_, b in planes):
            assert got == pytest.approx(x if want is x_h else want)


def test_peer_names():
    assert peer_names("", 2, 4) == ("uav1", "uav3", "uav4")
    assert peer_names("uav3, 1,2, uav3", 2, 4) == ("uav3", "uav1")
    with pytest.raises(ValueError, match="avoidancePeers entry 'x1'"):
        peer_names("x1", 1, 3)


def test_peer_buffer_checks_holds_and_keeps_stale_peers():
    buf = PeerBuffer({"uav2": 2}, delay_threshold=0.8, hold=0.03)
    assert buf.add("uav2", 1.0, 1.0, (1.0, 2.0), (0.0, 0.0)) is None
    assert buf.states(1.02) == ()  # not yet: held 30 ms
    assert buf.states(1.03)[0].position == (1.0, 2.0)
    assert "out of order" in buf.add("uav2", 0.9, 1.05, (0.0, 0.0), (0.0, 0.0))
    assert "NaN" in buf.add("uav2", 1.1, 1.1, (math.nan, 0.0), (0.0, 0.0))
    assert "not an avoided peer" in buf.add("uav7", 1.1, 1.1, (0.0, 0.0), (0.0, 0.0))
    assert buf.rejected["peer_state"] == 3
    assert buf.states(100.0)[0].stamp == 1.0  # never aged out: a killed UAV stays


def test_the_step_applies_avoidance_before_the_length_bound_and_can_be_switched_off():
    from formation_follower.core.follower import FollowerCore
    from formation_follower.core.follower_io import FollowerInputs
    from formation_follower.core.params.follower_params import make_params

    p = make_params({"avoidanceMargin": 0.25, "avoidanceRightShift": 0.5})
    core = FollowerCore(p)
    core.uav = 1
    # holding (nothing seen, no neighbours): setpoint 0; a peer 0.1 m east
    inp = FollowerInputs(t=1.0, position=(5.0, 5.0, 7.0),
                         peers=(PeerState(2, 1.0, (5.1, 5.0), (0.0, 0.0)),))
    out = core.step(inp)
    # pushed west by the missing 1.25 - 0.05 m, slid right (south) by half of it
    assert out.avoided and out.setpoint == pytest.approx((-1.2, -0.6, 0.0))
    core.set_params(p.replace(maxSetpoint=0.5))  # the bound comes after avoidance
    inp.t = 1.04
    k = 0.5 / math.hypot(1.2, 0.6)
    assert core.step(inp).setpoint == pytest.approx((-1.2 * k, -0.6 * k, 0.0))
    core.set_params(p.replace(collisionAvoidance=False))  # runtime: off
    inp.t = 1.08
    out = core.step(inp)
    assert not out.avoided and out.setpoint == (0.0, 0.0, 0.0)


def test_avoidance_peers_is_validated_with_the_parameters():
    from formation_follower.core.params.follower_params import make_params
    from formation_follower.core.params.specs import ParameterError

    assert make_params({"avoidancePeers": "uav2, 3"}).avoidancePeers == "uav2, 3"
    with pytest.raises(ParameterError, match="avoidancePeers entry 'drone2'"):
        make_params({"avoidancePeers": "drone2"}, where="f.yaml")


def test_a_peer_of_another_formation_keeps_out_of_the_whole_motion():
    """(FF3) Own UAV at the origin, a still peer 4 m east seen just now; the target's frame
    moves east, lead L = (5, 0) m. A mate moves with the frame: the relative setpoint 0 is
    in the cell (a . x = 0 <= b = d / 2 - collisionRadius / 2 = 1). A UAV of another
    formation does not: the whole motion must stay on the own side, a . (x + L) <= b."""
    peer = PeerState(2, 10.0, (4.0, 0.0), (0.0, 0.0))
    frame = ((5.0, 0.0), (5.0, 0.0))
    args = ((0.0, 0.0), (0.0, 0.0), 1, (peer,), 10.0, P, 0.0, None, frame)
    x, changed = avoid(*args, carried=frozenset({2}))
    assert (x, changed) == ((0.0, 0.0), False)
    x, changed = avoid(*args, carried=frozenset())
    assert changed and x[0] + 5.0 <= 1.0 + 1e-9, x
    assert avoid(*args) == ((0.0, 0.0), False)  # no formation given: every peer a mate
