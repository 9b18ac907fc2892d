"""Immutable state and sensor records, and the few rotation helpers every module needs.

Conventions: world ENU (z up), body FLU. Quaternions are numpy arrays (x, y, z, w), the
PyBullet order, and rotate body vectors into the world: v_world = R(q) @ v_body.
Units are SI: m, m/s, rad/s, m/s^2, and integer nanoseconds for stamps.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

IDENTITY_QUATERNION = (0.0, 0.0, 0.0, 1.0)

_R = TypeVar("_R")


def _frozen(value: Sequence[float] | np.ndarray, shape: tuple[int, ...], name: str) -> np.ndarray:
    """A read-only float copy, so a frozen record cannot be mutated through its arrays."""
    arr = np.array(value, dtype=float)
    if arr.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {arr.shape}")
    arr.flags.writeable = False
    return arr


def rotation_entries(x: float, y: float, z: float, w: float) -> list[float]:
    """The nine entries of rotation_matrix, row by row, for building many matrices with one np.array call."""
    return [
        1 - 2 * (y * y + z * z),
        2 * (x * y - z * w),
        2 * (x * z + y * w),
        2 * (x * y + z * w),
        1 - 2 * (x * x + z * z),
        2 * (y * z - x * w),
        2 * (x * z - y * w),
        2 * (y * z + x * w),
        1 - 2 * (x * x + y * y),
    ]


def rotation_matrix(q: np.ndarray | Sequence[float]) -> np.ndarray:
    """3x3 matrix of the unit quaternion q = (x, y, z, w): body -> world."""
    x, y, z, w = q
    return np.array(rotation_entries(x, y, z, w)).reshape(3, 3)


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a * b in (x, y, z, w) order (apply b first, then a)."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    )


def quat_exp(rotvec: np.ndarray) -> np.ndarray:
    """Quaternion of the rotation vector rotvec (axis * angle, rad): the exponential map."""
    angle = float(np.linalg.norm(rotvec))
    if angle < 1e-12:
        # Second-order series; avoids 0/0 and stays unit to machine precision.
        half = 0.5 * np.asarray(rotvec, dtype=float)
        q = np.array([half[0], half[1], half[2], 1.0])
        return q / np.linalg.norm(q)
    axis = np.asarray(rotvec, dtype=float) / angle
    s = np.sin(0.5 * angle)
    return np.array([axis[0] * s, axis[1] * s, axis[2] * s, np.cos(0.5 * angle)])


def quat_from_euler(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Quaternion of R = Rz(yaw) Ry(pitch) Rx(roll), angles in rad, as PyBullet's getQuaternionFromEuler."""
    qx = quat_exp(np.array([roll, 0.0, 0.0]))
    qy = quat_exp(np.array([0.0, pitch, 0.0]))
    qz = quat_exp(np.array([0.0, 0.0, yaw]))
    return quat_multiply(qz, quat_multiply(qy, qx))


@dataclass(frozen=True, eq=False)
class RigidBodyState:
    """Ground-truth state of the body's centre of mass.

    position: m, world; orientation: (x, y, z, w) body -> world; linear_velocity: m/s, world;
    angular_velocity: rad/s, WORLD frame (as PyBullet's getBaseVelocity returns it).
    """

    position: np.ndarray
    orientation: np.ndarray
    linear_velocity: np.ndarray
    angular_velocity: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _frozen(self.position, (3,), "position"))
        q = np.array(self.orientation, dtype=float)
        norm = float(np.linalg.norm(q)) if q.shape == (4,) else 0.0
        if not np.isfinite(norm) or norm < 1e-9:
            raise bad_quaternion(self.orientation)
        object.__setattr__(self, "orientation", _frozen(q / norm, (4,), "orientation"))
        object.__setattr__(self, "linear_velocity", _frozen(self.linear_velocity, (3,), "linear_velocity"))
        object.__setattr__(self, "angular_velocity", _frozen(self.angular_velocity, (3,), "angular_velocity"))

    @classmethod
    def at_rest(
        cls, position: Sequence[float] | np.ndarray, orientation: Sequence[float] | np.ndarray = IDENTITY_QUATERNION
    ) -> RigidBodyState:
        """A body at `position` (m, world) with zero velocities."""
        return cls(np.asarray(position, dtype=float), np.asarray(orientation, dtype=float), np.zeros(3), np.zeros(3))

    @property
    def rotation(self) -> np.ndarray:
        """3x3 body -> world rotation matrix."""
        return rotation_matrix(self.orientation)

    @property
    def body_angular_velocity(self) -> np.ndarray:
        """rad/s in the body frame: R^T omega_world."""
        return self.rotation.T @ self.angular_velocity

    @property
    def body_linear_velocity(self) -> np.ndarray:
        """m/s in the body frame: R^T v_world."""
        return self.rotation.T @ self.linear_velocity


@dataclass(frozen=True, eq=False)
class ImuSample:
    """linear_acceleration: specific force f = R^T (a - g), m/s^2, body (reads +g on z at rest);
    angular_velocity: rad/s, body frame."""

    linear_acceleration: np.ndarray
    angular_velocity: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "linear_acceleration", _frozen(self.linear_acceleration, (3,), "linear_acceleration"))
        object.__setattr__(self, "angular_velocity", _frozen(self.angular_velocity, (3,), "angular_velocity"))


