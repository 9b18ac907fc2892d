"""rgbd_odometry_node: the camera's colour and depth in, the vehicle's visual odometry out (rgbd_odometry.py).

Publishes nav_msgs/Odometry on ``vo/odom``: base_link in ``odom``, stamped with the frames'
stamp, anchored at ``initial_position`` (level, yaw 0: the vehicle's known start), the
covariance of rgbd_odometry.py; the twist is left zero (fusion_node and the position loop
take the velocity from elsewhere). Every frame pair gets an answer: one it cannot track gets
a message with ``pose.covariance[0] = -1``, "no fix" (fusion_node counts it and applies
nothing), so a reader in lockstep knows the frame has been seen.

A colour frame waits for the depth frame of its stamp (the simulator publishes both, and the
CameraInfo, with one stamp); K comes from camera_info. A re-sent frame gets the same answer.

Run it alone: ``quadsim run quad_estimators rgbd_odometry_node --ros-args -p initial_position:="[1.0, 0.0, 1.5]"``.
"""

from __future__ import annotations

import numpy as np
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.context import Context
from sensor_msgs.msg import CameraInfo, Image

from quad_msgs_bridge import contract, conversions
from quad_msgs_bridge.errors import ConfigError, MessageError
from quad_msgs_bridge.intra import ComposableNode
from quad_msgs_bridge.paths import resolve
from quad_msgs_bridge.runtime import RateLimitedLog, run_node
from quad_sim.sensors.sensor_config import load_sensors

from .errors import EstimatorError
from .fiducial import check_k, mount_of
from .rgbd_odometry import OdometryEstimate, OdometrySettings, RgbdOdometry

ODOM_TOPIC = "vo/odom"


def odometry_msg(stamp_ns: int, estimate: OdometryEstimate | None) -> Odometry:
    """The estimate as Odometry in odom; None gives the "no fix" message (covariance[0] = -1)."""
    if estimate is None:
        out = conversions.odometry_msg(
            stamp_ns=stamp_ns, position=(0.0, 0.0, 0.0), orientation=(0.0, 0.0, 0.0, 1.0),
            linear_velocity=(0.0, 0.0, 0.0), angular_velocity=(0.0, 0.0, 0.0),
        )  # fmt: skip
        out.pose.covariance = conversions.no_fix_covariance()
        return out
    out = conversions.odometry_msg(
        stamp_ns=stamp_ns, position=estimate.position, orientation=estimate.orientation,
        linear_velocity=(0.0, 0.0, 0.0), angular_velocity=(0.0, 0.0, 0.0),
    )  # fmt: skip
    out.pose.covariance = estimate.covariance.ravel()
    return out


class RgbdOdometryNode(ComposableNode):
    def __init__(self, *, context: Context | None = None, cli_args: list[str] | None = None) -> None:
        super().__init__("rgbd_odometry_node", context=context, cli_args=cli_args)
        declare: dict[str, tuple[object, str]] = {
            "sensors": ("camera", "sensor suite whose camera mount is used: a name in config/sensors/ or a path"),
            "initial_position": ([0.0, 0.0, 0.0], "m: base_link at the first frame, in odom (level, yaw 0)"),
            "seed": (0, "seed of RANSAC's draws"),
        }
        for name, (default, text) in declare.items():
            self.declare_parameter(name, default, ParameterDescriptor(description=text))
        p = self.get_parameter
        suite = load_sensors(resolve("sensors", str(p("sensors").value)))
        if not suite.camera.enabled:
            raise ConfigError(f"sensors: the suite {suite.name!r} has no camera; use one with a camera: section")
        start_position = [float(v) for v in p("initial_position").value]
        if len(start_position) != 3:
            raise ConfigError(f"initial_position must be 3 numbers (x, y, z in m), got {start_position}")
        start = np.eye(4)
        start[:3, 3] = start_position
        self.odometry = RgbdOdometry(mount_of(suite.camera), start, OdometrySettings(seed=int(p("seed").value)))
        self.log = RateLimitedLog(self)
        self.k: np.ndarray | None = None
        self.colour: dict[int, Image] = {}
        self.depth: dict[int, Image] = {}
        self.last: tuple[int, Odometry] | None = None
        self.pub = self.create_publisher(Odometry, ODOM_TOPIC, contract.PUBLISHED)
        for topic, handler in (
            (contract.CAMERA_IMAGE, self._on_colour),
            (contract.CAMERA_DEPTH_IMAGE, self._on_depth),
            (contract.CAMERA_INFO, self._on_info),
        ):
            self.create_subscription(topic.msg_type, topic.name, handler, topic.qos)
        self.get_logger().info(f"RGB-D odometry from {start_position}, camera of {suite.name} -> {ODOM_TOPIC}")

    def _on_info(self, msg: CameraInfo) -> None:
        try:
            self.k = check_k(msg.k)
        except EstimatorError as exc:
            self.log.warn("bad-info", f"camera_info rejected: {exc}")
            return
        self._try()

    def _on_colour(self, msg: Image) -> None:
        self._receive(self.colour, msg)

    def _on_depth(self, msg: Image) -> None:
        self._receive(self.depth, msg)

    def _receive(self, store: dict[int, Image], msg: Image) -> None:
        stamp = conversions.stamp_to_ns(msg.header.stamp)
        if self.last is not None and stamp <= self.last[0]:
            if stamp == self.last[0] and store is self.colour:
                self.pub.publish(self.last[1])  # a re-sent frame: the same answer
            return
        store[stamp] = msg
        self._try()

    def _try(self) -> None:
        if self.k is None:
            return
        for stamp in sorted(set(self.colour) & set(self.depth)):
            colour, depth = self.colour.pop(stamp), self.depth.pop(stamp)
            estimate = None
            try:
                estimate = self.odometry.estimate(
                    conversions.image_pixels(colour), conversions.image_pixels(depth), self.k
                )
            except (MessageError, EstimatorError) as exc:
                self.log.warn("bad-image", f"frame at {stamp} ns rejected: {exc}")
            out = odometry_msg(stamp, estimate)
            self.last = (stamp, out)
            self.pub.publish(out)
            # Frames older than this one that never found their pair are gone.
            for store in (self.colour, self.depth):
                for old in [s for s in store if s < stamp]:
                    del store[old]


def main(args: list[str] | None = None) -> int:
    return run_node(RgbdOdometryNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
