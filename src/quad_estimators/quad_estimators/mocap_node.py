"""mocap_node: a motion-capture system, the reference estimator: odom in, ``mocap/pose`` out at a fixed rate.

It publishes the ground truth's pose, plus seeded Gaussian noise, on the steps of a ``rate``
Hz schedule (the camera's rule, quad_msgs_bridge.frame_steps), as
geometry_msgs/PoseWithCovarianceStamped in ``odom`` with the noise's covariance. It is what a
Vicon or OptiTrack gives a real vehicle, and the test double of the estimator interface: a
vision estimator publishes the same message on the same schedule, so fusion_node and
``fly --position-source`` treat both alike, and a test of the loop needs no rendering.

Noise draws come from numpy's default_rng(``seed``), three normals per published pose, in
step order: a run is reproducible, and re-sent steps draw nothing.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.context import Context

from quad_msgs_bridge import contract, conversions
from quad_msgs_bridge.errors import ConfigError, MessageError
from quad_msgs_bridge.frame_steps import FrameSteps
from quad_msgs_bridge.intra import ComposableNode
from quad_msgs_bridge.runtime import RateLimitedLog, run_node

POSE_TOPIC = "mocap/pose"
UNKNOWN_ROTATION = 1e-6  # rad^2: the orientation is the truth's, its variance a token


def mocap_pose(
    stamp_ns: int, position: np.ndarray, orientation: tuple[float, ...], sigma: float
) -> PoseWithCovarianceStamped:
    msg = PoseWithCovarianceStamped()
    msg.header.stamp = conversions.ns_to_stamp(stamp_ns)
    msg.header.frame_id = contract.WORLD_FRAME
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    p.x, p.y, p.z = (float(v) for v in position)
    q.x, q.y, q.z, q.w = (float(v) for v in orientation)
    cov = np.diag([sigma**2] * 3 + [UNKNOWN_ROTATION] * 3)
    msg.pose.covariance = [float(v) for v in cov.ravel()]
    return msg


class MocapNode(ComposableNode):
    def __init__(self, *, context: Context | None = None, cli_args: list[str] | None = None) -> None:
        super().__init__("mocap_node", context=context, cli_args=cli_args)
        declare: dict[str, tuple[object, str]] = {
            "rate": (30.0, "Hz: poses per second, on the camera's schedule rule"),
            "sensor_rate": (500.0, "Hz: the simulator's sensor step"),
            "position_noise": (0.005, "m: standard deviation of each position axis; 0 = exact"),
            "seed": (0, "seed of the noise"),
        }
        for name, (default, text) in declare.items():
            self.declare_parameter(name, default, ParameterDescriptor(description=text))
        p = self.get_parameter
        sensor_rate = float(p("sensor_rate").value)
        if not sensor_rate > 0.0:
            raise ConfigError(f"sensor_rate must be > 0 Hz, got {sensor_rate:g}")
        try:
            self.steps = FrameSteps(float(p("rate").value), round(1e9 / sensor_rate))
        except ConfigError as exc:
            raise ConfigError(f"rate: {exc}") from None
        self.sigma = float(p("position_noise").value)
        if not self.sigma >= 0.0:
            raise ConfigError(f"position_noise must be >= 0 m, got {self.sigma:g}")
        self.rng = np.random.default_rng(int(p("seed").value))
        self.log = RateLimitedLog(self)
        self.next = 0  # the next pose of the schedule
        self.last: tuple[int, PoseWithCovarianceStamped] | None = None
        self.pub = self.create_publisher(PoseWithCovarianceStamped, POSE_TOPIC, contract.PUBLISHED)
        self.create_subscription(contract.ODOM.msg_type, contract.ODOM.name, self._on_odom, contract.ODOM.qos)
        self.get_logger().info(
            f"motion capture at {float(p('rate').value):g} Hz, {self.sigma * 1000:g} mm per axis -> "
            f"{self.resolve_topic_name(POSE_TOPIC)}"
        )

    def _on_odom(self, msg: Odometry) -> None:
        try:
            odom = conversions.odometry_values(msg)
        except MessageError as exc:
            self.log.warn("bad-odom", f"odom rejected: {exc}")
            return
        if self.last is not None and odom.stamp_ns == self.last[0]:
            self.pub.publish(self.last[1])  # a re-sent step: the same answer
            return
        while self.steps.stamp_of(self.next) < odom.stamp_ns:
            self.next += 1  # started late, or a step never came: those poses are gone
        if self.steps.stamp_of(self.next) != odom.stamp_ns:
            return
        self.next += 1
        noise = self.rng.normal(0.0, self.sigma, 3) if self.sigma > 0.0 else np.zeros(3)
        out = mocap_pose(odom.stamp_ns, np.array(odom.position) + noise, odom.orientation, max(self.sigma, 1e-4))
        self.last = (odom.stamp_ns, out)
        self.pub.publish(out)


def main(args: list[str] | None = None) -> int:
    return run_node(MocapNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
