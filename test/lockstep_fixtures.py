"""A helper shared by the tests that run one lockstep scenario two ways
(test_ring_odometry, test_estimate_network); not a test module."""

from __future__ import annotations

import numpy as np

from formation_follower.runners.lockstep import LockstepSim


def assert_same_runs(first: LockstepSim, second: LockstepSim) -> None:
    """Run both; every array of their logs equal, NaN for NaN."""
    logs = first.run(), second.run()
    for name, value in vars(logs[0]).items():
        if isinstance(value, np.ndarray):
            assert np.array_equal(value, getattr(logs[1], name), equal_nan=True), name
