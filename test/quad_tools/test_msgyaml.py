"""msgyaml without a graph: echo text, --no-arr, --csv, --field, truncation, and every way pub values can be wrong."""

from __future__ import annotations

import array
import math
from typing import Any

import numpy as np
import pytest
import yaml
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from hypothesis import given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, Imu, JointState
from std_msgs.msg import Bool, Byte, ByteMultiArray, Float32, Int8, String, UInt8MultiArray, UInt64

from quad_tools import msgyaml
from quad_tools.errors import CliError
from quad_tools.msgyaml import MessageValueError


def odometry() -> Odometry:
    msg = Odometry()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 500_000_000
    msg.header.frame_id, msg.child_frame_id = "odom", "base_link"
    msg.pose.pose.position.z = 1.25
    msg.pose.covariance[0] = 0.01
    msg.twist.twist.angular.x = -0.5
    return msg


ODOM_YAML = """\
header:
  stamp:
    sec: 12
    nanosec: 500000000
  frame_id: odom
child_frame_id: base_link
pose:
  pose:
    position:
      x: 0.0
      y: 0.0
      z: 1.25
    orientation:
      x: 0.0
      y: 0.0
      z: 0.0
      w: 1.0
  covariance: '<array type: double[36]>'
twist:
  twist:
    linear:
      x: 0.0
      y: 0.0
      z: 0.0
    angular:
      x: -0.5
      y: 0.0
      z: 0.0
  covariance: '<array type: double[36]>'
"""


def test_odometry_yaml_no_arr_is_what_ros2_prints() -> None:
    assert msgyaml.to_yaml(odometry(), no_arr=True) == ODOM_YAML


def test_odometry_yaml_full_has_the_arrays_in_block_style() -> None:
    text = msgyaml.to_yaml(odometry())
    assert "  covariance:\n  - 0.01\n  - 0.0\n" in text
    data = yaml.safe_load(text)
    assert len(data["pose"]["covariance"]) == 36 and data["pose"]["covariance"][0] == 0.01
    assert list(data) == ["header", "child_frame_id", "pose", "twist"]  # field order kept


def joint_state() -> JointState:
    msg = JointState()
    msg.header.frame_id = "base_link"
    msg.name = ["rotor_0", "rotor_1", "rotor_2", "rotor_3"]
    msg.velocity = [400.0, 401.0, 402.0, 403.5]
    return msg


def imu() -> Imu:
    msg = Imu()
    msg.header.frame_id = "imu_link"
    msg.orientation_covariance[0] = -1.0
    msg.angular_velocity.x = 0.25
    msg.linear_acceleration.z = 9.81
    return msg


def pose() -> PoseStamped:
    msg = PoseStamped()
    msg.header.frame_id = "odom"
    msg.pose.position.z = 1.5
    msg.pose.orientation.w = 0.5
    return msg


def clock() -> Clock:
    return Clock(clock=Time(sec=3, nanosec=2_000_000))


@pytest.mark.parametrize("make", [odometry, imu, joint_state, pose, clock])
def test_round_trip_through_echo_text(make: Any) -> None:
    """dict -> YAML text -> dict -> message -> dict gives back what we started with."""
    msg = make()
    data = msgyaml.to_dict(msg)
    text = msgyaml.to_yaml(msg)
    back = msgyaml.from_yaml(type(msg), text)
    assert msgyaml.to_dict(back) == data
    assert back == msg


def test_joint_state_sequences() -> None:
    assert msgyaml.to_yaml(JointState(), no_arr=True).splitlines()[-4:] == [
        "name: '<sequence type: string, length: 0>'",
        "position: '<sequence type: double, length: 0>'",
        "velocity: '<sequence type: double, length: 0>'",
        "effort: '<sequence type: double, length: 0>'",
    ]
    assert "velocity: '<sequence type: double, length: 4>'" in msgyaml.to_yaml(joint_state(), no_arr=True)
    assert "position: []" in msgyaml.to_yaml(joint_state())


