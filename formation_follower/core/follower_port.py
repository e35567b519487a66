"""The seam between a follower and its transport.

A follower needs one thing from whatever carries its messages: a :class:`FollowerPort`,
which hands it the inputs of a tick and takes the tick's outputs. The ROS node
(``nodes.follower_node``: messages) and the lockstep runner (``runners.lockstep``:
direct calls) are its two implementations; both tick with :func:`follower_tick`.
"""

from __future__ import annotations

from typing import Protocol

from .follower import FollowerCore
from .follower_io import FollowerInputs, FollowerOutput


class FollowerPort(Protocol):
    """What delivers a follower's inputs and takes its outputs."""

    def inputs_at(self, t: float) -> FollowerInputs | None:
        """The inputs of the tick at ``t`` [s]: own odometry, detection, height, ring
        members and peer states as received so far; None without fresh own odometry."""
        ...

    def publish_outputs(self, stamp: float, out: FollowerOutput) -> None:
        """The tick's outputs, stamped ``stamp`` [s]: the relative setpoint and heading
        change to the tracker, the predicted velocity to the ring, the target estimate
        and whether avoidance changed the setpoint."""
        ...


def follower_tick(core: FollowerCore, port: FollowerPort, t: float,
                  stamp: float) -> FollowerOutput | None:
    """One control tick at ``t`` [s]: read the port, step the core, publish stamped
    ``stamp`` [s]. None (nothing published) without fresh own odometry."""
    inp = port.inputs_at(t)
    if inp is None:
        return None
    out = core.step(inp)
    port.publish_outputs(stamp, out)
    return out
