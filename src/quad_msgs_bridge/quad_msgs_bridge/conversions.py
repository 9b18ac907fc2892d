"""ROS messages <-> numbers, for the nodes of both packages.

Decoders validate against the contract and raise MessageError with one clear
line; they never return NaN. Quaternions are (x, y, z, w), stamps integer ns.
Each decoder comes in two forms: ``*_values`` gives plain floats in named
tuples (what the nodes use on every step: numpy's per-call cost is larger than
the arithmetic on a 3-vector), ``read_*`` the same values as numpy arrays.
The encoders build their messages with fastmsg (no rosidl constructor).
"""

from __future__ import annotations

import array
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, TwistStamped, Vector3
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, FluidPressure, Image, Imu, JointState, NavSatFix
from std_msgs.msg import Header
from tf2_msgs.msg import TFMessage
from trajectory_msgs.msg import MultiDOFJointTrajectory

from . import fastmsg
from .contract import BODY_FRAME, CAMERA_FRAME, GPS_FRAME, IMU_FRAME, TRAJECTORY_JOINT, WORLD_FRAME
from .errors import MessageError

NS = 1_000_000_000

# What the encoders take: any sequence of floats, numpy arrays included.
Vector = Sequence[float] | np.ndarray

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]

_isfinite = math.isfinite

# An estimator's answer to a frame in which it saw nothing (contract.ESTIMATE_ODOM's note): the
# pose covariance with a negative first entry, REP-145's convention for "no estimate".
NO_FIX_VARIANCE = -1.0


def no_fix_covariance() -> list[float]:
    """The 36 entries of a "no fix" pose covariance: -1 first, 0 elsewhere."""
    return [NO_FIX_VARIANCE] + [0.0] * 35


def is_no_fix(covariance: Sequence[float] | np.ndarray) -> bool:
    """Whether a pose covariance (36 entries, row-major) says "no fix for this frame"."""
    return bool(float(covariance[0]) < 0.0)


def ns_to_stamp(ns: int) -> Time:
    sec, nanosec = divmod(ns, NS)
    return fastmsg.stamp(sec, nanosec)


def stamp_to_ns(stamp: Time) -> int:
    return stamp._sec * NS + stamp._nanosec  # slots, as in the decoders below


def clock_msg(ns: int) -> Clock:
    sec, nanosec = divmod(ns, NS)
    return fastmsg.clock(sec, nanosec)


def _header(stamp_ns: int, frame_id: str) -> Header:
    sec, nanosec = divmod(stamp_ns, NS)
    return fastmsg.header(sec, nanosec, frame_id)


def _finite(values: Sequence[float]) -> bool:
    return all(map(_isfinite, values))


def _vector3(v: Vector) -> Vector3:
    return fastmsg.vector3(float(v[0]), float(v[1]), float(v[2]))


def _quaternion(q: Vector) -> Quat:
    x, y, z, w = q
    return (float(x), float(y), float(z), float(w))


# -- imu ----------------------------------------------------------------------------------------


class ImuValues(NamedTuple):
    stamp_ns: int
    angular_velocity: Vec3  # rad/s, imu_link
    linear_acceleration: Vec3  # specific force, m/s^2, imu_link
    orientation: Quat | None  # xyzw, None when the message carries none


@dataclass(frozen=True)
class ImuReading:
    stamp_ns: int
    angular_velocity: np.ndarray  # rad/s, imu_link
    linear_acceleration: np.ndarray  # specific force, m/s^2, imu_link
    orientation: np.ndarray | None  # xyzw, None when the message carries none


def imu_msg(
    *,
    stamp_ns: int,
    angular_velocity: Vector,
    linear_acceleration: Vector,
    orientation: Vector | None = None,
    frame_id: str = IMU_FRAME,
) -> Imu:
    """orientation None: REP-145's "no orientation estimate" (orientation_covariance[0] = -1)."""
    return fastmsg.imu(
        _header(stamp_ns, frame_id),
        _vector3(angular_velocity),
        _vector3(linear_acceleration),
        None if orientation is None else _quaternion(orientation),
    )


