"""Test isolation: every test process talks DDS on its own domain, on localhost only.

Hypothesis runs without its per-example wall-clock deadline (200 ms by default, which a
busy 2-core machine exceeds: no timed assertions in tests) and with examples derived from
each test's name (``derandomize``: the same examples on every run).
"""
import os

from hypothesis import settings

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
# 0..101 is valid; spread parallel runs (and CI next to a developer) by pid.
os.environ["ROS_DOMAIN_ID"] = str(1 + os.getpid() % 100)

settings.register_profile("formation_follower", deadline=None, derandomize=True,
                          database=None)
settings.load_profile("formation_follower")
