"""The contract's messages built without rosidl's constructors: the same objects at a fifth of the cost.

A generated rosidl constructor imports its field types, reads keyword
arguments and runs every field through its property setter, for each nested
message again: an Odometry takes about 20 us, as long as the physics step it
reports. These builders make the same objects (the same class, every slot set
as the constructor would, ``==`` and the serialized bytes equal, tested in
test_fastmsg.py) by writing the slots that rosidl_generator_py generates
(``_<field>``) directly. They take plain floats and ints, already checked by
the caller; conversions.py is their one user and keeps the keyword API.
"""

from __future__ import annotations

import array
import os
from collections.abc import Sequence

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import (
    Point,
    Pose,
    PoseStamped,
    PoseWithCovariance,
    Quaternion,
    Transform,
    TransformStamped,
    Twist,
    TwistWithCovariance,
    Vector3,
)
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Header
from tf2_msgs.msg import TFMessage
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

# What the generated constructors set: later assignments through the properties are
# checked when the user asked for it (ROS_PYTHON_CHECK_FIELDS=1), as on any message.
CHECK_FIELDS = os.getenv("ROS_PYTHON_CHECK_FIELDS", default="") == "1"

_new = object.__new__
_ZEROS_9 = np.zeros(9, dtype=np.float64)
_ZEROS_36 = np.zeros(36, dtype=np.float64)
# REP-145: -1 in the first element of orientation_covariance means "no orientation estimate".
_NO_ORIENTATION = _ZEROS_9.copy()
_NO_ORIENTATION[0] = -1.0


def stamp(sec: int, nanosec: int) -> Time:
    t = _new(Time)
    t._check_fields = CHECK_FIELDS
    t._sec = sec
    t._nanosec = nanosec
    return t


def header(sec: int, nanosec: int, frame_id: str) -> Header:
    h = _new(Header)
    h._check_fields = CHECK_FIELDS
    h._stamp = stamp(sec, nanosec)
    h._frame_id = frame_id
    return h


def vector3(x: float, y: float, z: float) -> Vector3:
    v = _new(Vector3)
    v._check_fields = CHECK_FIELDS
    v._x, v._y, v._z = x, y, z
    return v


def point(x: float, y: float, z: float) -> Point:
    p = _new(Point)
    p._check_fields = CHECK_FIELDS
    p._x, p._y, p._z = x, y, z
    return p


def quaternion(x: float, y: float, z: float, w: float) -> Quaternion:
    q = _new(Quaternion)
    q._check_fields = CHECK_FIELDS
    q._x, q._y, q._z, q._w = x, y, z, w
    return q


def pose(position: Point, orientation: Quaternion) -> Pose:
    p = _new(Pose)
    p._check_fields = CHECK_FIELDS
    p._position = position
    p._orientation = orientation
    return p


def clock(sec: int, nanosec: int) -> Clock:
    c = _new(Clock)
    c._check_fields = CHECK_FIELDS
    c._clock = stamp(sec, nanosec)
    return c


def imu(head: Header, gyro: Vector3, accel: Vector3, orientation: tuple[float, float, float, float] | None) -> Imu:
    """An Imu; ``orientation`` None marks it as carrying none (orientation_covariance[0] = -1)."""
    m = _new(Imu)
    m._check_fields = CHECK_FIELDS
    m._header = head
    if orientation is None:
        m._orientation = quaternion(0.0, 0.0, 0.0, 1.0)
        m._orientation_covariance = _NO_ORIENTATION.copy()
    else:
        m._orientation = quaternion(*orientation)
        m._orientation_covariance = _ZEROS_9.copy()
    m._angular_velocity = gyro
    m._angular_velocity_covariance = _ZEROS_9.copy()
    m._linear_acceleration = accel
    m._linear_acceleration_covariance = _ZEROS_9.copy()
    return m


def odometry(head: Header, child_frame_id: str, where: Pose, linear: Vector3, angular: Vector3) -> Odometry:
    m = _new(Odometry)
    m._check_fields = CHECK_FIELDS
    m._header = head
    m._child_frame_id = child_frame_id
    pc = _new(PoseWithCovariance)
    pc._check_fields = CHECK_FIELDS
    pc._pose = where
    pc._covariance = _ZEROS_36.copy()
    m._pose = pc
    tw = _new(Twist)
    tw._check_fields = CHECK_FIELDS
    tw._linear = linear
    tw._angular = angular
    tc = _new(TwistWithCovariance)
    tc._check_fields = CHECK_FIELDS
    tc._twist = tw
    tc._covariance = _ZEROS_36.copy()
    m._twist = tc
    return m


def joint_state(head: Header, names: list[str], velocity: Sequence[float]) -> JointState:
    """Names and velocities only; position and effort empty, as the contract's JointStates are."""
    m = _new(JointState)
    m._check_fields = CHECK_FIELDS
    m._header = head
    m._name = names
    m._position = array.array("d")
    m._velocity = array.array("d", velocity)
    m._effort = array.array("d")
    return m


def pose_stamped(head: Header, where: Pose) -> PoseStamped:
    m = _new(PoseStamped)
    m._check_fields = CHECK_FIELDS
    m._header = head
    m._pose = where
    return m


def twist(linear: Vector3, angular: Vector3) -> Twist:
    t = _new(Twist)
    t._check_fields = CHECK_FIELDS
    t._linear = linear
    t._angular = angular
    return t


def transform(translation: Vector3, rotation: Quaternion) -> Transform:
    t = _new(Transform)
    t._check_fields = CHECK_FIELDS
    t._translation = translation
    t._rotation = rotation
    return t


def multi_dof_trajectory(
    head: Header, joint_names: list[str], where: Transform, velocity: Twist, acceleration: Twist
) -> MultiDOFJointTrajectory:
    """One point of one joint, due now (time_from_start 0): what command/trajectory carries per step."""
    d = _new(Duration)
    d._check_fields = CHECK_FIELDS
    d._sec = 0
    d._nanosec = 0
    point = _new(MultiDOFJointTrajectoryPoint)
    point._check_fields = CHECK_FIELDS
    point._transforms = [where]
    point._velocities = [velocity]
    point._accelerations = [acceleration]
    point._time_from_start = d
    m = _new(MultiDOFJointTrajectory)
    m._check_fields = CHECK_FIELDS
    m._header = head
    m._joint_names = joint_names
    m._points = [point]
    return m


def transform_stamped(head: Header, child_frame_id: str, where: Transform) -> TransformStamped:
    m = _new(TransformStamped)
    m._check_fields = CHECK_FIELDS
    m._header = head
    m._child_frame_id = child_frame_id
    m._transform = where
    return m


def tf_message(transforms: list[TransformStamped]) -> TFMessage:
    m = _new(TFMessage)
    m._check_fields = CHECK_FIELDS
    m._transforms = transforms
    return m
