"""fusion_node: the IMU and a vision estimate in, ``estimate/odom`` out at every step (position_fusion.py).

For each filtered IMU sample (``imu/data``: the complementary filter's attitude and the
specific force) it predicts the position and velocity, applies every estimate that has come
for that stamp or earlier (an older one rolls the filter back and forward again), and
publishes ``estimate/odom`` stamped with the sample: the fused position and velocity, the
filter's attitude. The position loop closes on it (``fly --position-source``).

Lockstep: with ``camera_rate`` set, the node knows from the camera's schedule
(quad_msgs_bridge.frame_steps: frame k on the step nearest k / rate) which
frames exist by each step, and with ``wait_for_estimate`` it holds a step's answer until the
estimate of every frame published by then has come: the run is then as deterministic as any
other, whatever the estimator's speed. ``frame_delay_steps`` is how many steps after its own a
frame is published. An estimator answers every frame; a message whose ``pose.covariance[0]``
is negative says "no fix" and is counted without being applied.
"""

from __future__ import annotations

import enum
import math
from typing import Any

import numpy as np
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.context import Context
from sensor_msgs.msg import Imu

from quad_msgs_bridge import contract, conversions
from quad_msgs_bridge.errors import ConfigError, MessageError
from quad_msgs_bridge.frame_steps import FrameSteps
from quad_msgs_bridge.intra import ComposableNode
from quad_msgs_bridge.paths import default_vehicle
from quad_msgs_bridge.runtime import RateLimitedLog, run_node
from quad_msgs_bridge.vehicle import load_vehicle

from .errors import ControllerError
from .position_fusion import GATE, PositionFusion


class EstimateType(enum.Enum):
    POSE_WITH_COVARIANCE = "pose_with_covariance"
    POSE = "pose"  # no covariance: estimate_sigma stands for it
    ODOMETRY = "odometry"


_MESSAGES: dict[EstimateType, Any] = {
    EstimateType.POSE_WITH_COVARIANCE: PoseWithCovarianceStamped,
    EstimateType.POSE: PoseStamped,
    EstimateType.ODOMETRY: Odometry,
}


def _rotation(q: tuple[float, float, float, float]) -> np.ndarray:
    x, y, z, w = q
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


