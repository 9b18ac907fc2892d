"""filter_node: the paper's complementary filter, imu/data_raw -> imu/data.

Answers every raw sample with one filtered sample of the same stamp. A re-sent
sample (same stamp, lockstep) gets the same answer again without a second
filter update, so re-sends never change the estimate.
"""

from __future__ import annotations

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.context import Context
from sensor_msgs.msg import Imu

from quad_msgs_bridge import contract, conversions
from quad_msgs_bridge.errors import MessageError
from quad_msgs_bridge.intra import ComposableNode
from quad_msgs_bridge.paths import resolve
from quad_msgs_bridge.runtime import RateLimitedLog, run_node

from .complementary import ComplementaryFilter
from .gains import load_gains


class FilterNode(ComposableNode):
    def __init__(self, *, context: Context | None = None, cli_args: list[str] | None = None) -> None:
        super().__init__("filter_node", context=context, cli_args=cli_args)
        self.declare_parameter(
            "gains_file", "", ParameterDescriptor(description="controller file; empty = config/controller/pid.yaml")
        )
        self.declare_parameter(
            "time_constant", -1.0, ParameterDescriptor(description="blend time constant, s; < 0 = from gains_file")
        )
        gains = load_gains(resolve("controller", str(self.get_parameter("gains_file").value) or "pid"))
        tau = float(self.get_parameter("time_constant").value)
        self.filter = ComplementaryFilter(time_constant=gains.filter_time_constant if tau < 0 else tau)
        self.log = RateLimitedLog(self)
        self.last_ns: int | None = None
        self.last_out: Imu | None = None
        self.pub = self.create_publisher(contract.IMU.msg_type, contract.IMU.name, contract.IMU.publisher_qos)
        self.create_subscription(contract.IMU_RAW.msg_type, contract.IMU_RAW.name, self._on_imu, contract.IMU_RAW.qos)
        self.get_logger().info(f"complementary filter, time constant {self.filter.time_constant:g} s")

    def _on_imu(self, msg: Imu) -> None:
        try:
            raw = conversions.imu_values(msg)
        except MessageError as exc:
            self.log.warn("bad-imu", f"imu sample rejected: {exc}")
            return
        if self.last_ns is not None and raw.stamp_ns <= self.last_ns:
            if raw.stamp_ns == self.last_ns and self.last_out is not None:
                self.pub.publish(self.last_out)
            return
        dt = 0.0 if self.last_ns is None else (raw.stamp_ns - self.last_ns) * 1e-9
        attitude = self.filter.update(raw.angular_velocity, raw.linear_acceleration, dt)
        out = conversions.imu_msg(
            stamp_ns=raw.stamp_ns,
            angular_velocity=raw.angular_velocity,
            linear_acceleration=raw.linear_acceleration,
            orientation=attitude.quaternion(),
            frame_id=msg.header.frame_id or contract.IMU_FRAME,
        )
        self.last_ns, self.last_out = raw.stamp_ns, out
        self.pub.publish(out)


def main(args: list[str] | None = None) -> int:
    return run_node(FilterNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