def test_nested_sequence_of_messages_abbreviated() -> None:
    text = msgyaml.to_yaml(ByteMultiArray(), no_arr=True)
    assert "dim: '<sequence type: std_msgs/msg/MultiArrayDimension, length: 0>'" in text
    assert "data: '<sequence type: octet, length: 0>'" in text


def test_csv_is_leaf_values_in_field_order() -> None:
    assert msgyaml.to_csv(clock()) == "3,2000000"
    line = msgyaml.to_csv(joint_state())
    assert line == "0,0,base_link,rotor_0,rotor_1,rotor_2,rotor_3,,400.0,401.0,402.0,403.5,"
    odom = msgyaml.to_csv(odometry()).split(",")
    assert odom[:7] == ["12", "500000000", "odom", "base_link", "0.0", "0.0", "1.25"]
    assert len(odom) == 4 + 7 + 36 + 6 + 36
    assert msgyaml.to_csv(odometry(), no_arr=True).count("<array type: double[36]>") == 2
    assert msgyaml.to_csv(Bool(data=True)) == "True"


def test_field_selection() -> None:
    msg = odometry()
    value, slot = msgyaml.select_field(msg, "pose.pose.position")
    assert msgyaml.render_value(value, slot) == "x: 0.0\ny: 0.0\nz: 1.25"
    value, slot = msgyaml.select_field(msg, "header.frame_id")
    assert msgyaml.render_value(value, slot) == "odom"
    value, slot = msgyaml.select_field(msg, "pose.pose.position.z")
    assert msgyaml.render_value(value, slot) == "1.25"
    assert msgyaml.render_value(value, slot, csv=True) == "1.25"
    value, slot = msgyaml.select_field(joint_state(), "velocity")
    assert msgyaml.render_value(value, slot) == "- 400.0\n- 401.0\n- 402.0\n- 403.5"
    assert msgyaml.render_value(value, slot, no_arr=True) == "<sequence type: double, length: 4>"
    assert msgyaml.render_value(value, slot, csv=True) == "400.0,401.0,402.0,403.5"
    value, slot = msgyaml.select_field(msg, "header")
    assert msgyaml.render_value(value, slot, csv=True) == "12,500000000,odom"


@pytest.mark.parametrize(
    ("path", "match"),
    [
        ("pose.nope", r"invalid field 'pose.nope': geometry_msgs/msg/PoseWithCovariance has no field 'nope'"),
        ("header.frame_id.x", r"'x' is below a non-message value"),
        ("Header", r"nav_msgs/msg/Odometry has no field 'Header'"),
    ],
)
def test_bad_field(path: str, match: str) -> None:
    with pytest.raises(MessageValueError, match=match):
        msgyaml.select_field(odometry(), path)


def test_pub_values_for_the_motor_command() -> None:
    msg = msgyaml.from_yaml(JointState, "{velocity: [400.0, 400, 1e3, .inf], name: [a, b, c, d]}")
    assert list(msg.velocity) == [400.0, 400.0, 1000.0, math.inf]  # an int and PyYAML's 1e3 string become doubles
    assert msg.name == ["a", "b", "c", "d"]
    assert msgyaml.from_yaml(JointState, "") == JointState()  # empty: all defaults
    assert msgyaml.from_yaml(JointState, "{}") == JointState()


def test_partial_nested_values_keep_the_other_defaults() -> None:
    msg = msgyaml.from_yaml(PoseStamped, "{header: {stamp: {sec: 4}}, pose: {position: {z: 1.5}}}")
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.pose.position.z, msg.pose.orientation.w) == (
        4,
        0,
        1.5,
        1.0,
    )


def test_now_and_auto_stamps() -> None:
    now = lambda: Time(sec=7, nanosec=8)  # noqa: E731
    assert msgyaml.from_yaml(JointState, "{header: {stamp: now}}", now=now).header.stamp == Time(sec=7, nanosec=8)
    auto = msgyaml.from_yaml(JointState, "{header: auto}", now=now).header
    assert (auto.stamp.sec, auto.frame_id) == (7, "")
    with pytest.raises(MessageValueError, match=r"header.stamp: 'now'/'auto' needs a clock"):
        msgyaml.from_yaml(JointState, "{header: {stamp: now}}")


