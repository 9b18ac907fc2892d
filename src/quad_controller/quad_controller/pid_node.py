"""pid_node: altitude and attitude PID, closing the loop over the topic contract.

Computes one command per state stamp: once it holds odom(t), imu/data(t) (unless
attitude comes from ground truth) and, in lockstep, setpoint(t), it publishes
command/motor_speed stamped t. A re-sent odom(t) gets the same command again.
"""

from __future__ import annotations

import enum
import math

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.context import Context
from rclpy.parameter import Parameter
from sensor_msgs.msg import Imu, JointState

from quad_msgs_bridge import contract, conversions
from quad_msgs_bridge.errors import ConfigError, MessageError
from quad_msgs_bridge.intra import ComposableNode
from quad_msgs_bridge.paths import default_vehicle, resolve
from quad_msgs_bridge.runtime import RateLimitedLog, run_node
from quad_msgs_bridge.vehicle import load_vehicle

from .controller import AltitudeAttitudeController, Setpoint
from .gains import load_gains
from .inputs import controller_input, setpoint_record


class AttitudeSource(enum.Enum):
    FILTER = "filter"  # imu/data orientation, as in the paper
    GROUND_TRUTH = "ground_truth"  # odom orientation and body rates


class PidNode(ComposableNode):
    def __init__(self, *, context: Context | None = None, cli_args: list[str] | None = None) -> None:
        super().__init__("pid_node", context=context, cli_args=cli_args)
        declare = {
            "params_file": ("", "vehicle parameter file; empty = the bundled Hummingbird"),
            "gains_file": ("", "controller gains file; empty = config/controller/pid.yaml"),
            "attitude_source": ("filter", "filter (imu/data) or ground_truth (odom)"),
            "wait_for_setpoint": (True, "in lockstep, wait for the setpoint stamped with the state's time"),
        }
        for name, (default, text) in declare.items():
            self.declare_parameter(name, default, ParameterDescriptor(description=text))
        p = self.get_parameter
        self.vehicle = load_vehicle(str(p("params_file").value) or default_vehicle())
        gains = load_gains(resolve("controller", str(p("gains_file").value) or "pid"))
        try:
            self.source = AttitudeSource(str(p("attitude_source").value))
        except ValueError:
            raise ConfigError(
                f"attitude_source: unknown {p('attitude_source').value!r} (allowed: filter, ground_truth)"
            ) from None
        self.wait_for_setpoint = bool(p("wait_for_setpoint").value)
        self.controller = AltitudeAttitudeController(self.vehicle, gains)
        # Gains are live parameters (`quadsim param set /pid_node roll.kp 30.0`): a
        # valid value takes effect at the next step, an invalid one is refused.
        self._pids = {
            "altitude": self.controller.altitude_pid,
            "roll": self.controller.roll_pid,
            "pitch": self.controller.pitch_pid,
            "yaw": self.controller.yaw_pid,
        }
        for axis, pid in self._pids.items():
            for term in ("kp", "ki", "kd"):
                self.declare_parameter(
                    f"{axis}.{term}",
                    float(getattr(pid, term)),
                    ParameterDescriptor(description=f"{axis} PID {term} (controller units, see pid.yaml); >= 0"),
                )
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.log = RateLimitedLog(self)
        self.imu: conversions.ImuValues | None = None
        self.odom: conversions.OdometryValues | None = None
        self.setpoint: conversions.SetpointValues | None = None
        self.last_ns: int | None = None
        self.last_msg: JointState | None = None
        self.names = list(self.vehicle.rotor_names)
        self._setpoint_key: tuple[float, tuple[float, ...]] | None = None
        self._setpoint = Setpoint(z=0.0, roll=0.0, pitch=0.0, yaw=0.0)

        self.pub = self.create_publisher(
            contract.MOTOR_COMMAND.msg_type, contract.MOTOR_COMMAND.name, contract.MOTOR_COMMAND.publisher_qos
        )
        self.create_subscription(contract.ODOM.msg_type, contract.ODOM.name, self._on_odom, contract.ODOM.qos)
        self.create_subscription(
            contract.SETPOINT.msg_type, contract.SETPOINT.name, self._on_setpoint, contract.SETPOINT.qos
        )
        if self.source is AttitudeSource.FILTER:
            self.create_subscription(contract.IMU.msg_type, contract.IMU.name, self._on_imu, contract.IMU.qos)
        self.get_logger().info(f"PID on {self.source.value} attitude, wait_for_setpoint={self.wait_for_setpoint}")

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        changes: dict[str, dict[str, float]] = {}
        for param in params:
            axis, _, term = param.name.partition(".")
            if axis not in self._pids or term not in ("kp", "ki", "kd"):
                if param.name in ("params_file", "gains_file", "attitude_source", "wait_for_setpoint"):
                    return SetParametersResult(successful=False, reason=f"{param.name} is read at start-up only")
                continue  # use_sim_time and other rclpy parameters
            value = param.value
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                return SetParametersResult(
                    successful=False, reason=f"{param.name} must be a finite number >= 0, got {value!r}"
                )
            changes.setdefault(axis, {})[term] = float(value)
        for axis, gains in changes.items():
            self._pids[axis].set_gains(**gains)
            self.get_logger().info(
                f"{axis} gains now kp={self._pids[axis].kp} ki={self._pids[axis].ki} kd={self._pids[axis].kd}"
            )
        return SetParametersResult(successful=True)

    def _on_odom(self, msg: Odometry) -> None:
        try:
            reading = conversions.odometry_values(msg)
        except MessageError as exc:
            self.log.warn("bad-odom", f"odom rejected: {exc}")
            return
        if reading.stamp_ns == self.last_ns and self.last_msg is not None:
            self.pub.publish(self.last_msg)  # the simulator re-sent this step: answer again
            return
        self.odom = reading
        self._try_step()

    def _on_imu(self, msg: Imu) -> None:
        try:
            self.imu = conversions.imu_values(msg)
        except MessageError as exc:
            self.log.warn("bad-imu", f"imu/data rejected: {exc}")
            return
        self._try_step()

    def _on_setpoint(self, msg: PoseStamped) -> None:
        try:
            self.setpoint = conversions.setpoint_values(msg)
        except MessageError as exc:
            self.log.warn("bad-setpoint", f"setpoint rejected: {exc}")
            return
        self._try_step()

    def _try_step(self) -> None:
        odom, sp = self.odom, self.setpoint
        if odom is None or sp is None:
            return
        t = odom.stamp_ns
        if self.last_ns is not None and t <= self.last_ns:
            return
        if self.wait_for_setpoint and sp.stamp_ns != t:
            return
        if self.source is AttitudeSource.FILTER:
            imu = self.imu
            if imu is None or imu.stamp_ns != t or imu.orientation is None:
                return
            attitude, rates = imu.orientation, imu.angular_velocity
        else:
            attitude, rates = odom.orientation, odom.angular_velocity
        state = controller_input(
            attitude=attitude,
            rates=rates,
            altitude=odom.position[2],
            orientation=odom.orientation,
            body_velocity=odom.linear_velocity,
        )
        if state is None:
            self.log.warn("zero-quaternion", f"an orientation at {t} ns is all zeros; no command")
            return
        setpoint = self._setpoint_record(sp)
        dt = 0.0 if self.last_ns is None else (t - self.last_ns) * 1e-9
        speeds = self.controller.command(setpoint, state, dt)
        if not all(map(math.isfinite, speeds)):
            self.log.warn("nan", f"controller produced {speeds}; not sent")
            return
        self.last_ns = t
        self.last_msg = conversions.speeds_msg(stamp_ns=t, names=self.names, speeds=speeds)
        self.pub.publish(self.last_msg)

    def _setpoint_record(self, sp: conversions.SetpointValues) -> Setpoint:
        """The controller's Setpoint; a scenario holds each value for many steps, so it is kept."""
        key = (sp.altitude, sp.orientation)
        if key != self._setpoint_key:
            self._setpoint = setpoint_record(sp.altitude, sp.orientation)
            self._setpoint_key = key
        return self._setpoint


def main(args: list[str] | None = None) -> int:
    return run_node(PidNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
