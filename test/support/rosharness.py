"""Shared by the tests that start real ROS 2 processes (on sys.path via pytest's pythonpath).

Every test gets its own rclpy context and executor thread, and every process it
starts is stopped by pid when the test ends, pass or fail (Graph.__exit__).
"""

from __future__ import annotations

import itertools
import os
import threading
import time
from collections.abc import Callable

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node


class RosHarness:
    """An rclpy context spun in a background thread; nodes added here receive while the test waits."""

    def __init__(self) -> None:
        self.context = Context()
        rclpy.init(args=[], context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set() and self.context.ok():
            with self._lock:
                self.executor.spin_once(timeout_sec=0.02)

    def add(self, factory: Callable[[Context], Node]) -> Node:
        node = factory(self.context)
        with self._lock:
            self.executor.add_node(node)
        return node

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5)
        for node in list(self.executor.get_nodes()):
            self.executor.remove_node(node)
            node.destroy_node()
        rclpy.shutdown(context=self.context)


def wait_for(predicate: Callable[[], bool], *, timeout: float, what: str, poll: float = 0.05) -> None:
    """Bounded wait; the bound is a hang guard, not a performance claim."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")
        time.sleep(poll)


_domains = itertools.count()


def fresh_domain() -> int:
    """Move this process (and what it starts from now on) to a DDS domain no earlier test used.

    A process killed with SIGKILL stays in the discovery data of its domain until
    its lease runs out (seconds), and its readers still count as subscribers;
    a new domain per test keeps such ghosts from the tests that follow. The base
    derives from the pid so that parallel runs of the suite do not meet.
    """
    base = 1 + (os.getpid() * 37) % 100
    domain = 1 + (base + next(_domains)) % 100  # 1..100: within the default port mapping
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    return domain
