"""The speed metrics (target_speed_max/mean, rho_min, v_lim, v_lim_fraction) against hand
values on a circle, a straight line and a stop with a turn in place."""

import math

import numpy as np
import pytest

from formation_follower.sim.analysis.metrics import RunLog, compute_metrics
from formation_follower.sim.analysis.metrics_speed import speed_limit, speed_metrics
from formation_follower.sim.vehicle.mpc_settings import Constraints

DT = 0.04  # the 25 Hz ticks


def log_of(xy: np.ndarray) -> RunLog:
    """A one-UAV log whose target is at the rows of ``xy`` (metres), 3 m up."""
    log = RunLog.empty(len(xy), 1)
    log.positions[:] = [0.0, 0.0, 7.0]
    log.target[:, :2] = xy
    log.target[:, 2] = 3.0
    return log


def circle(radius: float, speed: float, seconds: float) -> np.ndarray:
    t = np.arange(int(round(seconds / DT)) + 1) * DT
    a = speed * t / radius
    return np.stack([5.0 + radius * np.cos(a), -2.0 + radius * np.sin(a)], axis=1)


def test_circle_25m_at_6_fast_and_medium():
    xy = circle(25.0, 6.0, 20.0)
    m = compute_metrics(log_of(xy), constraints=Constraints.named("fast"))
    assert m["rho_min"] == pytest.approx(25.0, rel=1e-9)
    assert m["target_speed_max"] == pytest.approx(6.0, rel=1e-9)
    # mean: the chords between ticks, 2 R sin(v dt / 2R) per tick
    assert m["target_speed_mean"] == pytest.approx(2 * 25.0 * math.sin(6.0 * DT / 50.0) / DT,
                                                   rel=1e-12)
    assert m["v_lim"] == pytest.approx(8.0)  # min(8, sqrt(4 * 25) = 10)
    assert m["v_lim_fraction"] == pytest.approx(6.0 / 8.0)
    medium = compute_metrics(log_of(xy), constraints=Constraints.named("medium"))
    assert medium["v_lim"] == pytest.approx(4.0)  # min(4, sqrt(2 * 25) = 7.07)


def test_tight_circle_limited_by_the_turn():
    m = compute_metrics(log_of(circle(5.0, 3.0, 12.0)), constraints=Constraints.named("medium"))
    assert m["rho_min"] == pytest.approx(5.0, rel=1e-9)
    assert m["v_lim"] == pytest.approx(math.sqrt(10.0))  # sqrt(2 * 5) < 4
    assert m["v_lim_fraction"] == pytest.approx(3.0 / math.sqrt(10.0))


def test_straight_line():
    t = np.arange(501) * DT
    xy = np.stack([1.0 + 6.0 * t * 0.6, 2.0 + 6.0 * t * 0.8], axis=1)  # 6 m/s along (3, 4)/5
    m = compute_metrics(log_of(xy), constraints=Constraints.named("fast"))
    assert m["rho_min"] is None  # no turn
    assert m["target_speed_max"] == pytest.approx(6.0, rel=1e-9)
    assert m["target_speed_mean"] == pytest.approx(6.0, rel=1e-9)
    assert m["v_lim"] == 8.0 and m["v_lim_fraction"] == pytest.approx(0.75)
    assert compute_metrics(log_of(xy))["v_lim"] is None  # no constraint set given


def test_stop_and_turn_in_place_is_no_radius():
    # 1 m/s along +x for 10 s, 2 s still, back along -x for 10 s, 2 s still, then 10 s
    # along +y: neither the reversal nor the right angle at a stop is a radius to follow
    t = np.arange(1, 251) * DT
    still = np.zeros((50, 2))
    legs = [np.zeros((1, 2)), np.stack([t, 0 * t], axis=1)]
    legs += [legs[-1][-1] + still, legs[-1][-1] - legs[1]]
    legs += [legs[-1][-1] + still, legs[-1][-1] + np.stack([0 * t, t], axis=1)]
    xy = np.vstack(legs)
    m = speed_metrics(np.arange(len(xy)) * DT, np.column_stack([xy, np.zeros(len(xy))]))
    assert m["rho_min"] is None
    assert m["target_speed_max"] == pytest.approx(1.0)
    assert m["target_speed_mean"] == pytest.approx(30.0 / ((len(xy) - 1) * DT))
    # the same right angle taken at 1 m/s without stopping is a turn of about zero radius
    xy = np.vstack([legs[0], legs[1], legs[1][-1] + np.stack([0 * t, t], axis=1)])
    m = speed_metrics(np.arange(len(xy)) * DT, np.column_stack([xy, np.zeros(len(xy))]))
    assert m["rho_min"] == pytest.approx(0.2 / math.sqrt(2.0))  # legs of 0.2 m at the corner


def test_speed_limit_formula():
    assert speed_limit(8.0, 4.0, None) == 8.0
    assert speed_limit(4.0, 2.0, 4.5) == pytest.approx(3.0)  # sqrt(2 * 4.5)
    assert speed_limit(4.0, 2.0, 100.0) == 4.0
