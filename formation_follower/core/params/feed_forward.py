"""The ``feed_forward`` block of the follower's parameters (``feed_forward.<key>`` in ROS 2).

Target-motion feed-forward and the formation-shared target estimate, an extension not in
the thesis: ``core/laws/feed_forward.py`` (the lead, (FF1)-(FF3)) and
``core/estimation/fusion.py`` (the shared estimate, (F1)-(F2)).
"""

from __future__ import annotations

from dataclasses import dataclass

from .specs import param


@dataclass(frozen=True, slots=True)
class FeedForwardParams:
    """The keys of the block (units and ranges: ``PARAM_SPECS``)."""

    enabled: bool = param(False, "",
        "extension (core/laws/feed_forward.py): share the own target estimate "
        "(formation/target_estimate), fuse the peers', run the law in the frame moving with the "
        "target, lead the setpoint by its motion and send the velocity reference "
        "(reference_trajectory); false = the laws as printed")
    lead_time: float = param(1.0, "s",
        "T_L of (FF1): the setpoint leads by the target's motion over this time, the tracker's "
        "response (a position-only tracker flies about 1 m/s per metre of offset)",
        min=0.0, max=10.0, runtime=True)
    accel_time: float = param(0.5, "s",
        "tau of (FF4): the target's acceleration is the fused velocity's derivative low-passed "
        "with this time constant; 0 = no acceleration in the lead", min=0.0, max=10.0,
        runtime=True)
    max_accel: float = param(4.0, "m/s^2",
        "the largest target acceleration (FF4) fed forward", min=0.0, max=100.0, runtime=True)
    shared: bool = param(True, "",
        "fuse the peers' target estimates with the own (F2); false = the own camera's alone "
        "(a UAV that loses the target loses its lead)", runtime=True)
    max_age: float = param(1.0, "s",
        "a target estimate (own or a peer's) older than this is stale and not fused",
        min=0.0, min_open=True, max=10.0, runtime=True)
    accel_std: float = param(2.0, "m/s^2",
        "the target's white acceleration of the prediction (F1) of an estimate to the common "
        "time", min=0.0, min_open=True, max=100.0)
    jerk_std: float = param(3.0, "m/s^2.5",
        "the square root of the target's white jerk density in the own estimate's "
        "constant-acceleration filter (core/estimation/accel_kalman.py)",
        min=0.0, min_open=True, max=1000.0)
    measurement_std: float = param(0.2, "m",
        "standard deviation of one reprojected target position (the own estimate's filter)",
        min=0.0, min_open=True, max=100.0)
