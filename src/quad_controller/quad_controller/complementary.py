"""The paper's complementary filter, parameterised by a time constant (docs/design.md pitfall 6).

The paper (sec. IV-B) runs ``angle = 0.98 (angle + gyro dt) + 0.02 acc_angle``. A fixed alpha
is a time constant in disguise, tau = alpha dt / (1 - alpha): 0.98 at 500 Hz is tau = 0.098 s,
at V-REP's default 50 ms step it is tau = 2.45 s. Here the file gives tau and every sample
uses ``alpha = tau / (tau + dt)`` with its actual dt, so the blend does not change with rate.

Roll and pitch propagate with the Euler-rate kinematics of the paper's sec. III (not plain
p, q: that is wrong as soon as the vehicle is tilted and yaws), then blend towards the
accelerometer angles. Yaw is integrated from the gyro alone (no magnetometer), so it drifts
with any gyro bias.

In flight the accelerometer reads about (0, 0, T/m) at any attitude: it says roll ~ 0, so a
short tau pulls the estimate towards zero during a manoeuvre. See config/controller/pid.yaml
for the chosen value and the closed-loop measurements behind it.

With ``world_acceleration`` (the vehicle's acceleration in the world, e.g. from the position
source's velocity; PX4's attitude_estimator_q does this with GPS velocity, ATT_ACC_COMP) the
accelerometer reading minus that acceleration, rotated into the body by the current estimate,
is gravity alone: the blend then pulls towards the true attitude even in a sustained turn.
The paper's filter has no such input; the position loop's missions use it
(docs/position-control.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from quad_msgs_bridge.rotations import Quat, euler_rates, euler_to_quaternion, quaternion_to_euler, wrap_angle

from .errors import ControllerError

# Below this specific force (m/s^2) the accelerometer carries no direction (free fall):
# the filter then trusts the gyro alone for that sample.
_MIN_SPECIFIC_FORCE = 1e-3


@dataclass(frozen=True, slots=True)
class Attitude:
    """Euler angles (rad), ZYX convention: R = Rz(yaw) Ry(pitch) Rx(roll), body FLU in world ENU."""

    roll: float
    pitch: float
    yaw: float

    def quaternion(self) -> Quat:
        """(x, y, z, w), as in geometry_msgs/Quaternion."""
        return euler_to_quaternion(self.roll, self.pitch, self.yaw)

    @classmethod
    def from_quaternion(cls, q: Sequence[float] | np.ndarray) -> Attitude:
        q = np.asarray(q, dtype=float)
        if q.shape != (4,) or not np.all(np.isfinite(q)) or not np.linalg.norm(q) > 0.0:
            raise ControllerError(f"quaternion must be 4 finite numbers (x, y, z, w), not all zero; got {q!r}")
        return cls(*quaternion_to_euler(q))


def accel_angles(accel: Sequence[float] | np.ndarray) -> tuple[float, float]:
    """(roll, pitch) that the specific force (body frame) implies if it were gravity alone."""
    fx, fy, fz = float(accel[0]), float(accel[1]), float(accel[2])
    return math.atan2(fy, fz), math.atan2(-fx, math.hypot(fy, fz))


def _vector3(name: str, value: Sequence[float] | np.ndarray) -> tuple[float, float, float]:
    """Three finite floats; plain floats because numpy's per-call cost dwarfs 3-vector arithmetic."""
    if type(value) is tuple and len(value) == 3:
        x, y, z = value  # the nodes' decoders give tuples of floats: checked for finiteness only
        if type(x) is float and type(y) is float and type(z) is float and math.isfinite(x + y + z):
            return value
    try:
        if len(value) != 3:
            raise ControllerError(f"{name} must have shape (3,), got {np.shape(value)}")
        x, y, z = float(value[0]), float(value[1]), float(value[2])
    except (TypeError, ValueError):
        raise ControllerError(f"{name} must have shape (3,), got {np.shape(value)}") from None
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        raise ControllerError(f"{name} must be finite, got {[x, y, z]}")
    return x, y, z


