"""position_node: the outer loop, command/trajectory and the vehicle's state in, the paper's setpoint out.

For each state stamp t it waits (in lockstep) for the reference point stamped t and publishes
``setpoint`` stamped t: altitude and attitude for pid_node, x and y the reference's. A re-sent
state gets the same setpoint again without a second update. The state is ``odom`` by default;
``state_topic`` and ``state_type`` name another (a pose estimate: its velocity is then the
step-to-step change of its position).
"""

from __future__ import annotations

import enum
import math
from typing import Any

from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.context import Context
from rclpy.parameter import Parameter
from trajectory_msgs.msg import MultiDOFJointTrajectory

from quad_msgs_bridge import contract, conversions
from quad_msgs_bridge.errors import ConfigError, MessageError
from quad_msgs_bridge.intra import ComposableNode
from quad_msgs_bridge.paths import default_vehicle, resolve
from quad_msgs_bridge.rotations import euler_to_quaternion
from quad_msgs_bridge.runtime import RateLimitedLog, run_node
from quad_msgs_bridge.vehicle import load_vehicle

from .inputs import heading, position_state, thrust_axis
from .position import PositionController, PositionState
from .position_gains import LIVE, SECTION, check_gain, check_tilt, load_position_gains


class StateType(enum.Enum):
    ODOMETRY = "odometry"  # nav_msgs/Odometry: pose in odom, twist in base_link
    POSE = "pose"  # geometry_msgs/PoseStamped in odom
    POSE_WITH_COVARIANCE = "pose_with_covariance"  # geometry_msgs/PoseWithCovarianceStamped in odom


_STATE_MESSAGES: dict[StateType, Any] = {
    StateType.ODOMETRY: Odometry,
    StateType.POSE: PoseStamped,
    StateType.POSE_WITH_COVARIANCE: PoseWithCovarianceStamped,
}
_START_ONLY = ("params_file", "position_gains_file", "state_topic", "state_type", "wait_for_reference")


