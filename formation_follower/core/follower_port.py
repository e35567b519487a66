"""The seam between a follower and its transport: a :class:`FollowerPort` hands it a tick's
inputs and takes its outputs (the ROS node and the lockstep runner implement it)."""

from __future__ import annotations

from typing import Protocol

from .follower import FollowerCore
from .follower_io import FollowerInputs, FollowerOutput


class FollowerPort(Protocol):
    """What delivers a follower's inputs and takes its outputs."""

    def inputs_at(self, t: float) -> FollowerInputs | None:
        """The inputs of the tick at ``t`` (s) as received so far; None without fresh odometry."""
        ...

    def publish_outputs(self, stamp: float, out: FollowerOutput) -> None:
        """The tick's outputs, stamped ``stamp`` (s), to the tracker, the ring and the recorder."""
        ...


def follower_tick(core: FollowerCore, port: FollowerPort, t: float,
                  stamp: float) -> FollowerOutput | None:
    """One control tick at ``t`` (s), published at ``stamp`` (s); None without fresh odometry."""
    inp = port.inputs_at(t)
    if inp is None:
        return None
    out = core.step(inp)
    port.publish_outputs(stamp, out)
    return out