@dataclass(frozen=True, eq=False)
class Odometry:
    """nav_msgs/Odometry convention: pose in the world (`odom`), twist in the body (`base_link`).

    position: m, world; orientation: (x, y, z, w); linear_velocity: m/s, BODY; angular_velocity: rad/s, BODY.
    """

    position: np.ndarray
    orientation: np.ndarray
    linear_velocity: np.ndarray
    angular_velocity: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _frozen(self.position, (3,), "position"))
        object.__setattr__(self, "orientation", _frozen(self.orientation, (4,), "orientation"))
        object.__setattr__(self, "linear_velocity", _frozen(self.linear_velocity, (3,), "linear_velocity"))
        object.__setattr__(self, "angular_velocity", _frozen(self.angular_velocity, (3,), "angular_velocity"))

    @classmethod
    def from_state(cls, state: RigidBodyState) -> Odometry:
        """Odometry of a ground-truth state: velocities rotated into the body frame."""
        rt = state.rotation.T
        return cls(state.position, state.orientation, rt @ state.linear_velocity, rt @ state.angular_velocity)


@dataclass(frozen=True, eq=False)
class SensorFrame:
    """Everything the simulator publishes at one sensor tick, all describing sim time stamp_ns.

    motor_speeds: (n,) rad/s measured after the motor dynamics.
    """

    stamp_ns: int
    imu: ImuSample
    odometry: Odometry
    motor_speeds: np.ndarray

    def __post_init__(self) -> None:
        speeds = np.array(self.motor_speeds, dtype=float)
        object.__setattr__(self, "motor_speeds", _frozen(speeds, speeds.shape, "motor_speeds"))


# -- unchecked constructors -------------------------------------------------------------
#
# The simulators build several records per sensor step from values that are finite, of the
# right shape and fresh (straight from the engine or just computed). The public constructors'
# copies and checks cost more than the physics there. These take read-only float arrays
# instead, typically views of one read-only buffer (readonly_split): a view of a read-only
# array cannot be made writable, so records may share them, as a state and its odometry share
# the pose. The records are the same otherwise: same types, shapes and numbers.


def readonly_split(values: Sequence[float], sizes: tuple[int, ...]) -> list[np.ndarray]:
    """Consecutive read-only views of one new float array of `values`, one view per size."""
    buffer = np.array(values, dtype=float)
    buffer.setflags(write=False)
    return [buffer[part] for part in _parts(sizes)]


@functools.cache
def _parts(sizes: tuple[int, ...]) -> tuple[slice, ...]:
    ends = tuple(itertools.accumulate(sizes))
    return tuple(slice(end - size, end) for size, end in zip(sizes, ends, strict=True))


def _record(cls: type[_R], **fields: object) -> _R:
    # What the dataclass __init__ ends with, minus its __post_init__; the records have no slots.
    record = object.__new__(cls)
    record.__dict__.update(fields)
    return record


def bad_quaternion(orientation: object) -> ValueError:
    """The error RigidBodyState raises for a zero or non-finite quaternion."""
    return ValueError(f"orientation: expected a non-zero quaternion (x, y, z, w), got {orientation!r}")


def unchecked_state(
    position: np.ndarray, orientation: np.ndarray, linear_velocity: np.ndarray, angular_velocity: np.ndarray
) -> RigidBodyState:
    """A RigidBodyState of read-only arrays; the orientation already divided by its norm."""
    return _record(
        RigidBodyState,
        position=position,
        orientation=orientation,
        linear_velocity=linear_velocity,
        angular_velocity=angular_velocity,
    )


def unchecked_imu_sample(linear_acceleration: np.ndarray, angular_velocity: np.ndarray) -> ImuSample:
    """An ImuSample of read-only arrays."""
    return _record(ImuSample, linear_acceleration=linear_acceleration, angular_velocity=angular_velocity)


def imu_sample_of(linear_acceleration: Sequence[float], angular_velocity: Sequence[float]) -> ImuSample:
    """An ImuSample of two 3-vectors given as floats."""
    accel, gyro = readonly_split([*linear_acceleration, *angular_velocity], (3, 3))
    return _record(ImuSample, linear_acceleration=accel, angular_velocity=gyro)


def unchecked_odometry(
    position: np.ndarray, orientation: np.ndarray, linear_velocity: np.ndarray, angular_velocity: np.ndarray
) -> Odometry:
    """An Odometry of read-only arrays (twist in the body frame, as Odometry.from_state)."""
    return _record(
        Odometry,
        position=position,
        orientation=orientation,
        linear_velocity=linear_velocity,
        angular_velocity=angular_velocity,
    )


def unchecked_frame(stamp_ns: int, imu: ImuSample, odometry: Odometry, motor_speeds: np.ndarray) -> SensorFrame:
    """A SensorFrame of a read-only motor speed array."""
    return _record(SensorFrame, stamp_ns=stamp_ns, imu=imu, odometry=odometry, motor_speeds=motor_speeds)
