"""Test isolation: every test process talks DDS on its own domain, on localhost only."""
import os

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
# 0..101 is valid; spread parallel runs (and CI next to a developer) by pid.
os.environ["ROS_DOMAIN_ID"] = str(1 + os.getpid() % 100)