def test_small_types() -> None:
    assert msgyaml.from_yaml(Byte, "{data: 255}").data == b"\xff"
    assert msgyaml.to_dict(Byte(data=b"\x07")) == {"data": 7}
    assert list(msgyaml.from_yaml(ByteMultiArray, "{data: [1, 2, 255]}").data) == [b"\x01", b"\x02", b"\xff"]
    assert msgyaml.from_yaml(UInt64, f"{{data: {2**64 - 1}}}").data == 2**64 - 1
    assert msgyaml.from_yaml(Float32, "{data: 1.5}").data == 1.5
    assert msgyaml.from_yaml(String, "{data: 'it''s'}").data == "it's"


@pytest.mark.parametrize(
    ("msg_type", "text", "match"),
    [
        (JointState, "{foo: 1}", r"sensor_msgs/msg/JointState has no field 'foo' \(fields: header, name, position"),
        (JointState, "{header: {stamps: 1}}", r"header: std_msgs/msg/Header has no field 'stamps'"),
        (JointState, "{velocity: 3}", r"velocity: expected a list of double, got int 3"),
        (JointState, "{velocity: [1.0, abc]}", r"velocity\[1\]: expected a number \(double\), got str 'abc'"),
        (JointState, "{velocity: [true]}", r"velocity\[0\]: expected a number \(double\), got bool True"),
        (JointState, "{name: [1]}", r"name\[0\]: expected a string, got int 1"),
        (JointState, "{header: {stamp: {sec: 1.5}}}", r"header.stamp.sec: expected an integer \(int32\), got float"),
        (JointState, "{header: {stamp: {nanosec: -1}}}", r"header.stamp.nanosec: -1 is out of range for uint32"),
        (JointState, "{header: 3}", r"header: expected a mapping for std_msgs/msg/Header, got int 3"),
        (JointState, "{velocity: [1.0}", r"not valid YAML"),
        (JointState, "[1, 2]", r"must be a YAML mapping .* got list"),
        (JointState, "hello", r"must be a YAML mapping .* got str"),
        (JointState, "{1: 2}", r"has no field 1"),
        (Imu, "{orientation_covariance: [1.0]}", r"orientation_covariance: expected exactly 9 values, got 1"),
        (Bool, "{data: 1}", r"data: expected a boolean \(true/false\), got int 1"),
        (Int8, "{data: 128}", r"data: 128 is out of range for int8 \[-128, 127\]"),
        (Float32, "{data: 1.0e39}", r"data: 1e\+39 is out of range for float"),
        (String, "{data: 5}", r"data: expected a string, got int 5 \(quote it in YAML\)"),
        (Byte, "{data: 256}", r"data: 256 is out of range for octet"),
        (Clock, "{clock: {sec: 1, nanosec: x}}", r"clock.nanosec: expected an integer \(uint32\), got str 'x'"),
    ],
)
def test_bad_values(msg_type: Any, text: str, match: str) -> None:
    with pytest.raises(MessageValueError, match=match):
        msgyaml.from_yaml(msg_type, text)


def test_our_error_is_a_cli_error() -> None:
    assert issubclass(MessageValueError, CliError)  # main.py prints it as one line


# --- truncation (ros2 topic echo --truncate-length / --full-length) -----------------------------
# The expected texts are what rosidl_runtime_py's message_to_yaml / message_to_csv print with the
# same truncate_length (checked against it once; it is not among the wheels).

JOINT_STATE_CUT_2 = """\
header:
  stamp:
    sec: 0
    nanosec: 0
  frame_id: ba...
name:
- ro...
- ro...
- '...'
position: []
velocity:
- 400.0
- 401.0
- '...'
effort: []
"""