class ComplementaryFilter:
    """Roll/pitch from gyro + accelerometer, yaw from the gyro; see the module docstring."""

    def __init__(self, *, time_constant: float) -> None:
        if not (isinstance(time_constant, (int, float)) and math.isfinite(time_constant) and time_constant > 0.0):
            raise ControllerError(f"time_constant must be a finite number > 0 s, got {time_constant!r}")
        self._tau = float(time_constant)
        self._attitude: Attitude | None = None

    @property
    def time_constant(self) -> float:
        return self._tau

    @property
    def initialised(self) -> bool:
        return self._attitude is not None

    @property
    def attitude(self) -> Attitude:
        if self._attitude is None:
            raise ControllerError("the filter has no estimate before its first update()")
        return self._attitude

    def alpha(self, dt: float) -> float:
        """Weight of the gyro propagation for a sample interval dt."""
        return self._tau / (self._tau + dt)

    def reset(self) -> None:
        self._attitude = None

    def update(
        self,
        gyro: Sequence[float] | np.ndarray,
        accel: Sequence[float] | np.ndarray,
        dt: float,
        *,
        world_acceleration: Sequence[float] | None = None,
    ) -> Attitude:
        """One sample: gyro (p, q, r) rad/s and specific force m/s^2 in the body frame, dt s.

        ``world_acceleration`` (m/s^2, ENU): the vehicle's own acceleration, taken out of the
        specific force before it is read as gravity (see the module docstring).
        """
        g = _vector3("gyro", gyro)
        fx, fy, fz = f = _vector3("accel", accel)
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt >= 0.0):
            raise ControllerError(f"dt must be a finite number >= 0 s, got {dt!r}")
        usable = math.sqrt(fx * fx + fy * fy + fz * fz) > _MIN_SPECIFIC_FORCE

        if self._attitude is None:
            # First sample: the accelerometer is the only absolute reference; yaw starts at 0.
            roll, pitch = accel_angles(f) if usable else (0.0, 0.0)
            self._attitude = Attitude(roll, pitch, 0.0)
            return self._attitude

        a = self._attitude
        rate = euler_rates(a.roll, a.pitch, g)
        roll = a.roll + rate[0] * dt
        pitch = a.pitch + rate[1] * dt
        yaw = wrap_angle(a.yaw + rate[2] * dt)
        if world_acceleration is not None:
            # Into the body with the attitude at this sample's time (the gyro's step done), as the
            # accelerometer measured it: the previous sample's would lag by omega dt in a turn.
            att = Attitude(roll, pitch, yaw)
            fx, fy, fz = f = _gravity_part(f, _vector3("world_acceleration", world_acceleration), att)
            usable = math.sqrt(fx * fx + fy * fy + fz * fz) > _MIN_SPECIFIC_FORCE
        if usable:
            acc_roll, acc_pitch = accel_angles(f)
            k = 1.0 - self.alpha(dt)
            # alpha (angle + gyro dt) + (1 - alpha) acc, written as a step along the wrapped
            # difference so that roll near +-180 deg does not blend across the cut.
            roll = roll + k * wrap_angle(acc_roll - roll)
            pitch = pitch + k * (acc_pitch - pitch)
        self._attitude = Attitude(wrap_angle(roll), pitch, yaw)
        return self._attitude


def _gravity_part(
    f: tuple[float, float, float], a: tuple[float, float, float], att: Attitude
) -> tuple[float, float, float]:
    """f - R^T a: the specific force without the vehicle's own acceleration, R from the estimate ``att``."""
    cr, sr = math.cos(att.roll), math.sin(att.roll)
    cp, sp = math.cos(att.pitch), math.sin(att.pitch)
    cy, sy = math.cos(att.yaw), math.sin(att.yaw)
    ax, ay, az = a
    # The columns of R = Rz(yaw) Ry(pitch) Rx(roll) dotted with a: R^T a.
    bx = cy * cp * ax + sy * cp * ay - sp * az
    by = (cy * sp * sr - sy * cr) * ax + (sy * sp * sr + cy * cr) * ay + cp * sr * az
    bz = (cy * sp * cr + sy * sr) * ax + (sy * sp * cr - cy * sr) * ay + cp * cr * az
    return f[0] - bx, f[1] - by, f[2] - bz
