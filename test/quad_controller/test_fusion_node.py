"""fusion_node's lockstep rule, driven by calling its callbacks: a step is answered only once the
estimates of the frames published by then have come, a "no fix" answer counts, and the answers do
not depend on the order the estimates come in."""

from __future__ import annotations

import numpy as np
import pytest
from geometry_msgs.msg import PoseWithCovarianceStamped
from rclpy.context import Context

from quad_controller.fusion_node import FusionNode
from quad_msgs_bridge import conversions
from quad_msgs_bridge.errors import ConfigError

STEP = 2_000_000
LEVEL = (0.0, 0.0, 0.0, 1.0)


def _node(context: Context, **params: object) -> tuple[FusionNode, list[object]]:
    values = {"camera_rate": 30.0, "initial_position": [0.0, 0.0, 1.0], **params}
    args = ["--ros-args"] + [a for k, v in values.items() for a in ("-p", f"{k}:={_yaml(v)}")]
    node = FusionNode(context=context, cli_args=args)
    out: list[object] = []
    node.pub.publish = out.append  # type: ignore[method-assign]
    return node, out


def _yaml(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def _imu(k: int) -> object:
    return conversions.imu_msg(
        stamp_ns=k * STEP, angular_velocity=(0, 0, 0), linear_acceleration=(0, 0, 9.81), orientation=LEVEL
    )


def _estimate(stamp_ns: int, x: float, *, fix: bool = True) -> PoseWithCovarianceStamped:
    msg = PoseWithCovarianceStamped()
    msg.header.stamp = conversions.ns_to_stamp(stamp_ns)
    msg.pose.pose.position.x, msg.pose.pose.position.z = x, 1.0
    msg.pose.pose.orientation.w = 1.0
    cov = np.eye(6) * 0.01
    if not fix:
        cov[0, 0] = -1.0
    msg.pose.covariance = cov.ravel()
    return msg


def test_the_frame_step_waits_for_its_estimate(context: Context) -> None:
    node, out = _node(context)
    node._on_imu(_imu(0))  # frame 0 is on step 0
    assert out == []
    node._on_estimate(_estimate(0, 0.2))
    assert len(out) == 1 and out[0].pose.pose.position.x > 0.0  # pulled towards the estimate
    for k in range(1, 17):  # frame 1 is on step 17 (34 ms)
        node._on_imu(_imu(k))
    assert len(out) == 17
    node._on_imu(_imu(17))
    assert len(out) == 17
    node._on_estimate(_estimate(17 * STEP, 0.0, fix=False))  # "no fix" answers the frame too
    assert len(out) == 18
    node.destroy_node()


def test_an_estimate_before_its_imu_sample_waits_for_it(context: Context) -> None:
    node, out = _node(context)
    node._on_estimate(_estimate(0, 0.3))
    assert out == []
    node._on_imu(_imu(0))
    assert len(out) == 1 and out[0].pose.pose.position.x > 0.0
    node.destroy_node()


def test_a_delayed_frame_is_waited_for_on_its_publication_step(context: Context) -> None:
    node, out = _node(context, frame_delay_steps=3)
    for k in range(3):
        node._on_imu(_imu(k))
    assert len(out) == 3  # frame 0 is not published before step 3
    node._on_imu(_imu(3))
    assert len(out) == 3
    node._on_estimate(_estimate(0, 0.2))
    assert len(out) == 4
    node.destroy_node()


def test_a_resent_step_gets_the_same_answer(context: Context) -> None:
    node, out = _node(context)
    node._on_estimate(_estimate(0, 0.2))
    node._on_imu(_imu(0))
    node._on_imu(_imu(0))
    assert len(out) == 2 and out[0] is out[1]
    node.destroy_node()


def test_without_a_camera_it_never_waits(context: Context) -> None:
    node, out = _node(context, camera_rate=0.0)
    for k in range(5):
        node._on_imu(_imu(k))
    assert len(out) == 5
    node.destroy_node()


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"estimate_type": "tf"}, "estimate_type: unknown 'tf'"),
        ({"estimate_sigma": 0.0}, "estimate_sigma must be > 0 m"),
        ({"frame_delay_steps": -1}, "frame_delay_steps must be >= 0"),
        ({"camera_rate": 900.0}, "camera_rate: a camera rate must be in"),
        ({"initial_sigma": 0.0}, "initial_sigma must be > 0"),
    ],
)
def test_bad_parameters_are_one_line(context: Context, params: dict[str, object], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        _node(context, **params)