def test_truncated_sequences_and_strings_in_yaml() -> None:
    assert msgyaml.to_yaml(joint_state(), truncate_length=2) == JOINT_STATE_CUT_2
    exact = yaml.safe_load(msgyaml.to_yaml(joint_state(), truncate_length=4))  # 4 items: none cut
    assert exact["velocity"] == [400.0, 401.0, 402.0, 403.5]
    assert (exact["name"], exact["header"]["frame_id"]) == (["roto..."] * 4, "base...")
    zero = yaml.safe_load(msgyaml.to_yaml(joint_state(), truncate_length=0))
    assert (zero["name"], zero["velocity"], zero["position"]) == (["..."], ["..."], [])  # an empty one stays empty
    assert zero["header"]["frame_id"] == "..."
    assert msgyaml.to_yaml(String(data="x" * 200), truncate_length=128) == f"data: {'x' * 128}...\n"


def test_truncated_sequences_and_strings_in_csv() -> None:
    assert msgyaml.to_csv(joint_state(), truncate_length=2) == "0,0,ba...,ro...,ro...,...,,400.0,401.0,...,"
    assert msgyaml.to_csv(joint_state(), truncate_length=0) == "0,0,...,...,,...,"
    assert msgyaml.to_csv(joint_state(), truncate_length=128) == msgyaml.to_csv(joint_state())
    odom = msgyaml.to_csv(odometry(), truncate_length=3)
    assert odom == (
        "12,500000000,odo...,bas...,0.0,0.0,1.25,0.0,0.0,0.0,1.0,0.01,0.0,0.0,...,"
        "0.0,0.0,0.0,-0.5,0.0,0.0,0.0,0.0,0.0,..."
    )


def test_truncated_fixed_arrays() -> None:
    data = yaml.safe_load(msgyaml.to_yaml(odometry(), truncate_length=3))
    assert data["pose"]["covariance"] == [0.01, 0.0, 0.0, "..."]  # a numpy float64[36]
    assert data["header"]["frame_id"] == "odo..."
    info = CameraInfo(distortion_model="plumb_bob", d=[0.1, 0.2, 0.3, 0.4, 0.5])
    info.k[0] = 277.0
    data = yaml.safe_load(msgyaml.to_yaml(info, truncate_length=2))
    assert (data["k"], data["d"], data["distortion_model"]) == ([277.0, 0.0, "..."], [0.1, 0.2, "..."], "pl...")
    line = msgyaml.to_csv(info, truncate_length=2)
    assert line.split(",")[5:12] == ["pl...", "0.1", "0.2", "...", "277.0", "0.0", "..."]


def test_no_arr_takes_precedence_over_truncation() -> None:
    assert msgyaml.to_yaml(odometry(), no_arr=True, truncate_length=128) == ODOM_YAML
    data = yaml.safe_load(msgyaml.to_yaml(joint_state(), no_arr=True, truncate_length=1))
    assert (data["velocity"], data["header"]["frame_id"]) == ("<sequence type: double, length: 4>", "b...")
    assert msgyaml.to_csv(odometry(), no_arr=True, truncate_length=1).count("<array type: double[36]>") == 2
    value, slot = msgyaml.select_field(joint_state(), "velocity")
    assert msgyaml.render_value(value, slot, no_arr=True, truncate_length=1) == "<sequence type: double, length: 4>"
    assert msgyaml.render_value(value, slot, no_arr=True, csv=True, truncate_length=1) == (
        "<sequence type: double, length: 4>"
    )


def test_truncated_bytes_array_array_and_numpy() -> None:
    octets = UInt8MultiArray().SLOT_TYPES[1]  # uint8[]
    for value in (bytes(range(10)), bytearray(range(10)), array.array("B", range(10)), np.arange(10, dtype=np.uint8)):
        assert msgyaml.render_value(value, octets, truncate_length=3) == "- 0\n- 1\n- 2\n- '...'", type(value)
        assert msgyaml.render_value(value, octets, csv=True, truncate_length=3) == "0,1,2,...", type(value)
        assert msgyaml.render_value(value, octets, flow_style=True, truncate_length=3) == "[0, 1, 2, '...']"
        assert msgyaml.render_value(value, octets, csv=True) == ",".join(str(i) for i in range(10))
    msg = ByteMultiArray(data=[bytes([i]) for i in range(5)])  # byte[]: a list of 1-byte bytes
    assert msgyaml.to_dict(msg, truncate_length=2)["data"] == [0, 1, "..."]
    assert msgyaml.to_csv(msg, truncate_length=2) == ",0,0,1,..."  # layout: no dims, offset 0


