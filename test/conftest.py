"""Test-wide ROS environment: loopback discovery and a DDS domain of this run's own."""

from __future__ import annotations

import os

# Before any rclpy import: rmw reads these at init.
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.pop("ROS_LOCALHOST_ONLY", None)
# The project's Fast DDS profile (short discovery leases), as every quadsim process loads it.
from rosfixtures import own_domain, ros, sim_env  # noqa: F401 - fixtures for every test
from rosharness import fresh_domain

from quad_msgs_bridge.runtime import localhost_default

localhost_default()
# A domain no parallel run holds (tests that start graphs take a fresh one each).
fresh_domain()