def imu_values(msg: Imu) -> ImuValues:
    # Written out, and read from the slots behind rosidl's properties (field x lives in _x,
    # test_conversions checks it against the properties): this runs twice per step, where a
    # helper or property call costs more than the number it returns.
    g, a = msg._angular_velocity, msg._linear_acceleration
    gyro, acc = (g._x, g._y, g._z), (a._x, a._y, a._z)
    if msg._orientation_covariance[0] != -1.0:
        q = msg._orientation
        orientation: Quat | None = (q._x, q._y, q._z, q._w)
        finite = all(map(_isfinite, gyro + acc + orientation))  # type: ignore[operator]
    else:
        orientation = None
        finite = all(map(_isfinite, gyro + acc))
    if not finite:
        raise MessageError("Imu message holds NaN or Inf")
    stamp = msg._header._stamp
    return ImuValues(stamp._sec * NS + stamp._nanosec, gyro, acc, orientation)


def read_imu(msg: Imu) -> ImuReading:
    v = imu_values(msg)
    orientation = None if v.orientation is None else np.array(v.orientation)
    return ImuReading(v.stamp_ns, np.array(v.angular_velocity), np.array(v.linear_acceleration), orientation)


# -- odometry -----------------------------------------------------------------------------------


class OdometryValues(NamedTuple):
    stamp_ns: int
    position: Vec3  # m, odom (world)
    orientation: Quat  # xyzw, body in world
    linear_velocity: Vec3  # m/s, base_link
    angular_velocity: Vec3  # rad/s, base_link


@dataclass(frozen=True)
class OdometryReading:
    stamp_ns: int
    position: np.ndarray  # m, odom (world)
    orientation: np.ndarray  # xyzw, body in world
    linear_velocity: np.ndarray  # m/s, base_link
    angular_velocity: np.ndarray  # rad/s, base_link


def odometry_msg(
    *,
    stamp_ns: int,
    position: Vector,
    orientation: Vector,
    linear_velocity: Vector,
    angular_velocity: Vector,
    child_frame_id: str = BODY_FRAME,
) -> Odometry:
    where = fastmsg.pose(
        fastmsg.point(float(position[0]), float(position[1]), float(position[2])),
        fastmsg.quaternion(*_quaternion(orientation)),
    )
    return fastmsg.odometry(
        _header(stamp_ns, WORLD_FRAME),
        child_frame_id,
        where,
        _vector3(linear_velocity),
        _vector3(angular_velocity),
    )


def odometry_values(msg: Odometry) -> OdometryValues:
    pose, twist = msg._pose._pose, msg._twist._twist  # slots, as in imu_values
    p, q, v, w = pose._position, pose._orientation, twist._linear, twist._angular
    position, orientation = (p._x, p._y, p._z), (q._x, q._y, q._z, q._w)
    linear, angular = (v._x, v._y, v._z), (w._x, w._y, w._z)
    if not all(map(_isfinite, position + orientation + linear + angular)):
        raise MessageError("Odometry message holds NaN or Inf")
    stamp = msg._header._stamp
    return OdometryValues(stamp._sec * NS + stamp._nanosec, position, orientation, linear, angular)


def odometry_velocity(msg: Odometry) -> tuple[int, Vec3]:
    """The stamp and the world velocity R(q) v of an odometry (its twist is in base_link), and no more.

    For a reader that wants the vehicle's velocity alone (the filter's acceleration compensation):
    a fifth of odometry_values and the rotation, read from the slots."""
    q, v = msg._pose._pose._orientation, msg._twist._twist._linear
    x, y, z, w = q._x, q._y, q._z, q._w
    u, b, c = v._x, v._y, v._z
    if not (_isfinite(x + y + z + w) and _isfinite(u + b + c)):
        raise MessageError("Odometry message holds NaN or Inf")
    n = x * x + y * y + z * z + w * w
    if n == 0.0:
        raise MessageError("Odometry orientation is all zeros")
    s = 2.0 / n
    xx, yy, zz, xy, xz, yz = s * x * x, s * y * y, s * z * z, s * x * y, s * x * z, s * y * z
    wx, wy, wz = s * w * x, s * w * y, s * w * z
    stamp = msg._header._stamp
    return stamp._sec * NS + stamp._nanosec, (
        (1.0 - yy - zz) * u + (xy - wz) * b + (xz + wy) * c,
        (xy + wz) * u + (1.0 - xx - zz) * b + (yz - wx) * c,
        (xz - wy) * u + (yz + wx) * b + (1.0 - xx - yy) * c,
    )


def read_odometry(msg: Odometry) -> OdometryReading:
    v = odometry_values(msg)
    return OdometryReading(
        v.stamp_ns,
        np.array(v.position),
        np.array(v.orientation),
        np.array(v.linear_velocity),
        np.array(v.angular_velocity),
    )


