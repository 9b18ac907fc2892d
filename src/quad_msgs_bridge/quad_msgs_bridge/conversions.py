"""ROS messages <-> numpy arrays, for the nodes of both packages.

Decoders validate against the contract and raise MessageError with one clear
line; they never return NaN. Quaternions are (x, y, z, w), stamps integer ns.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, TwistStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure, Imu, JointState, NavSatFix

from .contract import BODY_FRAME, GPS_FRAME, IMU_FRAME, WORLD_FRAME
from .errors import MessageError

NS = 1_000_000_000

# What the encoders take: any sequence of floats, numpy arrays included.
Vector = Sequence[float] | np.ndarray


def ns_to_stamp(ns: int) -> Time:
    return Time(sec=ns // NS, nanosec=ns % NS)


def stamp_to_ns(stamp: Time) -> int:
    return int(stamp.sec) * NS + int(stamp.nanosec)


def clock_msg(ns: int) -> Clock:
    return Clock(clock=ns_to_stamp(ns))


def _vec(v: object) -> tuple[float, float, float]:
    return (float(v.x), float(v.y), float(v.z))  # type: ignore[attr-defined]


def _quat(q: object) -> tuple[float, float, float, float]:
    return (float(q.x), float(q.y), float(q.z), float(q.w))  # type: ignore[attr-defined]


def _set_vec(target: object, v: Vector) -> None:
    target.x, target.y, target.z = float(v[0]), float(v[1]), float(v[2])  # type: ignore[attr-defined]


def _set_quat(target: object, q: Vector) -> None:
    target.x, target.y, target.z, target.w = (float(c) for c in q)  # type: ignore[attr-defined]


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
    msg = Imu()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = frame_id
    _set_vec(msg.angular_velocity, angular_velocity)
    _set_vec(msg.linear_acceleration, linear_acceleration)
    if orientation is None:
        # REP-145: -1 in the first element means "no orientation estimate".
        msg.orientation_covariance[0] = -1.0
    else:
        _set_quat(msg.orientation, orientation)
    return msg


def read_imu(msg: Imu) -> ImuReading:
    gyro = np.array(_vec(msg.angular_velocity))
    acc = np.array(_vec(msg.linear_acceleration))
    has_orientation = msg.orientation_covariance[0] != -1.0
    orientation = np.array(_quat(msg.orientation)) if has_orientation else None
    values = [gyro, acc] + ([orientation] if orientation is not None else [])
    if not all(np.isfinite(v).all() for v in values):
        raise MessageError("Imu message holds NaN or Inf")
    return ImuReading(stamp_to_ns(msg.header.stamp), gyro, acc, orientation)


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
) -> Odometry:
    msg = Odometry()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = WORLD_FRAME
    msg.child_frame_id = BODY_FRAME
    _set_vec(msg.pose.pose.position, position)
    _set_quat(msg.pose.pose.orientation, orientation)
    _set_vec(msg.twist.twist.linear, linear_velocity)
    _set_vec(msg.twist.twist.angular, angular_velocity)
    return msg


def read_odometry(msg: Odometry) -> OdometryReading:
    reading = OdometryReading(
        stamp_to_ns(msg.header.stamp),
        np.array(_vec(msg.pose.pose.position)),
        np.array(_quat(msg.pose.pose.orientation)),
        np.array(_vec(msg.twist.twist.linear)),
        np.array(_vec(msg.twist.twist.angular)),
    )
    arrays = (reading.position, reading.orientation, reading.linear_velocity, reading.angular_velocity)
    if not all(np.isfinite(a).all() for a in arrays):
        raise MessageError("Odometry message holds NaN or Inf")
    return reading


def speeds_msg(*, stamp_ns: int, names: Sequence[str], speeds: Vector) -> JointState:
    msg = JointState()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = BODY_FRAME
    msg.name = list(names)
    msg.velocity = [float(s) for s in speeds]
    return msg


def read_speeds(msg: JointState, names: Sequence[str]) -> tuple[int, np.ndarray]:
    """Validate a rotor speed message against the contract: rad/s, one per rotor, in order.

    ``name`` may be empty (then the order is the contract's); if given it must
    match exactly, so a client with its rotors numbered differently is told.
    """
    n = len(names)
    if len(msg.velocity) != n:
        raise MessageError(f"expected {n} rotor speeds, got {len(msg.velocity)}")
    if len(msg.name) and list(msg.name) != list(names):
        raise MessageError(f"rotor names must be {list(names)} in that order, got {list(msg.name)}")
    speeds = np.array(msg.velocity, dtype=float)
    if not np.isfinite(speeds).all():
        raise MessageError("rotor speeds hold NaN or Inf")
    if (speeds < 0.0).any():
        raise MessageError(f"rotor speeds must be >= 0 rad/s, got {speeds.round(3).tolist()}")
    return stamp_to_ns(msg.header.stamp), speeds


@dataclass(frozen=True)
class SetpointReading:
    stamp_ns: int
    altitude: float  # m
    orientation: np.ndarray  # xyzw


def setpoint_msg(*, stamp_ns: int, altitude: float, orientation: Vector, x: float = 0.0, y: float = 0.0) -> PoseStamped:
    """x, y (m, odom) are carried for controllers that hold a position; ours holds altitude and attitude."""
    msg = PoseStamped()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = WORLD_FRAME
    msg.pose.position.x = float(x)
    msg.pose.position.y = float(y)
    msg.pose.position.z = float(altitude)
    _set_quat(msg.pose.orientation, orientation)
    return msg


def read_setpoint(msg: PoseStamped) -> SetpointReading:
    q = np.array(_quat(msg.pose.orientation))
    z = float(msg.pose.position.z)
    if not (np.isfinite(q).all() and math.isfinite(z)):
        raise MessageError("setpoint holds NaN or Inf")
    norm = float(np.linalg.norm(q))
    if abs(norm - 1.0) > 1e-3:
        raise MessageError(f"setpoint orientation must be a unit quaternion, norm is {norm:.4f}")
    return SetpointReading(stamp_to_ns(msg.header.stamp), z, q / norm)


# -- the optional sensors: GPS and barometer (encoders only; readers are other people's code) ---------

# sensor_msgs/NavSatStatus: a fix from GPS alone.
_STATUS_FIX = 0
_SERVICE_GPS = 1
_COVARIANCE_DIAGONAL_KNOWN = 2


def navsatfix_msg(
    *, stamp_ns: int, latitude: float, longitude: float, altitude: float, covariance_diagonal: Vector
) -> NavSatFix:
    """latitude, longitude in deg, altitude in m above the WGS-84 ellipsoid; covariance ENU m^2."""
    msg = NavSatFix()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = GPS_FRAME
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
    _set_vec(msg.twist.linear, velocity_enu)
    return msg


def air_pressure_msg(*, stamp_ns: int, pressure: float, variance: float) -> FluidPressure:
    """Static pressure in Pa (FluidPressure's unit), variance in Pa^2."""
    msg = FluidPressure()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = BODY_FRAME
    msg.fluid_pressure = float(pressure)
    msg.variance = float(variance)
    return msg
