"""cdr.serialize writes what DDS delivers: rosbags' independent serializer agrees byte for byte,
rclpy decodes it back to the same message, and the padding is zero (unlike serialize_message)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, TwistStamped
from hypothesis import given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure, Imu, JointState, NavSatFix
from std_msgs.msg import Bool, Byte, Float32MultiArray, Header, String, UInt8MultiArray

from quad_msgs_bridge import cdr
from quad_msgs_bridge import conversions as cv

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
FAST = settings(max_examples=150, deadline=None, derandomize=True, database=None)


def type_name(msg: object) -> str:
    module = type(msg).__module__.split(".")[0]
    return f"{module}/msg/{type(msg).__name__}"


def canonical(data: bytes, name: str) -> bytes:
    """rosbags' reading of the bytes (strict: it refuses a wrong size), written again by rosbags."""
    return bytes(TYPESTORE.serialize_cdr(TYPESTORE.deserialize_cdr(data, name), name))


def assert_wire_bytes(msg: object) -> bytes:
    data = cdr.serialize(msg)
    assert data[:4] == cdr.ENCAPSULATION
    assert canonical(data, type_name(msg)) == data
    assert deserialize_message(data, type(msg)) == msg
    return data


def diagnostic() -> DiagnosticArray:
    status = DiagnosticStatus(level=b"\x02", name="crash", message="hit", hardware_id="", values=[])
    status.values = [KeyValue(key="speed", value="6.1"), KeyValue(key="vehicle", value="quad1")]
    return DiagnosticArray(header=Header(frame_id="odom"), status=[status, DiagnosticStatus(name="x")])


EXAMPLES = [
    cv.clock_msg(1_000_000_005),
    cv.imu_msg(stamp_ns=3, angular_velocity=[0.1, -0.2, 0.3], linear_acceleration=[0.0, 0.5, 9.81]),
    cv.imu_msg(stamp_ns=3, angular_velocity=[1, 2, 3], linear_acceleration=[4, 5, 6], orientation=[0, 0, 0, 1]),
    cv.odometry_msg(
        stamp_ns=12_002_000_000,
        position=[1.0, 2.0, 3.0],
        orientation=[0.0, 0.0, 0.0, 1.0],
        linear_velocity=[1.0, 2.0, 3.0],
        angular_velocity=[4.0, 5.0, 6.0],
    ),
    cv.speeds_msg(stamp_ns=3, names=["rotor_0", "rotor_1", "rotor_2", "rotor_3"], speeds=[400.0, 401.0, 402, 403]),
    cv.speeds_msg(stamp_ns=3, names=[], speeds=[]),
    cv.setpoint_msg(stamp_ns=3, altitude=1.5, orientation=[0, 0, 0, 1]),
    cv.navsatfix_msg(stamp_ns=3, latitude=47.4, longitude=8.5, altitude=500.0, covariance_diagonal=[1.0, 2.0, 3.0]),
    cv.gps_velocity_msg(stamp_ns=3, velocity_enu=[0.1, 0.2, 0.3]),
    cv.air_pressure_msg(stamp_ns=3, pressure=101325.0, variance=0.5),
    diagnostic(),
    String(data="ab"),
    String(data="grüße"),
    Header(frame_id=""),
    Bool(data=True),
    Byte(data=b"\x07"),
    Float32MultiArray(data=[1.5, -2.0]),
    PoseStamped(),
    TwistStamped(),
    FluidPressure(),
    Odometry(),
    Imu(),
    JointState(),
    NavSatFix(),
    Clock(),
]


@pytest.mark.parametrize("msg", EXAMPLES, ids=lambda m: type(m).__name__)
def test_every_example_is_what_rosbags_writes_and_rclpy_reads(msg: object) -> None:
    assert_wire_bytes(msg)


@pytest.mark.parametrize("msg", EXAMPLES, ids=lambda m: type(m).__name__)
def test_the_same_message_gives_the_same_bytes(msg: object) -> None:
    assert cdr.serialize(msg) == cdr.serialize(msg)
    # serialize_message may differ in its padding, never in what a reader decodes.
    assert deserialize_message(serialize_message(msg), type(msg)) == deserialize_message(cdr.serialize(msg), type(msg))


def test_the_contract_types_are_generated_not_delegated() -> None:
    for msg in EXAMPLES[:11]:
        assert cdr.encoder_for(type(msg)) is not serialize_message, type(msg).__name__


def test_a_type_it_cannot_describe_falls_back_to_serialize_message() -> None:
    # sequence<uint8> is in rclpy an array('B'); sequence<octet> (below) a list of bytes, not covered.
    from std_msgs.msg import ByteMultiArray

    assert cdr.encoder_for(ByteMultiArray) is serialize_message
    msg = ByteMultiArray(data=[b"\x01", b"\x02"])
    assert deserialize_message(cdr.serialize(msg), ByteMultiArray) == msg
    assert cdr.encoder_for(UInt8MultiArray) is not serialize_message
    assert_wire_bytes(UInt8MultiArray(data=[1, 2, 255]))


