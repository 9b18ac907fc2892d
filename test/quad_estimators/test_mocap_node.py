"""mocap_node, driven by calling its callback: a pose on every step of its schedule and none between,
the truth plus seeded noise, the same answer to a re-sent step; bad parameters are one line."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.context import Context

from quad_estimators.mocap_node import MocapNode
from quad_msgs_bridge import conversions
from quad_msgs_bridge.errors import ConfigError

STEP = 2_000_000


def _node(context: Context, *params: str) -> tuple[MocapNode, list[object]]:
    args = ["--ros-args", *[a for p in params for a in ("-p", p)]]
    node = MocapNode(context=context, cli_args=args)
    out: list[object] = []
    node.pub.publish = out.append  # type: ignore[method-assign]
    return node, out


def _odom(k: int) -> object:
    return conversions.odometry_msg(
        stamp_ns=k * STEP, position=(1.0, 2.0, 3.0), orientation=(0.0, 0.0, 0.0, 1.0),
        linear_velocity=(0.0, 0.0, 0.0), angular_velocity=(0.0, 0.0, 0.0),
    )  # fmt: skip


def _stamps(out: list[object]) -> list[int]:
    return [conversions.stamp_to_ns(m.header.stamp) for m in out]  # type: ignore[attr-defined]


def test_poses_on_the_cameras_schedule_with_seeded_noise(context: Context) -> None:
    node, out = _node(context, "seed:=3", "position_noise:=0.01")
    for k in range(60):
        node._on_odom(_odom(k))
    assert _stamps(out) == [0, 34_000_000, 66_000_000, 100_000_000]  # 30 Hz on the 2 ms tick
    positions = np.array([[m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z] for m in out])  # type: ignore[attr-defined]
    noise = np.random.default_rng(3).normal(0.0, 0.01, (4, 3))
    assert positions == pytest.approx(np.array([1.0, 2.0, 3.0]) + noise)
    assert out[0].pose.covariance[0] == pytest.approx(1e-4)  # type: ignore[attr-defined]
    node.destroy_node()


def test_a_resent_step_gets_the_same_answer(context: Context) -> None:
    node, out = _node(context)
    node._on_odom(_odom(0))
    node._on_odom(_odom(0))
    assert len(out) == 2 and out[0] is out[1]
    node.destroy_node()


@pytest.mark.parametrize(
    ("param", "match"),
    [("rate:=0.0", "rate: a camera rate must be in"), ("position_noise:=-1.0", "position_noise must be >= 0")],
)
def test_bad_parameters(context: Context, param: str, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        _node(context, param)
