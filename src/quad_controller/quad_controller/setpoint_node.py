"""setpoint_node: plays a scenario file on sim time, one setpoint per /clock tick.

Each setpoint carries the stamp of the clock message it answers, so in lockstep
the controller can wait for the setpoint of exactly the step it is closing.
"""

from __future__ import annotations

import math

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.context import Context
from rosgraph_msgs.msg import Clock

from quad_msgs_bridge import contract, conversions
from quad_msgs_bridge.intra import ComposableNode
from quad_msgs_bridge.paths import resolve
from quad_msgs_bridge.rotations import euler_to_quaternion
from quad_msgs_bridge.runtime import run_node

from .reference import parse_offset
from .scenario import load_scenario


class SetpointNode(ComposableNode):
    def __init__(self, *, context: Context | None = None, cli_args: list[str] | None = None) -> None:
        super().__init__("setpoint_node", context=context, cli_args=cli_args)
        self.declare_parameter(
            "scenario", "paper", ParameterDescriptor(description="scenario name in config/scenarios/ or a path")
        )
        self.declare_parameter("time_offset", 0.0, ParameterDescriptor(description="s added to sim time"))
        self.declare_parameter(
            "offset",
            [0.0, 0.0, 0.0],
            ParameterDescriptor(description="[x, y, z] m added to the setpoint position (e.g. a place in a swarm)"),
        )
        self.scenario = load_scenario(resolve("scenarios", str(self.get_parameter("scenario").value)))
        self.offset_ns = round(float(self.get_parameter("time_offset").value) * 1e9)
        self.offset = parse_offset(self.get_parameter("offset").value)
        self._held = (math.inf, -math.inf)  # the sim times over which _setpoint holds (none yet)
        self._setpoint: tuple[float, tuple[float, float, float, float]] = (0.0, (0.0, 0.0, 0.0, 1.0))
        self.pub = self.create_publisher(
            contract.SETPOINT.msg_type, contract.SETPOINT.name, contract.SETPOINT.publisher_qos
        )
        self.create_subscription(contract.CLOCK.msg_type, contract.CLOCK.name, self._on_clock, contract.CLOCK.qos)
        self.get_logger().info(f"playing scenario {self.scenario.name!r}")

    def _on_clock(self, msg: Clock) -> None:
        stamp_ns = conversions.stamp_to_ns(msg.clock)
        t = (stamp_ns + self.offset_ns) * 1e-9
        if not self._held[0] <= t < self._held[1]:
            # A scenario holds each setpoint for many steps: evaluated again only when it changes.
            sp = self.scenario.setpoint_at(t)
            self._setpoint = (sp.z + self.offset[2], euler_to_quaternion(sp.roll, sp.pitch, sp.yaw))
            self._held = self.scenario.held_over(t)
        altitude, orientation = self._setpoint
        self.pub.publish(
            conversions.setpoint_msg(
                stamp_ns=stamp_ns, altitude=altitude, orientation=orientation, x=self.offset[0], y=self.offset[1]
            )
        )


def main(args: list[str] | None = None) -> int:
    return run_node(SetpointNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