# -- rotor speeds -------------------------------------------------------------------------------


# -- tf ------------------------------------------------------------------------------------------


class FramePose(NamedTuple):
    """One frame in another: its origin (m) and orientation (x, y, z, w), as a TransformStamped has them."""

    child: str
    translation: Vec3
    rotation: Quat


def tf_msg(*, stamp_ns: int, frames: Sequence[tuple[str, FramePose]]) -> TFMessage:
    """A TFMessage of (parent, frame) pairs, every transform stamped ``stamp_ns``."""
    sec, nanosec = divmod(stamp_ns, NS)
    return fastmsg.tf_message(
        [
            fastmsg.transform_stamped(
                fastmsg.header(sec, nanosec, parent),
                f.child,
                fastmsg.transform(fastmsg.vector3(*f.translation), fastmsg.quaternion(*f.rotation)),
            )
            for parent, f in frames
        ]
    )


def speeds_msg(*, stamp_ns: int, names: Sequence[str], speeds: Vector) -> JointState:
    return fastmsg.joint_state(
        _header(stamp_ns, BODY_FRAME),
        list(names),
        [float(s) for s in speeds],
    )


def speeds_values(msg: JointState, names: Sequence[str]) -> tuple[int, list[float]]:
    """Validate a rotor speed message against the contract: rad/s, one per rotor, in order.

    ``name`` may be empty (then the order is the contract's); if given it must
    match exactly, so a client with its rotors numbered differently is told.
    """
    velocity, given = msg._velocity, msg._name  # slots, as in imu_values
    n = len(names)
    if len(velocity) != n:
        raise MessageError(f"expected {n} rotor speeds, got {len(velocity)}")
    if len(given) and list(given) != list(names):
        raise MessageError(f"rotor names must be {list(names)} in that order, got {list(given)}")
    speeds = velocity.tolist() if type(velocity) is array.array else [float(v) for v in velocity]
    if not _finite(speeds):
        raise MessageError("rotor speeds hold NaN or Inf")
    if min(speeds) < 0.0:
        raise MessageError(f"rotor speeds must be >= 0 rad/s, got {[round(v, 3) for v in speeds]}")
    return stamp_to_ns(msg._header._stamp), speeds


def read_speeds(msg: JointState, names: Sequence[str]) -> tuple[int, np.ndarray]:
    """speeds_values, the speeds as an array."""
    stamp_ns, speeds = speeds_values(msg, names)
    return stamp_ns, np.array(speeds)


# -- setpoint -----------------------------------------------------------------------------------


class SetpointValues(NamedTuple):
    stamp_ns: int
    altitude: float  # m
    orientation: Quat  # xyzw, normalised


@dataclass(frozen=True)
class SetpointReading:
    stamp_ns: int
    altitude: float  # m
    orientation: np.ndarray  # xyzw


def setpoint_msg(*, stamp_ns: int, altitude: float, orientation: Vector, x: float = 0.0, y: float = 0.0) -> PoseStamped:
    """x, y (m, odom) are carried for controllers that hold a position; ours holds altitude and attitude."""
    where = fastmsg.pose(
        fastmsg.point(float(x), float(y), float(altitude)), fastmsg.quaternion(*_quaternion(orientation))
    )
    return fastmsg.pose_stamped(_header(stamp_ns, WORLD_FRAME), where)


def setpoint_values(msg: PoseStamped) -> SetpointValues:
    pose = msg._pose  # slots, as in imu_values
    o = pose._orientation
    x, y, qz, w = o._x, o._y, o._z, o._w
    z = float(pose._position._z)
    if not (_isfinite(x) and _isfinite(y) and _isfinite(qz) and _isfinite(w) and _isfinite(z)):
        raise MessageError("setpoint holds NaN or Inf")
    norm = math.hypot(x, y, qz, w)
    if abs(norm - 1.0) > 1e-3:
        raise MessageError(f"setpoint orientation must be a unit quaternion, norm is {norm:.4f}")
    stamp = msg._header._stamp
    return SetpointValues(stamp._sec * NS + stamp._nanosec, z, (x / norm, y / norm, qz / norm, w / norm))


def read_setpoint(msg: PoseStamped) -> SetpointReading:
    v = setpoint_values(msg)
    return SetpointReading(v.stamp_ns, v.altitude, np.array(v.orientation))


