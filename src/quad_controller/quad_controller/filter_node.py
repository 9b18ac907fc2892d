"""filter_node: the paper's complementary filter, imu/data_raw -> imu/data.

Answers every raw sample with one filtered sample of the same stamp. A re-sent
sample (same stamp, lockstep) gets the same answer again without a second
filter update, so re-sends never change the estimate.

With ``acceleration_compensation:=odom`` it also reads ``odom`` and waits for the
odometry of the sample's stamp: the step-to-step change of its world velocity is
the vehicle's acceleration, which the filter takes out of the specific force
(complementary.py). The default, ``none``, is the paper's filter.
"""

from __future__ import annotations

import enum

from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.context import Context
from sensor_msgs.msg import Imu

from quad_msgs_bridge import contract, conversions
from quad_msgs_bridge.errors import ConfigError, MessageError
from quad_msgs_bridge.intra import ComposableNode
from quad_msgs_bridge.paths import resolve
from quad_msgs_bridge.runtime import RateLimitedLog, run_node

from .complementary import Attitude, ComplementaryFilter
from .gains import load_gains


class Compensation(enum.Enum):
    NONE = "none"  # the paper's filter: the accelerometer is read as gravity
    ODOM = "odom"  # the vehicle's acceleration, from odom's velocity, is taken out first


class FilterNode(ComposableNode):
    def __init__(self, *, context: Context | None = None, cli_args: list[str] | None = None) -> None:
        super().__init__("filter_node", context=context, cli_args=cli_args)
        self.declare_parameter(
            "gains_file", "", ParameterDescriptor(description="controller file; empty = config/controller/pid.yaml")
        )
        self.declare_parameter(
            "time_constant", -1.0, ParameterDescriptor(description="blend time constant, s; < 0 = from gains_file")
        )
        self.declare_parameter(
            "acceleration_compensation",
            "none",
            ParameterDescriptor(description="none (the paper's filter) or odom (take odom's acceleration out first)"),
        )
        gains = load_gains(resolve("controller", str(self.get_parameter("gains_file").value) or "pid"))
        try:
            self.compensation = Compensation(str(self.get_parameter("acceleration_compensation").value))
        except ValueError:
            allowed = ", ".join(c.value for c in Compensation)
            raise ConfigError(
                f"acceleration_compensation: unknown {self.get_parameter('acceleration_compensation').value!r} "
                f"(allowed: {allowed})"
            ) from None
        tau = float(self.get_parameter("time_constant").value)
        self.filter = ComplementaryFilter(time_constant=gains.filter_time_constant if tau < 0 else tau)
        self.log = RateLimitedLog(self)
        self.last_ns: int | None = None
        self.last_out: Imu | None = None
        self.pub = self.create_publisher(contract.IMU.msg_type, contract.IMU.name, contract.IMU.publisher_qos)
        # Chosen once: the paper's filter answers each sample at once, the compensated one waits for odom.
        on_imu = self._on_imu if self.compensation is Compensation.NONE else self._on_imu_compensated
        self.create_subscription(contract.IMU_RAW.msg_type, contract.IMU_RAW.name, on_imu, contract.IMU_RAW.qos)
        # Compensated: the raw sample waiting for its odometry, and the velocity of the last two stamps.
        self._pending: tuple[conversions.ImuValues, str] | None = None
        self._velocity: tuple[int, tuple[float, float, float]] | None = None  # the newest odom
        self._previous_velocity: tuple[int, tuple[float, float, float]] | None = None
        if self.compensation is Compensation.ODOM:
            self.create_subscription(contract.ODOM.msg_type, contract.ODOM.name, self._on_odom, contract.ODOM.qos)
        self.get_logger().info(
            f"complementary filter, time constant {self.filter.time_constant:g} s, "
            f"acceleration compensation {self.compensation.value}"
        )

    def _on_imu(self, msg: Imu) -> None:
        raw = self._new_sample(msg)
        if raw is not None:
            dt = 0.0 if self.last_ns is None else (raw.stamp_ns - self.last_ns) * 1e-9
            attitude = self.filter.update(raw.angular_velocity, raw.linear_acceleration, dt)
            self._publish(raw, msg.header.frame_id or contract.IMU_FRAME, attitude)

    def _on_imu_compensated(self, msg: Imu) -> None:
        raw = self._new_sample(msg)
        if raw is not None:
            self._pending = (raw, msg.header.frame_id or contract.IMU_FRAME)
            self._try_compensated()

    def _new_sample(self, msg: Imu) -> conversions.ImuValues | None:
        """The sample's values if it is a new one; a re-sent one is answered again here, a bad one logged."""
        try:
            raw = conversions.imu_values(msg)
        except MessageError as exc:
            self.log.warn("bad-imu", f"imu sample rejected: {exc}")
            return None
        if self.last_ns is not None and raw.stamp_ns <= self.last_ns:
            if raw.stamp_ns == self.last_ns and self.last_out is not None:
                self.pub.publish(self.last_out)
            return None
        return raw

    def _on_odom(self, msg: Odometry) -> None:
        try:
            stamp_ns, velocity = conversions.odometry_velocity(msg)
        except MessageError as exc:
            self.log.warn("bad-odom", f"odom rejected: {exc}")
            return
        newest = self._velocity
        if newest is not None:
            if stamp_ns <= newest[0]:
                return  # a re-send, or out of order
            if newest[0] == self.last_ns:
                self._previous_velocity = newest
        self._velocity = (stamp_ns, velocity)
        self._try_compensated()

    def _try_compensated(self) -> None:
        pending, newest = self._pending, self._velocity
        if pending is None or newest is None or newest[0] != pending[0].stamp_ns:
            return
        self._pending = None
        previous = self._previous_velocity
        acceleration = None
        if previous is not None and previous[0] == self.last_ns and newest[0] > previous[0]:
            dt = (newest[0] - previous[0]) * 1e-9
            (vx, vy, vz), (ux, uy, uz) = newest[1], previous[1]
            acceleration = ((vx - ux) / dt, (vy - uy) / dt, (vz - uz) / dt)
        raw, frame_id = pending
        dt = 0.0 if self.last_ns is None else (raw.stamp_ns - self.last_ns) * 1e-9
        if acceleration is None:  # the first sample: nothing to take out yet
            attitude = self.filter.update(raw.angular_velocity, raw.linear_acceleration, dt)
        else:
            attitude = self.filter.update(
                raw.angular_velocity, raw.linear_acceleration, dt, world_acceleration=acceleration
            )
        self._publish(raw, frame_id, attitude)

    def _publish(self, raw: conversions.ImuValues, frame_id: str, attitude: Attitude) -> None:
        out = conversions.imu_msg(
            stamp_ns=raw.stamp_ns,
            angular_velocity=raw.angular_velocity,
            linear_acceleration=raw.linear_acceleration,
            orientation=attitude.quaternion(),
            frame_id=frame_id,
        )
        self.last_ns, self.last_out = raw.stamp_ns, out
        self.pub.publish(out)


def main(args: list[str] | None = None) -> int:
    return run_node(FilterNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
