"""Write-then-read round trips of every contract message, and the decoders' refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from sensor_msgs.msg import JointState

from quad_msgs_bridge import conversions as cv
from quad_msgs_bridge.errors import MessageError

NAMES = ("rotor_0", "rotor_1", "rotor_2", "rotor_3")
QUAT = np.array([0.1, -0.2, 0.3, math.sqrt(1 - 0.14)])  # unit, xyzw


# --- stamps --------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("ns", "sec", "nanosec"),
    [
        (0, 0, 0),
        (1, 0, 1),
        (999_999_999, 0, 999_999_999),
        (1_000_000_000, 1, 0),
        (12_002_000_000, 12, 2_000_000),
        (1_700_000_000_123_456_789, 1_700_000_000, 123_456_789),  # wall-clock-sized
        ((2**31 - 1) * cv.NS + 999_999_999, 2**31 - 1, 999_999_999),  # the largest int32 sec
    ],
)
def test_stamp_round_trip(ns: int, sec: int, nanosec: int) -> None:
    stamp = cv.ns_to_stamp(ns)
    assert isinstance(stamp, Time)
    assert (stamp.sec, stamp.nanosec) == (sec, nanosec)
    back = cv.stamp_to_ns(stamp)
    assert back == ns and isinstance(back, int)


def test_stamp_to_ns_is_exact_where_float_seconds_are_not() -> None:
    ns = 2**60 + 7  # > 2**53: a float of seconds would lose the last nanoseconds
    assert cv.stamp_to_ns(cv.ns_to_stamp(ns)) == ns


def test_clock_msg() -> None:
    msg = cv.clock_msg(3_500_000_000)
    assert (msg.clock.sec, msg.clock.nanosec) == (3, 500_000_000)


# --- imu -----------------------------------------------------------------------------------------


def test_imu_without_orientation_round_trip() -> None:
    msg = cv.imu_msg(stamp_ns=2_000_000, angular_velocity=[0.1, -0.2, 0.3], linear_acceleration=(0.0, 0.5, 9.81))
    assert msg.header.frame_id == "imu_link"
    assert msg.orientation_covariance[0] == -1.0  # REP-145: no orientation
    reading = cv.read_imu(msg)
    assert reading.stamp_ns == 2_000_000
    assert reading.orientation is None
    assert reading.angular_velocity.tolist() == [0.1, -0.2, 0.3]
    assert reading.linear_acceleration.tolist() == [0.0, 0.5, 9.81]


def test_imu_with_orientation_round_trip() -> None:
    msg = cv.imu_msg(
        stamp_ns=4_000_000,
        angular_velocity=np.array([1.0, 2.0, 3.0]),
        linear_acceleration=np.zeros(3),
        orientation=QUAT,
        frame_id="base_link",
    )
    assert msg.header.frame_id == "base_link"
    assert msg.orientation_covariance[0] != -1.0
    reading = cv.read_imu(msg)
    assert reading.orientation is not None
    assert np.array_equal(reading.orientation, QUAT)
    assert reading.stamp_ns == 4_000_000


@pytest.mark.parametrize("field", ["angular_velocity", "linear_acceleration", "orientation"])
@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_read_imu_rejects_non_finite(field: str, bad: float) -> None:
    msg = cv.imu_msg(stamp_ns=0, angular_velocity=[0, 0, 0], linear_acceleration=[0, 0, 9.81], orientation=[0, 0, 0, 1])
    getattr(msg, field).x = bad
    with pytest.raises(MessageError, match=r"^Imu message holds NaN or Inf$"):
        cv.read_imu(msg)


def test_read_imu_ignores_the_orientation_it_does_not_carry() -> None:
    msg = cv.imu_msg(stamp_ns=0, angular_velocity=[0, 0, 0], linear_acceleration=[0, 0, 9.81])
    msg.orientation.x = math.nan  # unused when covariance[0] = -1
    assert cv.read_imu(msg).orientation is None


# --- odometry ------------------------------------------------------------------------------------


def test_odometry_round_trip() -> None:
    msg = cv.odometry_msg(
        stamp_ns=1_234_000_000,
        position=[0.0, 0.0, 1.0],
        orientation=QUAT,
        linear_velocity=[0.1, 0.2, 0.3],
        angular_velocity=[-1.0, 0.0, 1.0],
    )
    assert msg.header.frame_id == "odom"  # pose in the world frame
    assert msg.child_frame_id == "base_link"  # twist in the body frame
    r = cv.read_odometry(msg)
    assert r.stamp_ns == 1_234_000_000
    assert r.position.tolist() == [0.0, 0.0, 1.0]
    assert np.array_equal(r.orientation, QUAT)
    assert r.linear_velocity.tolist() == [0.1, 0.2, 0.3]
    assert r.angular_velocity.tolist() == [-1.0, 0.0, 1.0]


def test_read_odometry_rejects_nan() -> None:
    msg = cv.odometry_msg(
        stamp_ns=0, position=[0, 0, 1], orientation=[0, 0, 0, 1], linear_velocity=[0, 0, 0], angular_velocity=[0, 0, 0]
    )
    msg.twist.twist.angular.z = math.nan
    with pytest.raises(MessageError, match=r"^Odometry message holds NaN or Inf$"):
        cv.read_odometry(msg)


def test_odometry_velocity_is_the_twist_rotated_into_the_world() -> None:
    from quad_msgs_bridge.rotations import euler_to_matrix, euler_to_quaternion

    roll, pitch, yaw = 0.3, -0.2, 2.0
    q = euler_to_quaternion(roll, pitch, yaw)
    body = [0.4, -1.1, 0.25]
    msg = cv.odometry_msg(
        stamp_ns=7_000_000, position=[1, 2, 3], orientation=q, linear_velocity=body, angular_velocity=[0, 0, 0]
    )
    stamp, world = cv.odometry_velocity(msg)
    assert stamp == 7_000_000
    assert world == pytest.approx(euler_to_matrix(roll, pitch, yaw) @ np.array(body), abs=1e-12)
    msg.pose.pose.orientation.w *= 3.0  # the norm cancels out, as in every reader of a quaternion
    assert cv.odometry_velocity(msg)[1] != pytest.approx(world, abs=1e-3)  # not a unit quaternion now ...
    unit = cv.odometry_msg(
        stamp_ns=0, position=[0, 0, 0], orientation=[0, 0, 0, 2.0], linear_velocity=body, angular_velocity=[0, 0, 0]
    )
    assert cv.odometry_velocity(unit)[1] == pytest.approx(body)  # ... but a scaled identity still is one
    msg.twist.twist.linear.y = math.inf
    with pytest.raises(MessageError, match=r"^Odometry message holds NaN or Inf$"):
        cv.odometry_velocity(msg)
    zero = cv.odometry_msg(
        stamp_ns=0, position=[0, 0, 0], orientation=[0, 0, 0, 0], linear_velocity=body, angular_velocity=[0, 0, 0]
    )
    with pytest.raises(MessageError, match=r"^Odometry orientation is all zeros$"):
        cv.odometry_velocity(zero)


# --- rotor speeds --------------------------------------------------------------------------------


def test_speeds_round_trip() -> None:
    speeds = np.array([411.64, 400.0, 420.5, 0.0])
    msg = cv.speeds_msg(stamp_ns=6_000_000, names=NAMES, speeds=speeds)
    assert list(msg.name) == list(NAMES)
    assert msg.header.frame_id == "base_link"
    stamp, back = cv.read_speeds(msg, NAMES)
    assert stamp == 6_000_000
    assert np.array_equal(back, speeds)


def test_empty_name_list_is_accepted_in_contract_order() -> None:
    msg = JointState()
    msg.velocity = [1.0, 2.0, 3.0, 4.0]
    stamp, speeds = cv.read_speeds(msg, NAMES)
    assert stamp == 0
    assert speeds.tolist() == [1.0, 2.0, 3.0, 4.0]
    assert cv.read_speeds(cv.speeds_msg(stamp_ns=0, names=[], speeds=[1, 2, 3, 4]), NAMES)[1].tolist() == [1, 2, 3, 4]


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_read_speeds_rejects_non_finite(bad: float) -> None:
    msg = cv.speeds_msg(stamp_ns=0, names=NAMES, speeds=[400.0, bad, 400.0, 400.0])
    with pytest.raises(MessageError, match=r"^rotor speeds hold NaN or Inf$"):
        cv.read_speeds(msg, NAMES)


@pytest.mark.parametrize("count", [0, 3, 5])
def test_read_speeds_rejects_wrong_count(count: int) -> None:
    msg = cv.speeds_msg(stamp_ns=0, names=[], speeds=[400.0] * count)
    with pytest.raises(MessageError, match=rf"^expected 4 rotor speeds, got {count}$"):
        cv.read_speeds(msg, NAMES)


def test_read_speeds_rejects_wrong_name_order() -> None:
    swapped = ["rotor_1", "rotor_0", "rotor_2", "rotor_3"]
    msg = cv.speeds_msg(stamp_ns=0, names=swapped, speeds=[400.0] * 4)
    with pytest.raises(
        MessageError,
        match=r"^rotor names must be \['rotor_0', 'rotor_1', 'rotor_2', 'rotor_3'\] in that order, "
        r"got \['rotor_1', 'rotor_0', 'rotor_2', 'rotor_3'\]$",
    ):
        cv.read_speeds(msg, NAMES)


def test_read_speeds_rejects_a_partial_name_list() -> None:
    msg = cv.speeds_msg(stamp_ns=0, names=NAMES[:2], speeds=[400.0] * 4)
    with pytest.raises(MessageError, match=r"rotor names must be"):
        cv.read_speeds(msg, NAMES)


def test_read_speeds_rejects_negative_speeds() -> None:
    msg = cv.speeds_msg(stamp_ns=0, names=NAMES, speeds=[400.0, -1.25, 400.0, 400.0])
    with pytest.raises(
        MessageError, match=r"^rotor speeds must be >= 0 rad/s, got \[400\.0, -1\.25, 400\.0, 400\.0\]$"
    ):
        cv.read_speeds(msg, NAMES)


# --- setpoint ------------------------------------------------------------------------------------


def test_setpoint_round_trip() -> None:
    roll = math.radians(10.0)
    q = [math.sin(roll / 2), 0.0, 0.0, math.cos(roll / 2)]
    msg = cv.setpoint_msg(stamp_ns=5_000_000_000, altitude=1.5, orientation=q)
    assert msg.header.frame_id == "odom"
    r = cv.read_setpoint(msg)
    assert r.stamp_ns == 5_000_000_000
    assert r.altitude == 1.5
    assert np.allclose(r.orientation, q, atol=1e-15)


def test_read_setpoint_normalises_a_nearly_unit_quaternion() -> None:
    msg = cv.setpoint_msg(stamp_ns=0, altitude=1.0, orientation=[0.0, 0.0, 0.0, 1.0005])
    assert np.linalg.norm(cv.read_setpoint(msg).orientation) == pytest.approx(1.0, abs=1e-15)


@pytest.mark.parametrize(("q", "norm"), [([0, 0, 0, 0], "0.0000"), ([0, 0, 0, 2], "2.0000"), ([1, 1, 0, 0], "1.4142")])
def test_read_setpoint_rejects_non_unit_quaternions(q: list[float], norm: str) -> None:
    msg = cv.setpoint_msg(stamp_ns=0, altitude=1.0, orientation=q)
    with pytest.raises(MessageError, match=rf"^setpoint orientation must be a unit quaternion, norm is {norm}$"):
        cv.read_setpoint(msg)


def test_read_setpoint_rejects_nan() -> None:
    msg = cv.setpoint_msg(stamp_ns=0, altitude=math.nan, orientation=[0, 0, 0, 1])
    with pytest.raises(MessageError, match=r"^setpoint holds NaN or Inf$"):
        cv.read_setpoint(msg)
    msg = cv.setpoint_msg(stamp_ns=0, altitude=1.0, orientation=[math.nan, 0, 0, 1])
    with pytest.raises(MessageError, match=r"NaN or Inf"):
        cv.read_setpoint(msg)


def test_navsatfix_msg() -> None:
    msg = cv.navsatfix_msg(
        stamp_ns=2_000_000_000, latitude=47.5, longitude=8.5, altitude=501.0, covariance_diagonal=[9.0, 9.0, 36.0]
    )
    assert (msg.header.stamp.sec, msg.header.frame_id) == (2, "gps_link")
    assert (msg.latitude, msg.longitude, msg.altitude) == (47.5, 8.5, 501.0)
    assert list(msg.position_covariance) == [9.0, 0.0, 0.0, 0.0, 9.0, 0.0, 0.0, 0.0, 36.0]
    assert msg.position_covariance_type == msg.COVARIANCE_TYPE_DIAGONAL_KNOWN
    assert (msg.status.status, msg.status.service) == (msg.status.STATUS_FIX, msg.status.SERVICE_GPS)


def test_gps_velocity_and_air_pressure_msgs() -> None:
    vel = cv.gps_velocity_msg(stamp_ns=5, velocity_enu=[1.0, -2.0, 0.5])
    assert (vel.header.frame_id, vel.twist.linear.x, vel.twist.linear.y, vel.twist.linear.z) == ("odom", 1.0, -2.0, 0.5)
    p = cv.air_pressure_msg(stamp_ns=5, pressure=95_000.5, variance=31.25)
    assert (p.header.stamp.nanosec, p.fluid_pressure, p.variance) == (5, 95_000.5, 31.25)


def test_colour_and_depth_images_round_trip_with_rows_packed() -> None:
    rgb = np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3)
    msg = cv.image_msg(stamp_ns=1_500_000_000, pixels=rgb, encoding="rgb8")
    assert (msg.width, msg.height, msg.step, msg.is_bigendian, msg.encoding) == (3, 2, 9, 0, "rgb8")
    assert msg.header.frame_id == "camera_optical" and cv.stamp_to_ns(msg.header.stamp) == 1_500_000_000
    np.testing.assert_array_equal(cv.image_pixels(msg), rgb)
    depth = np.array([[1.0, np.inf], [0.25, 3.5]], dtype=np.float32)
    msg = cv.image_msg(stamp_ns=0, pixels=depth, encoding="32FC1")
    assert (msg.step, len(msg.data)) == (8, 16)
    np.testing.assert_array_equal(cv.image_pixels(msg), depth)


@pytest.mark.parametrize(
    ("pixels", "encoding", "match"),
    [
        (np.zeros((2, 3, 3), np.uint8), "bgr8", r"image encoding 'bgr8' is not one the camera writes"),
        (np.zeros((2, 3), np.uint8), "rgb8", r"rgb8 image: got pixels of dtype uint8 and shape \(2, 3\)"),
        (np.zeros((2, 3, 4), np.uint8), "rgb8", r"rgb8 image: got pixels of dtype uint8 and shape \(2, 3, 4\)"),
        (np.zeros((2, 3), np.float64), "32FC1", r"32FC1 image: got pixels of dtype float64"),
    ],
)
def test_image_msg_refuses_pixels_that_do_not_fit_the_encoding(pixels: np.ndarray, encoding: str, match: str) -> None:
    with pytest.raises(MessageError, match=match):
        cv.image_msg(stamp_ns=0, pixels=pixels, encoding=encoding)


def test_image_pixels_refuses_what_it_cannot_read() -> None:
    msg = cv.image_msg(stamp_ns=0, pixels=np.zeros((2, 3), np.float32), encoding="32FC1")
    msg.step = 13
    with pytest.raises(MessageError, match=r"32FC1 image 3x2: step 13 and 24 bytes of data, expected step 12 and 24"):
        cv.image_pixels(msg)
    msg.step, msg.is_bigendian = 12, 1
    with pytest.raises(MessageError, match="32FC1 image: big-endian data is not supported"):
        cv.image_pixels(msg)
    msg.encoding = "mono16"
    with pytest.raises(
        MessageError, match=r"image encoding 'mono16' is not supported \(allowed: \['rgb8', '32FC1'\]\)"
    ):
        cv.image_pixels(msg)


def test_camera_info_carries_the_pinhole_row_major() -> None:
    k = (100.0, 0.0, 160.0, 0.0, 100.0, 119.0, 0.0, 0.0, 1.0)
    p = (100.0, 0.0, 160.0, 0.0, 0.0, 100.0, 119.0, 0.0, 0.0, 0.0, 1.0, 0.0)
    msg = cv.camera_info_msg(stamp_ns=7, width=320, height=240, k=k, p=p)
    assert (msg.width, msg.height, msg.distortion_model, msg.header.frame_id) == (
        320,
        240,
        "plumb_bob",
        "camera_optical",
    )
    assert tuple(msg.k) == k and tuple(msg.p) == p and tuple(msg.d) == (0.0,) * 5
    assert tuple(msg.r) == (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)


def test_a_no_fix_covariance_says_so_and_a_real_one_does_not() -> None:
    from geometry_msgs.msg import PoseWithCovarianceStamped

    msg = PoseWithCovarianceStamped()
    assert not cv.is_no_fix(msg.pose.covariance)  # all zeros: a pose of unknown covariance
    msg.pose.covariance = cv.no_fix_covariance()
    assert cv.is_no_fix(msg.pose.covariance)
    assert list(msg.pose.covariance) == [-1.0] + [0.0] * 35
    assert not cv.is_no_fix([1e-4] + [0.0] * 35)