# -- the position reference (command/trajectory) ----------------------------------------------------


class TrajectoryValues(NamedTuple):
    stamp_ns: int
    position: Vec3  # m, odom
    velocity: Vec3  # m/s, odom
    acceleration: Vec3  # m/s^2, odom
    yaw: float  # rad, the heading of the point's rotation (ZYX)
    yaw_rate: float  # rad/s, the velocity's angular z


_JOINTS = [TRAJECTORY_JOINT]


def trajectory_msg(
    *, stamp_ns: int, position: Vector, velocity: Vector, acceleration: Vector, yaw: float, yaw_rate: float = 0.0
) -> MultiDOFJointTrajectory:
    """One reference point for now: position and heading as the transform, velocity and acceleration as twists."""
    px, py, pz = position
    vx, vy, vz = velocity
    ax, ay, az = acceleration
    half = 0.5 * float(yaw)
    vector3 = fastmsg.vector3
    sec, nanosec = divmod(stamp_ns, NS)
    return fastmsg.multi_dof_trajectory(
        fastmsg.header(sec, nanosec, WORLD_FRAME),
        list(_JOINTS),
        fastmsg.transform(
            vector3(float(px), float(py), float(pz)), fastmsg.quaternion(0.0, 0.0, math.sin(half), math.cos(half))
        ),
        fastmsg.twist(vector3(float(vx), float(vy), float(vz)), vector3(0.0, 0.0, float(yaw_rate))),
        fastmsg.twist(vector3(float(ax), float(ay), float(az)), vector3(0.0, 0.0, 0.0)),
    )


def trajectory_values(msg: MultiDOFJointTrajectory) -> TrajectoryValues:
    """The first point of the first joint (RotorS's controllers read it the same way).

    Velocities and accelerations may be left empty (a position-only waypoint, as RotorS's
    waypoint publisher sends): they read as zero.
    """
    points = msg._points
    if not points:
        raise MessageError("trajectory holds no point")
    point = points[0]
    if not point._transforms:
        raise MessageError("trajectory point holds no transform")
    tf = point._transforms[0]
    p, q = tf._translation, tf._rotation
    position = (p._x, p._y, p._z)
    qx, qy, qz, qw = q._x, q._y, q._z, q._w
    velocity, yaw_rate = (0.0, 0.0, 0.0), 0.0
    acceleration = (0.0, 0.0, 0.0)
    if point._velocities:
        tw = point._velocities[0]
        velocity, yaw_rate = (tw._linear._x, tw._linear._y, tw._linear._z), tw._angular._z
    if point._accelerations:
        tw = point._accelerations[0]
        acceleration = (tw._linear._x, tw._linear._y, tw._linear._z)
    if not all(map(_isfinite, (*position, qx, qy, qz, qw, *velocity, yaw_rate, *acceleration))):
        raise MessageError("trajectory holds NaN or Inf")
    norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    if abs(norm - 1.0) > 1e-3:
        raise MessageError(f"trajectory rotation must be a unit quaternion, norm is {norm:.4f}")
    yaw = math.atan2(2.0 * (qw * qz + qx * qy), qw * qw + qx * qx - qy * qy - qz * qz)
    stamp = msg._header._stamp
    return TrajectoryValues(stamp._sec * NS + stamp._nanosec, position, velocity, acceleration, yaw, yaw_rate)


# -- the optional sensors: GPS and barometer (encoders only; readers are other people's code) ---------

# sensor_msgs/NavSatStatus: a fix from GPS alone.
_STATUS_FIX = 0
_SERVICE_GPS = 1
_COVARIANCE_DIAGONAL_KNOWN = 2


def navsatfix_msg(
    *,
    stamp_ns: int,
    latitude: float,
    longitude: float,
    altitude: float,
    covariance_diagonal: Vector,
    frame_id: str = GPS_FRAME,
) -> NavSatFix:
    """latitude, longitude in deg, altitude in m above the WGS-84 ellipsoid; covariance ENU m^2."""
    msg = NavSatFix()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = frame_id
    msg.status.status = _STATUS_FIX
    msg.status.service = _SERVICE_GPS
    msg.latitude, msg.longitude, msg.altitude = float(latitude), float(longitude), float(altitude)
    cov = [0.0] * 9
    cov[0], cov[4], cov[8] = (float(c) for c in covariance_diagonal)
    msg.position_covariance = cov
    msg.position_covariance_type = _COVARIANCE_DIAGONAL_KNOWN
    return msg