class PositionNode(ComposableNode):
    def __init__(self, *, context: Context | None = None, cli_args: list[str] | None = None) -> None:
        super().__init__("position_node", context=context, cli_args=cli_args)
        declare = {
            "params_file": ("", "vehicle parameter file; empty = the bundled Hummingbird"),
            "position_gains_file": ("", "position gains file; empty = config/controller/position.yaml"),
            "state_topic": (contract.ODOM.name, "the vehicle's state: odom (ground truth) or an estimate's topic"),
            "state_type": ("odometry", "the state topic's type: odometry, pose or pose_with_covariance"),
            "wait_for_reference": (True, "in lockstep, wait for the reference point stamped with the state's time"),
        }
        for name, (default, text) in declare.items():
            self.declare_parameter(name, default, ParameterDescriptor(description=text))
        p = self.get_parameter
        vehicle = load_vehicle(str(p("params_file").value) or default_vehicle())
        gains = load_position_gains(resolve("controller", str(p("position_gains_file").value) or "position"))
        try:
            self.state_type = StateType(str(p("state_type").value))
        except ValueError:
            allowed = ", ".join(s.value for s in StateType)
            raise ConfigError(f"state_type: unknown {p('state_type').value!r} (allowed: {allowed})") from None
        self.wait_for_reference = bool(p("wait_for_reference").value)
        self.controller = PositionController(gains, gravity=vehicle.gravity)
        for key in LIVE:
            value = getattr(gains, key)
            unit = "deg" if key == "max_tilt" else "see position.yaml"
            self.declare_parameter(
                f"{SECTION}.{key}",
                math.degrees(value) if key == "max_tilt" else float(value),
                ParameterDescriptor(description=f"position loop {key} ({unit}); >= 0"),
            )
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.log = RateLimitedLog(self)
        self.reference: conversions.TrajectoryValues | None = None
        self.state: tuple[int, PositionState] | None = None
        self._previous_pose: tuple[int, tuple[float, float, float]] | None = None
        self.last_ns: int | None = None
        self.last_msg: PoseStamped | None = None

        self.pub = self.create_publisher(
            contract.SETPOINT.msg_type, contract.SETPOINT.name, contract.SETPOINT.publisher_qos
        )
        self.create_subscription(
            contract.TRAJECTORY.msg_type, contract.TRAJECTORY.name, self._on_reference, contract.TRAJECTORY.qos
        )
        self.state_topic = str(p("state_topic").value)
        handler = self._on_odom if self.state_type is StateType.ODOMETRY else self._on_pose
        self.create_subscription(_STATE_MESSAGES[self.state_type], self.state_topic, handler, contract.ODOM.qos)
        self.get_logger().info(
            f"position loop on {self.state_topic} ({self.state_type.value}), kp={gains.kp:g} "
            f"vel_kp={gains.vel_kp:g} vel_ki={gains.vel_ki:g}, wait_for_reference={self.wait_for_reference}"
        )

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        changes: dict[str, float] = {}
        for param in params:
            section, _, key = param.name.partition(".")
            if section != SECTION or key not in LIVE:
                if param.name in _START_ONLY:
                    return SetParametersResult(successful=False, reason=f"{param.name} is read at start-up only")
                continue  # use_sim_time and other rclpy parameters
            try:
                value = check_gain(key, param.value)
                changes[key] = check_tilt(math.radians(value)) if key == "max_tilt" else value
                if key == "max_speed" and not value > 0.0:
                    raise ConfigError("position.max_speed must be > 0 m/s")
            except ConfigError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        if changes:
            self.controller.set_gains(self.controller.gains.with_values(**changes))
            self.get_logger().info(f"position gains now {changes}")
        return SetParametersResult(successful=True)

    def _on_reference(self, msg: MultiDOFJointTrajectory) -> None:
        try:
            self.reference = conversions.trajectory_values(msg)
        except MessageError as exc:
            self.log.warn("bad-reference", f"{contract.TRAJECTORY.name} rejected: {exc}")
            return
        self._try_step()

    def _on_odom(self, msg: Odometry) -> None:
        try:
            odom = conversions.odometry_values(msg)
        except MessageError as exc:
            self.log.warn("bad-state", f"{self.state_topic} rejected: {exc}")
            return
        state = position_state(position=odom.position, orientation=odom.orientation, body_velocity=odom.linear_velocity)
        self._on_state(odom.stamp_ns, state)

    def _on_pose(self, msg: PoseStamped | PoseWithCovarianceStamped) -> None:
        pose = msg.pose if isinstance(msg, PoseStamped) else msg.pose.pose
        p, q = pose.position, pose.orientation
        position, orientation = (p.x, p.y, p.z), (q.x, q.y, q.z, q.w)
        stamp_ns = conversions.stamp_to_ns(msg.header.stamp)
        if not all(map(math.isfinite, position + orientation)) or not any(orientation):
            self.log.warn("bad-state", f"{self.state_topic} rejected: NaN, Inf or an all-zero quaternion")
            return
        velocity = (0.0, 0.0, 0.0)
        previous = self._previous_pose
        if previous is not None and stamp_ns > previous[0]:
            dt = (stamp_ns - previous[0]) * 1e-9
            velocity = tuple((a - b) / dt for a, b in zip(position, previous[1], strict=True))
        if previous is None or stamp_ns > previous[0]:
            self._previous_pose = (stamp_ns, position)
        self._on_state(stamp_ns, PositionState(position, velocity, heading(orientation), thrust_axis(orientation)))

    def _on_state(self, stamp_ns: int, state: PositionState | None) -> None:
        if stamp_ns == self.last_ns and self.last_msg is not None:
            self.pub.publish(self.last_msg)  # the simulator re-sent this step: answer again
            return
        if state is None:
            self.log.warn("zero-quaternion", f"an orientation at {stamp_ns} ns is all zeros; no setpoint")
            return
        self.state = (stamp_ns, state)
        self._try_step()

    def _try_step(self) -> None:
        state, ref = self.state, self.reference
        if state is None or ref is None:
            return
        t, vehicle = state
        if self.last_ns is not None and t <= self.last_ns:
            return
        if self.wait_for_reference and ref.stamp_ns != t:
            return
        dt = 0.0 if self.last_ns is None else (t - self.last_ns) * 1e-9
        sp = self.controller.update(ref, vehicle, dt)  # the decoded point, as a ReferencePoint reads
        self.last_ns = t
        self.last_msg = conversions.setpoint_msg(
            stamp_ns=t,
            altitude=sp.z,
            orientation=euler_to_quaternion(sp.roll, sp.pitch, sp.yaw),
            x=ref.position[0],
            y=ref.position[1],
        )
        self.pub.publish(self.last_msg)


def main(args: list[str] | None = None) -> int:
    return run_node(PositionNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
