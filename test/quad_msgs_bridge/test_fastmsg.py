"""fastmsg's builders make the objects rosidl's constructors make: the same class, equal, the same bytes,
and every field still behaves as a field (set, read, copied, printed)."""

from __future__ import annotations

import array
import copy

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion, Vector3
from hypothesis import given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Header

from quad_msgs_bridge import cdr, fastmsg

FAST = settings(max_examples=100, deadline=None, derandomize=True, database=None)
FLOATS = st.floats(allow_nan=False, width=64)
SEC = st.integers(min_value=-(2**31), max_value=2**31 - 1)
NANOSEC = st.integers(min_value=0, max_value=999_999_999)
TEXT = st.text(st.characters(exclude_characters="\x00"), max_size=8)  # ROS strings are C strings


def same(built: object, constructed: object) -> None:
    assert type(built) is type(constructed)
    assert built == constructed
    assert cdr.serialize(built) == cdr.serialize(constructed)
    # rclpy's own C conversion takes the built object as it takes a constructed one.
    assert deserialize_message(serialize_message(built), type(built)) == constructed
    assert repr(built) == repr(constructed)
    assert copy.deepcopy(built) == constructed


@FAST
@given(sec=SEC, nanosec=NANOSEC, frame=TEXT)
def test_header_and_clock(sec: int, nanosec: int, frame: str) -> None:
    same(fastmsg.header(sec, nanosec, frame), Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=frame))
    same(fastmsg.clock(sec, nanosec), Clock(clock=Time(sec=sec, nanosec=nanosec)))


@FAST
@given(v=st.lists(FLOATS, min_size=10, max_size=10), with_orientation=st.booleans())
def test_imu(v: list[float], with_orientation: bool) -> None:
    built = fastmsg.imu(
        fastmsg.header(1, 2, "imu_link"),
        fastmsg.vector3(*v[0:3]),
        fastmsg.vector3(*v[3:6]),
        (v[6], v[7], v[8], v[9]) if with_orientation else None,
    )
    expected = Imu(header=Header(stamp=Time(sec=1, nanosec=2), frame_id="imu_link"))
    expected.angular_velocity = Vector3(x=v[0], y=v[1], z=v[2])
    expected.linear_acceleration = Vector3(x=v[3], y=v[4], z=v[5])
    if with_orientation:
        expected.orientation = Quaternion(x=v[6], y=v[7], z=v[8], w=v[9])
    else:
        expected.orientation_covariance[0] = -1.0
    same(built, expected)


@FAST
@given(v=st.lists(FLOATS, min_size=13, max_size=13))
def test_odometry(v: list[float]) -> None:
    built = fastmsg.odometry(
        fastmsg.header(3, 4, "odom"),
        "base_link",
        fastmsg.pose(fastmsg.point(*v[0:3]), fastmsg.quaternion(*v[3:7])),
        fastmsg.vector3(*v[7:10]),
        fastmsg.vector3(*v[10:13]),
    )
    expected = Odometry(header=Header(stamp=Time(sec=3, nanosec=4), frame_id="odom"), child_frame_id="base_link")
    expected.pose.pose = Pose(
        position=Point(x=v[0], y=v[1], z=v[2]), orientation=Quaternion(x=v[3], y=v[4], z=v[5], w=v[6])
    )
    expected.twist.twist.linear = Vector3(x=v[7], y=v[8], z=v[9])
    expected.twist.twist.angular = Vector3(x=v[10], y=v[11], z=v[12])
    same(built, expected)


@FAST
@given(names=st.lists(TEXT, max_size=5), speeds=st.lists(FLOATS, max_size=5))
def test_joint_state(names: list[str], speeds: list[float]) -> None:
    built = fastmsg.joint_state(fastmsg.header(0, 5, "base_link"), names, speeds)
    expected = JointState(header=Header(stamp=Time(sec=0, nanosec=5), frame_id="base_link"), name=names)
    expected.velocity = speeds
    same(built, expected)
    assert isinstance(built.velocity, array.array) and built.velocity.typecode == "d"


def test_pose_stamped() -> None:
    built = fastmsg.pose_stamped(
        fastmsg.header(6, 7, "odom"), fastmsg.pose(fastmsg.point(1.0, 2.0, 3.0), fastmsg.quaternion(0.0, 0.0, 0.0, 1.0))
    )
    expected = PoseStamped(header=Header(stamp=Time(sec=6, nanosec=7), frame_id="odom"))
    expected.pose.position = Point(x=1.0, y=2.0, z=3.0)
    same(built, expected)


def test_built_messages_do_not_share_their_arrays() -> None:
    a = fastmsg.imu(fastmsg.header(0, 0, ""), fastmsg.vector3(0, 0, 0), fastmsg.vector3(0, 0, 0), None)
    b = fastmsg.imu(fastmsg.header(0, 0, ""), fastmsg.vector3(0, 0, 0), fastmsg.vector3(0, 0, 0), None)
    a.angular_velocity_covariance[0] = 5.0
    a.orientation_covariance[1] = 2.0
    assert b.angular_velocity_covariance[0] == 0.0 and b.orientation_covariance[1] == 0.0
    assert np.array_equal(b.orientation_covariance, [-1.0] + [0.0] * 8)


def test_fields_of_a_built_message_are_still_checked_fields() -> None:
    msg = fastmsg.point(1.0, 2.0, 3.0)
    msg.x = 4.0
    assert msg.x == 4.0
    with pytest.raises(AttributeError):
        msg.not_a_field = 1.0  # type: ignore[attr-defined]


@FAST
@given(v=st.lists(FLOATS, min_size=7, max_size=7), n=st.integers(min_value=0, max_value=3), child=TEXT)
def test_tf_message(v: list[float], n: int, child: str) -> None:
    from geometry_msgs.msg import Transform, TransformStamped
    from tf2_msgs.msg import TFMessage

    def built_one() -> TransformStamped:
        where = fastmsg.transform(fastmsg.vector3(*v[0:3]), fastmsg.quaternion(*v[3:7]))
        return fastmsg.transform_stamped(fastmsg.header(3, 4, "odom"), child, where)

    def constructed_one() -> TransformStamped:
        return TransformStamped(
            header=Header(stamp=Time(sec=3, nanosec=4), frame_id="odom"),
            child_frame_id=child,
            transform=Transform(
                translation=Vector3(x=v[0], y=v[1], z=v[2]), rotation=Quaternion(x=v[3], y=v[4], z=v[5], w=v[6])
            ),
        )

    same(
        fastmsg.tf_message([built_one() for _ in range(n)]), TFMessage(transforms=[constructed_one() for _ in range(n)])
    )
