"""A node that publishes /clock every 10 ms of wall time, started and stopped by run_node as every node is.

    python ticker_node.py

Its shutdown line (``shutdown: flush ... s, ...``) is what test_shutdown reads: it is the
project's way out (quad_msgs_bridge.runtime.run_node), only the node is this small one.
"""

from __future__ import annotations

import sys

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg

from quad_msgs_bridge import contract
from quad_msgs_bridge.runtime import run_node


class Ticker(Node):
    def __init__(self) -> None:
        super().__init__("ticker")
        self.pub = self.create_publisher(ClockMsg, "/clock", contract.PUBLISHED)
        self.ticks = 0
        self.create_timer(0.01, self.tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info("ticking")

    def tick(self) -> None:
        self.ticks += 1
        msg = ClockMsg()
        msg.clock.sec, msg.clock.nanosec = divmod(self.ticks * 10_000_000, 1_000_000_000)
        self.pub.publish(msg)


if __name__ == "__main__":
    sys.exit(run_node(Ticker))