def test_padding_is_zero_where_serialize_message_leaves_it_undefined() -> None:
    msg = cv.speeds_msg(stamp_ns=3, names=["rotor_0", "r1"], speeds=[1.0, 2.0])
    data = cdr.serialize(msg)
    assert len(data) == 80  # no bytes past the payload
    assert data[26:28] == b"\x00\x00"  # after "base_link\0", before the name count
    assert data[51] == 0  # after "r1\0"


def test_a_wrong_fixed_array_length_is_refused() -> None:
    msg = Imu()
    msg._orientation_covariance = np.zeros(8)  # around the property, which would refuse it
    with pytest.raises(ValueError, match="expected 9 elements"):
        cdr.serialize(msg)


FLOATS = st.floats(allow_nan=False, width=64)
ANY_FLOAT = st.floats(width=64)
TEXT = st.text(st.characters(codec="utf-8", exclude_characters="\x00"), max_size=12)
STAMP = st.integers(min_value=0, max_value=(2**31 - 1) * cv.NS + 999_999_999)


@FAST
@given(stamp=STAMP, frame=TEXT, child=TEXT, values=st.lists(ANY_FLOAT, min_size=13, max_size=13))
def test_any_odometry(stamp: int, frame: str, child: str, values: list[float]) -> None:
    msg = cv.odometry_msg(
        stamp_ns=stamp,
        position=values[0:3],
        orientation=values[3:7],
        linear_velocity=values[7:10],
        angular_velocity=values[10:13],
    )
    msg.header.frame_id, msg.child_frame_id = frame, child
    msg.pose.covariance[5] = values[0]
    data = cdr.serialize(msg)
    assert canonical(data, "nav_msgs/msg/Odometry") == data
    back = deserialize_message(data, Odometry)
    if all(math.isfinite(v) for v in values):
        assert back == msg  # NaN != NaN, so equality only for finite values
    assert data == cdr.serialize(back)


@FAST
@given(
    stamp=STAMP,
    names=st.lists(TEXT, max_size=6),
    speeds=st.lists(FLOATS, max_size=6),
    position=st.lists(FLOATS, max_size=3),
)
def test_any_joint_state(stamp: int, names: list[str], speeds: list[float], position: list[float]) -> None:
    msg = cv.speeds_msg(stamp_ns=stamp, names=names, speeds=speeds)
    msg.position = position
    assert_wire_bytes(msg)


@FAST
@given(frame=TEXT, values=st.lists(FLOATS, min_size=10, max_size=10), with_orientation=st.booleans())
def test_any_imu(frame: str, values: list[float], with_orientation: bool) -> None:
    msg = cv.imu_msg(
        stamp_ns=7,
        angular_velocity=values[0:3],
        linear_acceleration=values[3:6],
        orientation=values[6:10] if with_orientation else None,
        frame_id=frame,
    )
    assert_wire_bytes(msg)


@FAST
@given(keys=st.lists(st.tuples(TEXT, TEXT), max_size=4), level=st.binary(min_size=1, max_size=1), name=TEXT)
def test_any_diagnostic_array(keys: list[tuple[str, str]], level: bytes, name: str) -> None:
    status = DiagnosticStatus(level=level, name=name, message=name, hardware_id="")
    status.values = [KeyValue(key=k, value=v) for k, v in keys]
    assert_wire_bytes(DiagnosticArray(status=[status] * len(keys)))


def test_clock_ns_reads_a_serialized_clock() -> None:
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock

    from quad_msgs_bridge.cdr import clock_ns

    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = 6, 2_000_000
    assert clock_ns(serialize_message(msg)) == 6_002_000_000
    assert clock_ns(memoryview(serialize_message(msg))) == 6_002_000_000


@pytest.mark.parametrize(
    "data", [b"", b"\x00\x01\x00\x00\x01", b"\x00\x00\x00\x00" + bytes(8)], ids=["empty", "short", "big-endian"]
)
def test_clock_ns_refuses_what_is_not_a_little_endian_clock(data: bytes) -> None:
    from quad_msgs_bridge.cdr import clock_ns

    with pytest.raises(ValueError, match="not a little-endian CDR Clock"):
        clock_ns(data)


@pytest.mark.parametrize("n", range(8))
def test_as_delivered_pads_to_four_bytes_as_fast_dds_does(n: int) -> None:
    from quad_msgs_bridge.cdr import as_delivered, wire_encoder_for

    msg = String(data="a" * n)
    exact = serialize_message(msg)
    padded = as_delivered(exact)
    assert len(padded) % 4 == 0 and padded[: len(exact)] == exact and set(padded[len(exact) :]) <= {0}
    assert len(padded) - len(exact) < 4
    assert wire_encoder_for(String)(msg) == padded
    assert deserialize_message(padded, String) == msg
