"""fiducial_node: camera/image_raw and camera/camera_info in, the vehicle's pose from AprilTags out.

Publishes geometry_msgs/PoseWithCovarianceStamped on ``fiducial/pose``: base_link's pose in
``odom``, stamped with the image's stamp, with the covariance fiducial.py derives (x, y, z,
then rotations about odom's x, y, z; m^2 and rad^2). Every frame gets an answer: one with no
tag of the world in it (or only tags too small to use, or an image it cannot read) gets a
"no fix" message, ``pose.covariance[0] = -1`` and an identity pose, so that a reader in
lockstep (fusion_node, ``fly --position-source fiducial``) knows the frame has been seen and
waits for nothing more (docs/localisation.md).

Parameters (read at start-up): ``world``, the world file whose tags make the map (the one the
simulator flies in); ``sensors``, the suite whose camera gives the mount base_link ->
camera_optical; ``corner_sigma`` and ``min_side_px``, fiducial.py's. K comes from
camera_info: the simulator publishes each frame's CameraInfo just after its image, so an
image that arrives before any CameraInfo waits for the first one (only the newest waits).

An image of a stamp already answered (lockstep re-sends) gets the same answer again without
a second detection, like the other nodes of the chain.

Run it alone: ``quadsim run quad_estimators fiducial_node --ros-args -p world:=fiducials``.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import PoseWithCovarianceStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.context import Context
from sensor_msgs.msg import CameraInfo, Image

from quad_msgs_bridge import contract, conversions
from quad_msgs_bridge.errors import ConfigError, MessageError
from quad_msgs_bridge.intra import ComposableNode
from quad_msgs_bridge.paths import resolve
from quad_msgs_bridge.runtime import RateLimitedLog, run_node
from quad_sim.physics.scenery import load_scenery
from quad_sim.sensors.sensor_config import load_sensors

from .errors import EstimatorError
from .fiducial import DEFAULT_CORNER_SIGMA, DEFAULT_MIN_SIDE_PX, FiducialEstimator, PoseEstimate, check_k, mount_of

POSE_TOPIC = "fiducial/pose"  # relative: under the vehicle's namespace, like the camera's topics


def pose_msg(stamp_ns: int, estimate: PoseEstimate | None) -> PoseWithCovarianceStamped:
    """The estimate as a PoseWithCovarianceStamped in odom (covariance row-major, ROS's order);
    None gives the "no fix" message (covariance[0] = -1, the identity pose)."""
    msg = PoseWithCovarianceStamped()
    msg.header.stamp = conversions.ns_to_stamp(stamp_ns)
    msg.header.frame_id = contract.WORLD_FRAME
    if estimate is None:
        msg.pose.pose.orientation.w = 1.0
        msg.pose.covariance = conversions.no_fix_covariance()
        return msg
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    p.x, p.y, p.z = (float(v) for v in estimate.position)
    q.x, q.y, q.z, q.w = estimate.orientation
    msg.pose.covariance = [float(v) for v in estimate.covariance.ravel()]
    return msg


class FiducialNode(ComposableNode):
    def __init__(self, *, context: Context | None = None, cli_args: list[str] | None = None) -> None:
        super().__init__("fiducial_node", context=context, cli_args=cli_args)
        declare = {
            "world": ("fiducials", "world file with the tags: a name in config/worlds/ or a path"),
            "sensors": ("camera", "sensor suite whose camera mount is used: a name in config/sensors/ or a path"),
            "corner_sigma": (DEFAULT_CORNER_SIGMA, "corner noise the covariance assumes, px; > 0"),
            "min_side_px": (DEFAULT_MIN_SIDE_PX, "tags shorter than this on a side in the image are ignored, px"),
        }
        for name, (default, text) in declare.items():
            self.declare_parameter(name, default, ParameterDescriptor(description=text))
        p = self.get_parameter
        scenery = load_scenery(resolve("worlds", str(p("world").value)))
        suite = load_sensors(resolve("sensors", str(p("sensors").value)))
        if not suite.camera.enabled:
            raise ConfigError(
                f"sensors: the suite {suite.name!r} has no camera (its mount places the tags); "
                "use one with a camera: section, e.g. camera"
            )
        if not scenery.tags:
            raise ConfigError(
                f"world: {scenery.source} has no objects of type tag, so the fiducial estimator has no map "
                "(use a world with tags, e.g. fiducials)"
            )
        self.estimator = FiducialEstimator(
            scenery.tags,
            mount_of(suite.camera),
            corner_sigma=float(p("corner_sigma").value),
            min_side_px=float(p("min_side_px").value),
        )
        self.log = RateLimitedLog(self)
        self.k: np.ndarray | None = None  # 3 x 3, from the newest valid CameraInfo
        self.pending: Image | None = None  # the newest image that came before any CameraInfo
        self.last_ns: int | None = None
        self.last_out: PoseWithCovarianceStamped | None = None
        self.frames = 0  # images estimated from
        self.estimates = 0  # poses published (re-sends not counted)
        self.pub = self.create_publisher(PoseWithCovarianceStamped, POSE_TOPIC, contract.PUBLISHED)
        image, info = contract.CAMERA_IMAGE, contract.CAMERA_INFO
        self.create_subscription(image.msg_type, image.name, self._on_image, image.qos)
        self.create_subscription(info.msg_type, info.name, self._on_info, info.qos)
        ids = ", ".join(str(i) for i in sorted(scenery.tags))
        self.get_logger().info(
            f"fiducial estimator: {len(scenery.tags)} tags of {scenery.name} (ids {ids}), camera of {suite.name}, "
            f"corner sigma {self.estimator.corner_sigma:g} px -> {self.resolve_topic_name(POSE_TOPIC)}"
        )

    def _on_info(self, msg: CameraInfo) -> None:
        try:
            self.k = check_k(msg.k)
        except EstimatorError as exc:
            self.log.warn("bad-info", f"camera_info rejected: {exc}")
            return
        pending, self.pending = self.pending, None
        if pending is not None:
            self._on_image(pending)

    def _on_image(self, msg: Image) -> None:
        if self.k is None:
            self.pending = msg
            return
        stamp_ns = conversions.stamp_to_ns(msg.header.stamp)
        if self.last_ns is not None and stamp_ns <= self.last_ns:
            if stamp_ns == self.last_ns and self.last_out is not None:
                self.pub.publish(self.last_out)  # a re-sent frame: the same answer
            return
        estimate = None
        if msg.encoding != "rgb8":
            self.log.warn("bad-image", f"image rejected: encoding {msg.encoding!r}, expected 'rgb8'")
        else:
            try:
                estimate = self.estimator.estimate(conversions.image_pixels(msg), self.k)
            except (MessageError, EstimatorError) as exc:
                self.log.warn("bad-image", f"image rejected: {exc}")
        self.frames += 1
        self.estimates += estimate is not None
        self.last_ns, self.last_out = stamp_ns, pose_msg(stamp_ns, estimate)
        self.pub.publish(self.last_out)


def main(args: list[str] | None = None) -> int:
    return run_node(FiducialNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
