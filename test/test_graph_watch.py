"""The graph watch of the nodes (nodes/graph_watch.py) in one process: a stranger on a topic
a node reads is an ERROR naming the topic, the node, its namespace and its GID, its topic's
messages are dropped while it is there, and all is well again when it leaves; an impostor
using a member's name is a stranger too; the watch's parameters change at run time.

Waits are for conditions (generous timeouts), never fixed sleeps."""

import os
import time

import pytest
import rclpy
from geometry_msgs.msg import PointStamped
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from formation_follower.core.security.graph import (
    DUPLICATE,
    LEVEL_ERROR,
    LEVEL_OK,
    UNTRUSTED,
    format_gid,
)
from formation_follower.nodes.follower_node import FollowerNode
from formation_follower.nodes.graph_watch import FULL_LOOK

TOPIC = "/uav1/target_detection"
TIMEOUT = 30.0  # s: a generous bound on a busy machine (the watch looks every 0.1 s here)


@pytest.fixture()
def ros():
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    ex = SingleThreadedExecutor(context=ctx)
    nodes = []

    def add(node):
        nodes.append(node)
        ex.add_node(node)
        return node

    def spin_until(cond, what, step=None):
        deadline = time.monotonic() + TIMEOUT
        while not cond():
            assert time.monotonic() < deadline, f"not within {TIMEOUT:g} s: {what}"
            if step is not None:
                step()
            ex.spin_once(timeout_sec=0.02)

    follower = add(FollowerNode(context=ctx, namespace="/uav1", parameter_overrides=[
        Parameter("graphWatchPeriod", value=0.1)]))
    yield ctx, add, spin_until, follower
    ex.shutdown()
    for n in nodes:
        n.destroy_node()
    rclpy.shutdown(context=ctx)


def detection(node_clock_s: float) -> PointStamped:
    msg = PointStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(node_clock_s), 0
    msg.point.x, msg.point.y = 700.0, 400.0
    return msg


def graph_status(node):
    name, hw, level, message, values = node.graph_watch.status()
    return level, message, dict(values)


def test_a_stranger_is_an_error_naming_it_and_its_topic_is_closed_until_it_leaves(ros):
    ctx, add, spin_until, follower = ros
    gate = follower._gates[TOPIC]
    stranger = add(Node("evil", context=ctx))
    pub = stranger.create_publisher(PointStamped, TOPIC, 10)
    spin_until(lambda: graph_status(follower)[0] == LEVEL_ERROR, "the ERROR",
               lambda: pub.publish(detection(time.time())))
    level, message, kv = graph_status(follower)
    (mine,) = [i for i in stranger.get_publishers_info_by_topic(TOPIC) if i.node_name == "evil"]
    assert (kv["stranger0.topic"], kv["stranger0.node"], kv["stranger0.namespace"],
            kv["stranger0.gid"], kv["stranger0.reason"]) == (
        TOPIC, "/evil", "/", format_gid(mine.endpoint_gid), UNTRUSTED)
    assert TOPIC in message and "node /evil" in message and kv["stranger0.gid"] in message
    assert gate.blocked
    before = follower.rejected["untrusted_topic"]
    spin_until(lambda: follower.rejected["untrusted_topic"] > before, "a dropped message",
               lambda: pub.publish(detection(time.time())))
    stranger.destroy_publisher(pub)
    spin_until(lambda: graph_status(follower)[0] == LEVEL_OK, "the OK after it left")
    assert not gate.blocked
    # a member's messages are taken again
    member = add(Node("camera_simulator", namespace="/uav1", context=ctx))
    mpub = member.create_publisher(PointStamped, TOPIC, 10)
    spin_until(lambda: follower.inputs.detection is not None, "a member's detection taken",
               lambda: mpub.publish(detection(follower.now())))
    assert graph_status(follower)[0] == LEVEL_OK


def test_an_impostor_using_a_members_name_is_a_stranger(ros):
    ctx, add, spin_until, follower = ros
    pubs = [add(Node("camera_simulator", namespace="/uav1", context=ctx)).create_publisher(
        PointStamped, TOPIC, 10) for _ in range(2)]
    spin_until(lambda: graph_status(follower)[0] == LEVEL_ERROR, "the ERROR")
    kv = graph_status(follower)[2]
    assert (kv["stranger0.node"], kv["stranger0.reason"]) == ("/uav1/camera_simulator",
                                                               DUPLICATE)
    assert kv["stranger1.reason"] == DUPLICATE and len(pubs) == 2


def test_the_watch_parameters_are_declared_with_descriptors_and_change_at_run_time(ros):
    ctx, add, spin_until, follower = ros
    d = {p: follower.describe_parameter(p) for p in (
        "trustedPublishers", "graphWatchPeriod", "rejectForeignInputs")}
    assert all(x.description for x in d.values())
    assert d["graphWatchPeriod"].floating_point_range[0].to_value == 3600.0
    trusted = follower.get_parameter("trustedPublishers").value
    assert "/uav3/follower" in trusted and "/uav4/follower" not in trusted  # N = 3
    stranger = add(Node("evil", context=ctx)).create_publisher(PointStamped, TOPIC, 10)
    spin_until(lambda: follower._gates[TOPIC].blocked, "the gate closed")
    # the follower's own runtime callback leaves these keys to the watch
    off = follower.set_parameters([Parameter("rejectForeignInputs", value=False)])
    assert off[0].successful and not follower._gates[TOPIC].blocked
    assert graph_status(follower)[0] == LEVEL_ERROR  # still reported
    bad = follower.set_parameters([Parameter("trustedPublishers", value=["evil"])])
    assert not bad[0].successful and "starting with '/'" in bad[0].reason
    ok = follower.set_parameters([Parameter("trustedPublishers", value=[*trusted, "/evil"])])
    assert ok[0].successful and graph_status(follower)[0] == LEVEL_OK
    follower.set_parameters([Parameter("trustedPublishers", value=trusted),
                             Parameter("rejectForeignInputs", value=True)])
    assert follower._gates[TOPIC].blocked and stranger is not None
    assert follower.set_parameters([Parameter("graphWatchPeriod", value=0.0)])[0].successful
    assert follower.graph_watch.timer is None and not follower._gates[TOPIC].blocked


def test_a_stranger_taking_a_members_place_between_two_looks_is_found_at_a_full_look(ros):
    ctx, add, spin_until, follower = ros
    watch = follower.graph_watch
    assert follower.set_parameters([Parameter("graphWatchPeriod", value=0.0)])[0].successful
    member = add(Node("camera_simulator", namespace="/uav1", context=ctx))
    mpub = member.create_publisher(PointStamped, TOPIC, 10)

    def publishers():
        return sorted(i.node_name for i in follower.get_publishers_info_by_topic(TOPIC))

    spin_until(lambda: publishers() == ["camera_simulator"], "the member in the graph")
    watch.check(changed=True)  # a full look: every topic listed, one publisher here
    assert watch.counts[TOPIC] == 1 and graph_status(follower)[0] == LEVEL_OK
    member.destroy_publisher(mpub)
    add(Node("evil", context=ctx)).create_publisher(PointStamped, TOPIC, 10)
    spin_until(lambda: publishers() == ["evil"], "the stranger in the member's place")
    looks = 0
    while graph_status(follower)[0] == LEVEL_OK:
        watch.check()  # the same count: listed at the next full look only
        looks += 1
        assert looks <= FULL_LOOK
    assert (watch.looks - 1) % FULL_LOOK == 0  # found by the full look, not before
    assert graph_status(follower)[2]["stranger0.node"] == "/evil"
