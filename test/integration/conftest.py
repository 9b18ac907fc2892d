"""Fixtures for tests that start real ROS 2 processes.

Every test gets its own rclpy context and executor thread, and every process it
starts is stopped by pid when the test ends, pass or fail (Graph.__exit__).
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from rosharness import RosHarness, fresh_domain


@pytest.fixture
def ros() -> Iterator[RosHarness]:
    harness = RosHarness()
    try:
        yield harness
    finally:
        harness.close()


@pytest.fixture(autouse=True)
def own_domain() -> int:
    return fresh_domain()