def test_truncation_inside_sequences_of_messages() -> None:
    values = [KeyValue(key="fps", value="30"), KeyValue(key="renderer", value="tiny")]
    status = DiagnosticStatus(name="sim_node", message="camera ok", values=values)
    msg = DiagnosticArray(status=[status] * 3)
    data = msgyaml.to_dict(msg, truncate_length=2)
    assert len(data["status"]) == 3 and data["status"][2] == "..."
    assert data["status"][0]["values"] == [{"key": "fp...", "value": "30"}, {"key": "re...", "value": "ti..."}]
    one = "0,si...,ca...,,fp...,30,re...,ti..."  # level (a byte), name, message, hardware_id, values
    assert msgyaml.to_csv(msg, truncate_length=2) == f"0,0,,{one},{one},..."


def test_truncated_field_selection() -> None:
    value, slot = msgyaml.select_field(joint_state(), "velocity")
    assert msgyaml.render_value(value, slot, truncate_length=2) == "- 400.0\n- 401.0\n- '...'"
    assert msgyaml.render_value(value, slot, csv=True, truncate_length=2) == "400.0,401.0,..."
    value, slot = msgyaml.select_field(joint_state(), "header.frame_id")
    assert msgyaml.render_value(value, slot, truncate_length=4) == "base..."
    assert msgyaml.render_value(value, slot, csv=True, truncate_length=4) == "base..."


def camera_image(width: int = 320, height: int = 240, encoding: str = "rgb8", channels: int = 3) -> Image:
    msg = Image(height=height, width=width, encoding=encoding, step=width * channels)
    msg.header.frame_id = "quad/camera_optical_frame"
    msg.data = (np.arange(width * height * channels) % 251).astype(np.uint8).tobytes()
    return msg


def test_a_camera_image_renders_to_a_short_text() -> None:
    rgb = camera_image()
    depth = Image(height=240, width=320, encoding="32FC1", step=1280)
    depth.header.frame_id = rgb.header.frame_id
    depth.data = np.full(320 * 240, 2.5, dtype=np.float32).tobytes()
    assert (len(rgb.data), len(depth.data)) == (230400, 307200)
    for msg in (rgb, depth):
        text = msgyaml.render_value(msg, None, truncate_length=128)
        line = msgyaml.render_value(msg, None, csv=True, truncate_length=128)
        value, slot = msgyaml.select_field(msg, "data")
        field = msgyaml.render_value(value, slot, truncate_length=128)
        assert len(text) < 1500 and len(line) < 700 and len(field) < 800
        data = yaml.safe_load(text)
        assert data["data"][:128] == list(msg.data[:128]) and data["data"][128:] == ["..."]
        assert (data["width"], data["height"], data["header"]["frame_id"]) == (320, 240, "quad/camera_optical_frame")
        assert line.endswith(",".join(str(b) for b in msg.data[:128]) + ",...")
        assert yaml.safe_load(field) == data["data"]


def test_truncation_cuts_before_converting() -> None:
    """A long array is sliced first; only the kept items become Python values."""
    converted: list[int] = []

    class Watched(np.ndarray):
        def tolist(self) -> Any:
            converted.append(len(self))
            return super().tolist()

    value = np.zeros(230400, dtype=np.uint8).view(Watched)
    slot = Image.SLOT_TYPES[-1]
    msgyaml.render_value(value, slot, truncate_length=128)
    msgyaml.render_value(value, slot, csv=True, truncate_length=128)
    assert converted == [128, 128]


