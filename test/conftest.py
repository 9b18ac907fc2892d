"""Test-wide ROS environment (loopback discovery, a DDS domain of this run's own) and shared fixtures."""

from __future__ import annotations

import os
import signal
import sys

# A non-interactive shell starts background jobs with SIGINT ignored, and a process that starts
# ignoring it passes that on to every child: the tests that send SIGINT to a quadsim process
# would then test nothing (issue 21 item 3). Said plainly, and undone for this run.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:  # an int 1 when inherited, not the enum
    print(
        "test/conftest.py: SIGINT was ignored in this test process (started from a non-interactive "
        "background shell?); restored, so that the processes the tests start react to it",
        file=sys.stderr,
    )
    signal.signal(signal.SIGINT, signal.default_int_handler)

# Before any rclpy import: rmw reads these at init.
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.pop("ROS_LOCALHOST_ONLY", None)
import pytest
from rosfixtures import context, own_domain, ros, sim_env  # noqa: F401 - fixtures for every test
from rosharness import fresh_domain

from quad_controller.gains import ControllerGains, default_gains_path, load_gains
from quad_msgs_bridge.paths import default_vehicle
from quad_msgs_bridge.runtime import localhost_default
from quad_msgs_bridge.vehicle import VehicleParams, load_vehicle

# The project's Fast DDS profile (short discovery leases), as every quadsim process loads it.
localhost_default()
# A domain no parallel run holds (tests that start graphs take a fresh one each).
fresh_domain()


# The bundled vehicle and gains, loaded once: both records are frozen, so tests share them.
@pytest.fixture(scope="session")
def params() -> VehicleParams:
    return load_vehicle(default_vehicle())


@pytest.fixture(scope="session")
def gains() -> ControllerGains:
    return load_gains(default_gains_path())