class FusionNode(ComposableNode):
    def __init__(self, *, context: Context | None = None, cli_args: list[str] | None = None) -> None:
        super().__init__("fusion_node", context=context, cli_args=cli_args)
        declare: dict[str, tuple[Any, str]] = {
            "estimate_topic": ("fiducial/pose", "the estimator's topic"),
            "estimate_type": ("pose_with_covariance", "pose_with_covariance, pose or odometry"),
            "estimate_sigma": (0.05, "m: the position's standard deviation when the estimate carries none"),
            "camera_rate": (0.0, "Hz: the camera whose frames the estimator answers; 0 = do not wait"),
            "sensor_rate": (500.0, "Hz: the simulator's sensor step"),
            "frame_delay_steps": (0, "steps between a frame's own step and the step it is published on"),
            "wait_for_estimate": (True, "in lockstep, hold a step until the estimates of its frames have come"),
            "initial_position": ([0.0, 0.0, 0.0], "m: where the vehicle starts, in odom"),
            "initial_sigma": (0.1, "m: how well the start is known"),
            "accel_noise": (0.5, "m/s^2/sqrt(Hz): the acceleration the prediction allows for"),
            "gate": (GATE, "squared Mahalanobis distance above which an estimate is an outlier; 0 = no gate"),
            "params_file": ("", "vehicle parameter file (its gravity); empty = the bundled Hummingbird"),
        }
        for name, (default, text) in declare.items():
            self.declare_parameter(name, default, ParameterDescriptor(description=text))
        p = self.get_parameter
        try:
            self.estimate_type = EstimateType(str(p("estimate_type").value))
        except ValueError:
            allowed = ", ".join(e.value for e in EstimateType)
            raise ConfigError(f"estimate_type: unknown {p('estimate_type').value!r} (allowed: {allowed})") from None
        sigma = float(p("estimate_sigma").value)
        if not sigma > 0.0:
            raise ConfigError(f"estimate_sigma must be > 0 m, got {sigma:g}")
        self.default_covariance = np.eye(3) * sigma**2
        sensor_rate = float(p("sensor_rate").value)
        if not sensor_rate > 0.0:
            raise ConfigError(f"sensor_rate must be > 0 Hz, got {sensor_rate:g}")
        self.period_ns = round(1e9 / sensor_rate)
        camera_rate = float(p("camera_rate").value)
        self.delay = int(p("frame_delay_steps").value)
        if self.delay < 0:
            raise ConfigError(f"frame_delay_steps must be >= 0, got {self.delay}")
        try:
            self.schedule = FrameSteps(camera_rate, self.period_ns) if camera_rate > 0.0 else None
        except ConfigError as exc:
            raise ConfigError(f"camera_rate: {exc}") from None
        self.wait = bool(p("wait_for_estimate").value) and self.schedule is not None
        start = [float(v) for v in p("initial_position").value]
        if len(start) != 3:
            raise ConfigError(f"initial_position must be 3 numbers (x, y, z in m), got {start}")
        vehicle = load_vehicle(str(p("params_file").value) or default_vehicle())
        try:
            self.fusion = PositionFusion(
                initial_position=np.array(start),
                initial_sigma=float(p("initial_sigma").value),
                accel_noise=float(p("accel_noise").value),
                gravity=vehicle.gravity,
                gate=float(p("gate").value),
            )
        except ControllerError as exc:  # a bad setting, named
            raise ConfigError(str(exc)) from None
        self.log = RateLimitedLog(self)
        self.next_frame = 0
        self.answered: set[int] = set()  # frame stamps whose estimate has come
        self.early: dict[int, tuple[np.ndarray, np.ndarray] | None] = {}  # came before their IMU sample
        self.predicted_ns: int | None = None
        self.current: tuple[int, tuple[float, float, float, float], tuple[float, float, float]] | None = None
        self.last_ns: int | None = None
        self.last_out: Odometry | None = None
        topic = contract.ESTIMATE_ODOM
        self.pub = self.create_publisher(topic.msg_type, topic.name, topic.publisher_qos)
        self.create_subscription(contract.IMU.msg_type, contract.IMU.name, self._on_imu, contract.IMU.qos)
        self.estimate_topic = str(p("estimate_topic").value)
        self.create_subscription(
            _MESSAGES[self.estimate_type], self.estimate_topic, self._on_estimate, contract.CAMERA_QOS
        )
        self.get_logger().info(
            f"fusing imu/data with {self.estimate_topic} ({self.estimate_type.value}); "
            + (f"waiting for the frames of a {camera_rate:g} Hz camera" if self.wait else "not waiting")
        )

    # --- inputs -----------------------------------------------------------------------------

    def _on_imu(self, msg: Imu) -> None:
        try:
            imu = conversions.imu_values(msg)
        except MessageError as exc:
            self.log.warn("bad-imu", f"imu/data rejected: {exc}")
            return
        if self.predicted_ns is not None and imu.stamp_ns <= self.predicted_ns:
            if imu.stamp_ns == self.last_ns and self.last_out is not None:
                self.pub.publish(self.last_out)  # a re-sent step: the same answer
            return
        if imu.orientation is None:
            self.log.warn("no-attitude", "imu/data has no orientation: fusion_node needs the filter's (filter_node)")
            return
        self.fusion.predict(imu.stamp_ns, _rotation(imu.orientation), np.array(imu.linear_acceleration))
        self.predicted_ns = imu.stamp_ns
        for stamp in sorted(s for s in self.early if s <= imu.stamp_ns):
            self._apply(stamp, self.early.pop(stamp))
        self.current = (imu.stamp_ns, imu.orientation, imu.angular_velocity)
        self._try_publish()

    def _measurement(self, msg: Any) -> tuple[int, tuple[np.ndarray, np.ndarray] | None]:
        stamp = conversions.stamp_to_ns(msg.header.stamp)
        if self.estimate_type is EstimateType.POSE:
            pose, cov = msg.pose, None
        else:
            if conversions.is_no_fix(msg.pose.covariance):
                return stamp, None  # the estimator saw nothing in this frame
            pose, cov = msg.pose.pose, np.asarray(msg.pose.covariance, dtype=float).reshape(6, 6)
        z = np.array([pose.position.x, pose.position.y, pose.position.z])
        r = self.default_covariance if cov is None or not np.any(cov[:3, :3]) else cov[:3, :3]
        return stamp, (z, r)

    def _on_estimate(self, msg: Any) -> None:
        stamp, measured = self._measurement(msg)
        if stamp in self.answered:
            return  # a repeat
        self.answered.add(stamp)
        if self.predicted_ns is not None and stamp <= self.predicted_ns:
            self._apply(stamp, measured)
        else:
            self.early[stamp] = measured
        self._try_publish()

    def _apply(self, stamp: int, measured: tuple[np.ndarray, np.ndarray] | None) -> None:
        if measured is None:
            return
        try:
            used = self.fusion.measure(stamp, *measured)
        except ControllerError as exc:  # NaN, a bad covariance
            self.log.warn("bad-estimate", f"{self.estimate_topic} at {stamp} ns rejected: {exc}")
            return
        if not used:
            self.log.warn(
                "unused-estimate", f"{self.estimate_topic} at {stamp} ns not used: an outlier, off the steps or too old"
            )

    # --- output -----------------------------------------------------------------------------

    def _frames_answered(self, stamp_ns: int) -> bool:
        """Whether every frame published by the step ``stamp_ns`` has its estimate (consumed as it goes)."""
        assert self.schedule is not None
        step = stamp_ns // self.period_ns
        while self.schedule.step_of(self.next_frame) + self.delay <= step:
            frame_ns = self.schedule.stamp_of(self.next_frame)
            if frame_ns not in self.answered:
                return False
            self.answered.discard(frame_ns)
            self.next_frame += 1
        return True

    def _try_publish(self) -> None:
        current = self.current
        if current is None or current[0] == self.last_ns:
            return
        stamp, orientation, rates = current
        if self.wait and not self._frames_answered(stamp):
            return
        state = self.fusion.state()
        rotation = _rotation(orientation)
        out = conversions.odometry_msg(
            stamp_ns=stamp,
            position=state.position,
            orientation=orientation,
            linear_velocity=rotation.T @ state.velocity,  # the twist is in base_link, as odom's
            angular_velocity=rates,
        )
        pose_cov = np.zeros((6, 6))
        pose_cov[:3, :3] = state.covariance[:3, :3]
        pose_cov[3:, 3:] = -np.eye(3)  # the attitude is the filter's: no covariance for it here
        out.pose.covariance = pose_cov.ravel()
        twist_cov = np.zeros((6, 6))
        twist_cov[:3, :3] = rotation.T @ state.covariance[3:, 3:] @ rotation
        out.twist.covariance = twist_cov.ravel()
        self.last_ns, self.last_out = stamp, out
        self.pub.publish(out)


def main(args: list[str] | None = None) -> int:
    return run_node(FusionNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
