"""A reader of /clock that the lockstep flight never waits for: when a test must know the run is flying.

Best effort and volatile, so the simulator's outside-reader gate leaves it out (docs/topics-and-lockstep.md).
A fixed sleep after start-up is no such sign: on a loaded machine a flight held step 0 for its
recorder's match for more than 6 s.
"""

from __future__ import annotations

from rclpy.context import Context
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock


class ClockWatcher(Node):
    """The latest /clock heard (ns of sim time; -1 before the first)."""

    def __init__(self, context: Context) -> None:
        super().__init__("clock_watcher", context=context)
        self.latest_ns = -1
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)
        self.create_subscription(Clock, "/clock", self._heard, qos)

    def _heard(self, msg: Clock) -> None:
        self.latest_ns = max(self.latest_ns, msg.clock.sec * 1_000_000_000 + msg.clock.nanosec)
