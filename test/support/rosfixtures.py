"""Fixtures shared by every test that starts ROS 2 things; test/conftest.py makes them visible.

None is autouse: the directories whose tests start graphs (integration/, the bag
tests) switch ``own_domain`` on for every test in their own conftest, and single
modules ask for it with ``pytest.mark.usefixtures``.
"""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest
import rclpy
from clisim import quadsim, running_sim
from rclpy.context import Context
from rosharness import RosHarness, fresh_domain, held_domain, wait_for


@pytest.fixture
def own_domain() -> int:
    return fresh_domain()


@pytest.fixture
def context() -> Iterator[Context]:
    """An rclpy context of its own in a fresh domain, for a node driven by hand; shut down after the test."""
    fresh_domain()
    ctx = Context()
    rclpy.init(args=[], context=ctx)
    try:
        yield ctx
    finally:
        rclpy.shutdown(context=ctx)


@pytest.fixture
def ros() -> Iterator[RosHarness]:
    """An rclpy context spun in a background thread, closed when the test ends, pass or fail."""
    harness = RosHarness()
    try:
        yield harness
    finally:
        harness.close()


@pytest.fixture(scope="module")
def sim_env(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, str]]:
    """A free-running sim_node (500 Hz) for a module, in a domain of its own; yields that environment."""
    with held_domain() as domain:
        yield from _run_sim({**os.environ, "ROS_DOMAIN_ID": str(domain)}, tmp_path_factory)


def _run_sim(env: dict[str, str], tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, str]]:
    log = tmp_path_factory.mktemp("sim") / "sim_node.log"
    with running_sim(log, env) as process:

        def up() -> bool:
            if process.poll() is not None:
                return True
            return "/odom" in quadsim("topic", "list", env=env).stdout and (
                "/sim_node" in quadsim("node", "list", env=env).stdout
            )

        wait_for(up, timeout=60, what="sim_node and its odom")
        assert process.poll() is None, log.read_text()
        yield env