def gps_velocity_msg(*, stamp_ns: int, velocity_enu: Vector) -> TwistStamped:
    """The receiver's velocity, m/s, in the world frame (ENU)."""
    msg = TwistStamped()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = WORLD_FRAME
    msg.twist.linear = _vector3(velocity_enu)
    return msg


def air_pressure_msg(*, stamp_ns: int, pressure: float, variance: float, frame_id: str = BODY_FRAME) -> FluidPressure:
    """Static pressure in Pa (FluidPressure's unit), variance in Pa^2."""
    msg = FluidPressure()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = frame_id
    msg.fluid_pressure = float(pressure)
    msg.variance = float(variance)
    return msg


# -- camera -------------------------------------------------------------------

# encoding -> (numpy dtype, channels): what the camera publishes (sensor_msgs/image_encodings.h names).
IMAGE_ENCODINGS: dict[str, tuple[np.dtype, int]] = {
    "rgb8": (np.dtype(np.uint8), 3),
    "32FC1": (np.dtype("<f4"), 1),
}


def image_msg(*, stamp_ns: int, pixels: np.ndarray, encoding: str, frame_id: str = CAMERA_FRAME) -> Image:
    """An Image of ``pixels``: (H, W, 3) uint8 for rgb8, (H, W) float32 for 32FC1; little endian, rows packed."""
    if encoding not in IMAGE_ENCODINGS:
        allowed = list(IMAGE_ENCODINGS)
        raise MessageError(f"image encoding {encoding!r} is not one the camera writes (allowed: {allowed})")
    dtype, channels = IMAGE_ENCODINGS[encoding]
    shape = pixels.shape
    if pixels.dtype != dtype or len(shape) != (3 if channels > 1 else 2) or (channels > 1 and shape[2] != channels):
        raise MessageError(f"{encoding} image: got pixels of dtype {pixels.dtype} and shape {shape}")
    msg = Image()
    msg.header = _header(stamp_ns, frame_id)
    msg.height, msg.width = int(shape[0]), int(shape[1])
    msg.encoding = encoding
    msg.is_bigendian = 0
    msg.step = int(shape[1]) * channels * dtype.itemsize
    # The array rosidl would make of bytes anyway; handed over as one, its setter skips the check
    # of every element (in __debug__, always on here): 0.2 ms of a 320x240 rgb8 frame.
    msg.data = array.array("B", np.ascontiguousarray(pixels).tobytes())
    return msg


def image_pixels(msg: Image) -> np.ndarray:
    """An Image of an encoding the camera writes -> its pixels (a copy); MessageError for any other."""
    encoding = msg.encoding
    if encoding not in IMAGE_ENCODINGS:
        raise MessageError(f"image encoding {encoding!r} is not supported (allowed: {list(IMAGE_ENCODINGS)})")
    dtype, channels = IMAGE_ENCODINGS[encoding]
    row = msg.width * channels * dtype.itemsize
    if msg.is_bigendian and dtype.itemsize > 1:
        raise MessageError(f"{encoding} image: big-endian data is not supported")
    if msg.step != row or len(msg.data) != msg.step * msg.height:
        raise MessageError(
            f"{encoding} image {msg.width}x{msg.height}: step {msg.step} and {len(msg.data)} bytes of data, "
            f"expected step {row} and {row * msg.height} bytes"
        )
    flat = np.frombuffer(msg.data, dtype=dtype)
    shape = (msg.height, msg.width, channels) if channels > 1 else (msg.height, msg.width)
    return flat.reshape(shape).copy()


def camera_info_msg(
    *,
    stamp_ns: int,
    width: int,
    height: int,
    k: Sequence[float],
    p: Sequence[float],
    d: Sequence[float] = (0.0, 0.0, 0.0, 0.0, 0.0),
    r: Sequence[float] = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
    distortion_model: str = "plumb_bob",
    frame_id: str = CAMERA_FRAME,
) -> CameraInfo:
    """CameraInfo of a pinhole camera: k (9), r (9) and p (12) row-major, as the message orders them."""
    msg = CameraInfo()
    msg.header = _header(stamp_ns, frame_id)
    msg.width, msg.height = int(width), int(height)
    msg.distortion_model = distortion_model
    msg.d = [float(v) for v in d]
    msg.k = [float(v) for v in k]
    msg.r = [float(v) for v in r]
    msg.p = [float(v) for v in p]
    return msg
