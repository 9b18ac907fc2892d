"""Test-wide ROS environment: loopback discovery and a domain of this run's own."""

from __future__ import annotations

import os

# Before any rclpy import: rmw reads these at init. A domain derived from the pid
# keeps parallel test runs (and a user's own graph on domain 0) from meeting.
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.pop("ROS_LOCALHOST_ONLY", None)
# The project's Fast DDS profile (short discovery leases), as every quadsim process loads it.
from quad_msgs_bridge.runtime import localhost_default

localhost_default()
os.environ["ROS_DOMAIN_ID"] = str(os.environ.get("QUADSIM_TEST_DOMAIN_ID") or 30 + os.getpid() % 60)
