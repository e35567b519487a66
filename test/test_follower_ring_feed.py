"""The follower node's ring-member odometry: the newest message of each member, decoded and
checked at the tick, never an older one, never twice."""

import pytest
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from ros_probe import follower_at

from formation_follower.core.inputs import Sample
from formation_follower.nodes.messages import encoder, fill_odometry, new

NOW = 100.0


@pytest.fixture()
def node():
    with follower_at(NOW, [Parameter("formationSize", value=3)]) as n:
        yield n


def _arrives(node, name: str, stamp: float, x: float, frame: str = "world") -> None:
    """A serialized odometry of ``name`` at (x, 0, 7) m into its subscription's callback, as
    the executor hands it over."""
    msg = fill_odometry(new(Odometry), stamp, frame, f"{name}/fcu", (x, 0.0, 7.0),
                        (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0))
    sub = next(s for s in node.subscriptions if s.topic_name == f"/{name}/odometry")
    sub.callback(encoder(Odometry)(msg))


def test_the_tick_takes_the_newest_of_each_ring_member(node):
    assert sorted(node.neighbour_feeds) == ["uav2", "uav3"]
    for k, x in enumerate((1.0, 2.0, 3.0)):  # three of uav2 between two ticks
        _arrives(node, "uav2", NOW - 0.03 + 0.01 * k, x)
    assert "uav2" not in node.inputs.odom  # kept, not read before the tick
    node._tick()
    assert node.inputs.odom["uav2"] == Sample(NOW - 0.01, (3.0, 0.0, 7.0))
    assert "uav3" not in node.inputs.odom
    assert node.inputs.rejected["neighbour_odometry"] == 0


def test_a_bad_newest_message_is_dropped_once_and_the_older_sample_kept(node):
    _arrives(node, "uav3", NOW - 0.02, 5.0)
    node._tick()
    _arrives(node, "uav3", NOW - 0.01, 6.0, frame="garbage")
    node._tick()
    node._tick()  # nothing new: the bad message is not taken again
    assert node.inputs.rejected["neighbour_odometry"] == 1
    assert node.inputs.odom["uav3"] == Sample(NOW - 0.02, (5.0, 0.0, 7.0))


def test_the_simulated_loss_is_drawn_for_each_message_as_it_arrives():
    """``fault_drop_rate``: one draw per message on arrival (the receiver's generator), so
    the tick takes the newest message not lost."""
    from formation_follower.sim.world.faults import MessageLoss

    rate, seed = 0.5, 10
    draws = MessageLoss(rate, seed)  # the same generator, drawn as the node draws
    lost = [draws.lost() for _ in range(8)]
    assert lost[-1] and not all(lost)  # the newest lost: an older one is taken
    with follower_at(NOW, [Parameter("formationSize", value=3),
                           Parameter("fault_drop_rate", value=rate),
                           Parameter("fault_seed", value=seed)]) as n:
        for k in range(8):
            _arrives(n, "uav2", NOW - 0.08 + 0.01 * k, float(k))
        n._tick()
        kept = max(k for k in range(8) if not lost[k])
        assert n.inputs.odom["uav2"] == Sample(NOW - 0.08 + 0.01 * kept, (float(kept), 0.0,
                                                                          7.0))
