"""fiducial_node's wiring without a graph: a rendered frame and its CameraInfo in, the pose out
(stamp, frame, covariance), re-sends answered again, "no fix" for a frame without tags, and
each bad start-up parameter in one line."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest
from rclpy.context import Context

from quad_estimators.fiducial_node import POSE_TOPIC, FiducialNode
from quad_msgs_bridge import contract, conversions
from quad_msgs_bridge.errors import ConfigError
from quad_sim.physics.pybullet_scenery import add_scenery
from quad_sim.physics.scenery import load_scenery
from quad_sim.sensors.pybullet_camera import PyBulletCamera
from quad_sim.sensors.sensor_config import load_sensors

STAMP = 1_234_000_000  # ns
HOVER = ((0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))  # the paper's start, level


@pytest.fixture(scope="module")
def frame() -> tuple[np.ndarray, tuple[float, ...]]:
    """The hover's frame of the fiducials world and its K, as the simulator renders them."""
    cid = p.connect(p.DIRECT)
    try:
        add_scenery(cid, load_scenery("fiducials"))
        camera = PyBulletCamera(cid, load_sensors("camera").camera)
        return camera.render(*HOVER).rgb, camera.info.k
    finally:
        p.disconnect(physicsClientId=cid)


def _messages(rgb: np.ndarray, k: tuple[float, ...], stamp_ns: int = STAMP) -> tuple[object, object]:
    image = conversions.image_msg(stamp_ns=stamp_ns, pixels=rgb, encoding="rgb8")
    h, w, _ = rgb.shape
    info = conversions.camera_info_msg(
        stamp_ns=stamp_ns, width=w, height=h, k=k, p=[*k[:3], 0.0, *k[3:6], 0.0, *k[6:], 0.0]
    )
    return image, info


class Sent(list):  # type: ignore[type-arg]
    def publish(self, msg: object) -> None:
        self.append(msg)


def _node(context: Context, *params: str) -> tuple[FiducialNode, Sent]:
    args = ["--ros-args", *(a for kv in params for a in ("-p", kv))] if params else None
    node = FiducialNode(context=context, cli_args=args)
    sent = Sent()
    node.pub = sent  # type: ignore[assignment]
    return node, sent


def test_a_frame_gives_the_pose_stamped_and_in_odom(
    context: Context, frame: tuple[np.ndarray, tuple[float, ...]]
) -> None:
    node, sent = _node(context)
    try:
        assert node.resolve_topic_name(POSE_TOPIC) == "/fiducial/pose"
        image, info = _messages(*frame)
        node._on_image(image)  # before any CameraInfo: it waits
        assert sent == []
        node._on_info(info)
        assert len(sent) == 1
        msg = sent[0]
        assert conversions.stamp_to_ns(msg.header.stamp) == STAMP and msg.header.frame_id == contract.WORLD_FRAME
        position = msg.pose.pose.position
        # The hover's measured error (test_fiducial_bench): 0.09 cm.
        assert np.linalg.norm([position.x, position.y, position.z - 1.0]) < 0.002
        q = msg.pose.pose.orientation
        assert abs(q.w) == pytest.approx(1.0, abs=1e-4)
        cov = np.array(msg.pose.covariance).reshape(6, 6)
        assert np.allclose(cov, cov.T) and np.linalg.eigvalsh(cov).min() > 0
        # A re-sent frame gets the same message again, without a second detection.
        node._on_image(image)
        assert len(sent) == 2 and sent[1] is msg and node.frames == 1 and node.estimates == 1
        node._on_image(_messages(*frame, stamp_ns=STAMP - 1)[0])  # older: ignored
        assert len(sent) == 2
    finally:
        node.destroy_node()


def test_a_frame_without_tags_says_no_fix(context: Context, frame: tuple[np.ndarray, tuple[float, ...]]) -> None:
    node, sent = _node(context)
    try:
        image, info = _messages(np.full_like(frame[0], 128), frame[1])
        node._on_info(info)
        node._on_image(image)
        assert len(sent) == 1 and node.frames == 1 and node.estimates == 0
        msg = sent[0]
        assert msg.pose.covariance[0] == -1.0 and conversions.stamp_to_ns(msg.header.stamp) == STAMP
        node._on_image(image)  # a re-send: the same answer
        assert len(sent) == 2 and sent[1] is msg
    finally:
        node.destroy_node()


def test_bad_messages_are_logged_and_skipped(context: Context, frame: tuple[np.ndarray, tuple[float, ...]]) -> None:
    node, sent = _node(context)
    try:
        _, info = _messages(*frame)
        info.k = [0.0] * 9
        node._on_info(info)
        assert node.k is None and node.log.counts == {"bad-info": 1}
        good_info = _messages(*frame)[1]
        node._on_info(good_info)
        depth = conversions.image_msg(stamp_ns=STAMP, pixels=np.ones((240, 320), np.float32), encoding="32FC1")
        node._on_image(depth)
        assert node.log.counts["bad-image"] == 1
        assert len(sent) == 1 and sent[0].pose.covariance[0] == -1.0  # answered all the same: no fix
    finally:
        node.destroy_node()


@pytest.mark.parametrize(
    ("param", "message"),
    [
        ("world:=checkerboard", r"^world: \S*checkerboard\.yaml has no objects of type tag, so the fiducial estimator"),
        ("world:=moon", r"no world named 'moon'"),
        ("sensors:=ideal", r"^sensors: the suite 'ideal' has no camera \(its mount places the tags\)"),
        ("corner_sigma:=0.0", r"^corner_sigma = 0\.0 px is out of range \(allowed: finite, > 0\)"),
        ("min_side_px:=-2.0", r"^min_side_px = -2\.0 px is out of range"),
    ],
)
def test_a_bad_parameter_is_one_line(context: Context, param: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        FiducialNode(context=context, cli_args=["--ros-args", "-p", param])
