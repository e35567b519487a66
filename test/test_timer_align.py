"""run_nodes restarts every timer of its nodes at one instant (nodes/common.py align_timers):
the ticks of a process's timers coincide."""

from __future__ import annotations

import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter

from formation_follower.nodes.common import align_timers


def make_nodes(context: Context, sim_time: bool) -> list[Node]:
    over = [Parameter("use_sim_time", value=sim_time)]
    nodes = [Node(f"n{k}", context=context, parameter_overrides=over) for k in range(2)]
    for k, n in enumerate(nodes):
        n.create_timer(0.01 * (k + 1), lambda: None)
        n.create_timer(0.04, lambda: None)
    return nodes


def recorded_resets(nodes: list[Node]) -> list:
    resets: list = []
    for n in nodes:
        for timer in n.timers:
            timer.reset = lambda timer=timer: resets.append(timer)
    return resets


def test_every_timer_restarts_once_on_system_time_and_none_on_simulated_time():
    context = Context()
    rclpy.init(context=context)
    try:
        for sim_time, expected in ((False, 4), (True, 0)):
            nodes = make_nodes(context, sim_time=sim_time)
            resets = recorded_resets(nodes)
            align_timers(nodes)
            assert len(resets) == expected
            assert len({id(t) for t in resets}) == expected  # each once
            for n in nodes:
                n.destroy_node()
    finally:
        rclpy.shutdown(context=context)

