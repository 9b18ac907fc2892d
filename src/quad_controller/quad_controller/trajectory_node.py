"""trajectory_node: plays a position reference on sim time, one command/trajectory point per /clock.

The setpoint node grown up (RotorS's ``command/trajectory``): each point carries the stamp of
the clock message it answers, so in lockstep the position loop waits for the point of exactly
the step it is closing. The reference is a mission scenario's trajectory, or a RotorS waypoint
file (``waypoints``, as steps or smoothed at ``smooth_speed``); ``offset`` moves it (a place in
a formation). At start-up it is checked against the vehicle and the position loop's limits.
"""

from __future__ import annotations

import math

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.context import Context
from rosgraph_msgs.msg import Clock

from quad_msgs_bridge import contract, conversions
from quad_msgs_bridge.errors import ConfigError
from quad_msgs_bridge.intra import ComposableNode
from quad_msgs_bridge.paths import default_vehicle, resolve
from quad_msgs_bridge.runtime import run_node
from quad_msgs_bridge.vehicle import load_vehicle

from .mission import check_feasible, load_mission
from .position_gains import load_position_gains
from .reference import ReferencePoint, parse_offset


class TrajectoryNode(ComposableNode):
    def __init__(self, *, context: Context | None = None, cli_args: list[str] | None = None) -> None:
        super().__init__("trajectory_node", context=context, cli_args=cli_args)
        declare: dict[str, tuple[object, str]] = {
            "scenario": ("circle", "mission scenario in config/scenarios/ or a path (its trajectory)"),
            "waypoints": ("", "a RotorS waypoint file (wait_time x y z yaw_deg per line); replaces the scenario's"),
            "smooth_speed": (0.0, "m/s: fly the waypoints as a minimum-snap path at this average speed; 0 = steps"),
            "time_offset": (0.0, "s added to sim time"),
            "offset": ([0.0, 0.0, 0.0], "[x, y, z] m added to every point (a place in a formation)"),
            "params_file": ("", "vehicle file the reference is checked against; empty = the Hummingbird"),
            "position_gains_file": ("", "position gains whose limits the reference must keep; empty = position.yaml"),
        }
        for name, (default, text) in declare.items():
            self.declare_parameter(name, default, ParameterDescriptor(description=text))
        p = self.get_parameter
        waypoints = str(p("waypoints").value)
        smooth = float(p("smooth_speed").value)
        if not (math.isfinite(smooth) and smooth >= 0.0):
            raise ConfigError(f"smooth_speed: expected a speed >= 0 m/s (0 = steps), got {smooth!r}")
        scenario = str(p("scenario").value)
        mission = load_mission(
            scenario=resolve("scenarios", scenario) if scenario and not waypoints else None,
            waypoints=waypoints or None,
            smooth_speed=smooth or None,
        )
        assert mission.reference is not None  # load_mission gives missions only
        self.reference = mission.reference
        self.offset = parse_offset(p("offset").value)
        check_feasible(
            self.reference,
            duration=mission.duration,
            vehicle=load_vehicle(str(p("params_file").value) or default_vehicle()),
            gains=load_position_gains(resolve("controller", str(p("position_gains_file").value) or "position")),
            where=mission.source,
        )
        self.offset_ns = round(float(p("time_offset").value) * 1e9)
        self._held = (math.inf, -math.inf)  # the sim times over which _point holds (none yet)
        self._point: ReferencePoint | None = None
        self.pub = self.create_publisher(
            contract.TRAJECTORY.msg_type, contract.TRAJECTORY.name, contract.TRAJECTORY.publisher_qos
        )
        self.create_subscription(contract.CLOCK.msg_type, contract.CLOCK.name, self._on_clock, contract.CLOCK.qos)
        self.get_logger().info(f"playing the reference of {mission.name!r} for {mission.duration:g} s")

    def _on_clock(self, msg: Clock) -> None:
        stamp_ns = conversions.stamp_to_ns(msg.clock)
        t = (stamp_ns + self.offset_ns) * 1e-9
        point = self._point
        if point is None or not self._held[0] <= t < self._held[1]:
            # Waypoints hold each point for many steps: evaluated again only when it changes.
            point = self.reference.at(max(t, 0.0))
            if self.offset != (0.0, 0.0, 0.0):
                point = point.shifted(self.offset)
            self._point = point
            self._held = self.reference.held_over(t)
        self.pub.publish(
            conversions.trajectory_msg(
                stamp_ns=stamp_ns,
                position=point.position,
                velocity=point.velocity,
                acceleration=point.acceleration,
                yaw=point.yaw,
                yaw_rate=point.yaw_rate,
            )
        )


def main(args: list[str] | None = None) -> int:
    return run_node(TrajectoryNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
