"""Test isolation: every test process talks DDS on its own domain, on localhost only.

Hypothesis runs without its per-example wall-clock deadline (200 ms by default, which a
busy 2-core machine exceeds: no timed assertions in tests) and with examples derived from
each test's name (``derandomize``: the same examples on every run).

Session fixtures for what several test files compute alike: ``default_ros_run`` (one
ros-mode run of the default scenario), ``reference_table`` (the small sweep run by run) and
``reliability_n6_log`` (the lockstep run of reliability_n6.yaml).
"""
import os

import pytest
from hypothesis import settings

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
# 0..101 is valid; spread parallel runs (and CI next to a developer) by pid, unless
# FF_TEST_DOMAIN gives each concurrent run on one machine a domain of its own.
os.environ["ROS_DOMAIN_ID"] = os.environ.get("FF_TEST_DOMAIN") or str(1 + os.getpid() % 100)

settings.register_profile("formation_follower", deadline=None, derandomize=True,
                          database=None)
settings.load_profile("formation_follower")


#: Simulated seconds of the shared ros-mode run of the default scenario (the mixing law).
DEFAULT_ROS_DURATION = 10.0


@pytest.fixture(scope="session")
def default_ros_run(tmp_path_factory):
    """The output folder of ``formation-sim --mode ros`` on the default scenario for
    :data:`DEFAULT_ROS_DURATION` s: one run for test_formation_sim (the files, the bag,
    the metrics) and test_closed_loop (its mixing-law trajectories against lockstep)."""
    from formation_follower.paths import config_dir
    from formation_follower.tools import formation_sim

    d = tmp_path_factory.mktemp("default_ros")
    rc = formation_sim.main([str(config_dir() / "scenarios" / "default.yaml"), "--out", str(d),
                             "--mode", "ros", "--set", f"duration={DEFAULT_ROS_DURATION:g}",
                             "--domain-id", os.environ["ROS_DOMAIN_ID"]])
    assert rc == 0
    return d


@pytest.fixture(scope="session")
def reference_table(tmp_path_factory):
    """The small sweep's metrics run by run (test/sweep_reference.py), for every sweep test."""
    from sweep_reference import reference_rows

    return reference_rows(tmp_path_factory.mktemp("sweep_reference"))


@pytest.fixture(scope="session")
def reliability_n6_log():
    """The lockstep run of config/scenarios/reliability_n6.yaml as shipped (test_reliability,
    test_collision_avoidance)."""
    from formation_follower.paths import config_dir
    from formation_follower.runners.lockstep import LockstepSim
    from formation_follower.sim.scenario.load import load_scenario
    from formation_follower.sim.scenario.world import build_world

    sc = load_scenario(config_dir() / "scenarios" / "reliability_n6.yaml")
    return LockstepSim(build_world(sc)).run()