def test_full_length_prints_everything() -> None:
    msg = camera_image(width=40, height=30)  # 3600 bytes, well above 128
    data = yaml.safe_load(msgyaml.render_value(msg, None, truncate_length=None))
    assert data["data"] == list(msg.data) and "..." not in data["data"]
    assert msgyaml.to_yaml(msg) == msgyaml.to_yaml(msg, truncate_length=None)  # None is the default
    assert msgyaml.to_csv(msg, truncate_length=None).split(",")[-3600:] == [str(b) for b in msg.data]
    long = String(data="y" * 1000)
    assert msgyaml.to_yaml(long, truncate_length=None) == f"data: {'y' * 1000}\n"


def test_a_negative_truncate_length_is_a_programming_error() -> None:
    with pytest.raises(ValueError, match=r"truncate_length must be >= 0 or None, got -1"):
        msgyaml.to_yaml(joint_state(), truncate_length=-1)
    with pytest.raises(ValueError, match=r"truncate_length must be >= 0"):
        msgyaml.to_csv(joint_state(), truncate_length=-1)


def _ros2_cut(plain: Any, n: int) -> Any:
    """rosidl_runtime_py's _convert_value rule, applied to our untruncated plain data."""
    if isinstance(plain, str):
        return plain[:n] + "..." if len(plain) > n else plain
    if isinstance(plain, list):
        head = [_ros2_cut(v, n) for v in plain[:n]]
        return [*head, "..."] if len(plain) > n else head
    if isinstance(plain, dict):
        return {k: _ros2_cut(v, n) for k, v in plain.items()}
    return plain


@settings(max_examples=200, deadline=None)
@given(
    n=st.integers(min_value=0, max_value=12),
    names=st.lists(st.text(max_size=15), max_size=15),
    velocity=st.lists(st.floats(allow_nan=False), max_size=15),
    frame=st.text(max_size=15),
    pixels=st.binary(max_size=40),
)
def test_truncation_is_ros2s_rule_at_every_depth(
    n: int, names: list[str], velocity: list[float], frame: str, pixels: bytes
) -> None:
    js = JointState(name=names, velocity=velocity)
    js.header.frame_id = frame
    image = Image(data=pixels)
    image.header.frame_id = frame
    status = DiagnosticStatus(name=frame, values=[KeyValue(key=name, value=frame) for name in names])
    for msg in (js, image, odometry(), DiagnosticArray(status=[status] * (n + 1))):
        assert msgyaml.to_dict(msg, truncate_length=n) == _ros2_cut(msgyaml.to_dict(msg), n)


# --- properties ---------------------------------------------------------------------------------

FIELD_NAMES = st.sampled_from(
    ["header", "stamp", "sec", "nanosec", "frame_id", "name", "position", "velocity", "effort", "pose", "x", "w", "z"]
)
SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
    st.sampled_from(["now", "auto"]),
)
VALUES = st.recursive(
    SCALARS,
    lambda inner: st.one_of(
        st.lists(inner, max_size=5), st.dictionaries(st.one_of(FIELD_NAMES, st.text(max_size=4)), inner, max_size=4)
    ),
    max_leaves=20,
)
TYPES = st.sampled_from([JointState, Odometry, Imu, PoseStamped, Clock, Byte, Int8, Float32, ByteMultiArray])


@settings(max_examples=400, deadline=None)
@given(msg_type=TYPES, data=st.dictionaries(FIELD_NAMES, VALUES, max_size=5), with_clock=st.booleans())
def test_random_dicts_fail_only_with_our_error(msg_type: Any, data: dict[str, Any], with_clock: bool) -> None:
    now = (lambda: Time(sec=1)) if with_clock else None
    try:
        msg = msgyaml.from_dict(msg_type, data, now=now)
    except MessageValueError:
        return
    # Whatever was accepted is a valid message that prints and reads back the same. Compared as
    # text: a NaN field reads back as NaN, which == would call different (hypothesis found one).
    text = msgyaml.to_yaml(msg)
    assert msgyaml.to_yaml(msgyaml.from_yaml(msg_type, text)) == text


@settings(max_examples=300, deadline=None)
@given(msg_type=TYPES, text=st.text(max_size=40))
def test_random_text_fails_only_with_our_error(msg_type: Any, text: str) -> None:
    try:
        msgyaml.from_yaml(msg_type, text)
    except MessageValueError:
        pass
