"""Euler angles (ZYX: yaw, then pitch, then roll) and quaternions (x, y, z, w).

The body frame is FLU and the world ENU, so R(roll, pitch, yaw) = Rz(yaw) Ry(pitch) Rx(roll)
maps body vectors to world vectors.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

# Below this |cos(pitch)| the Euler-rate kinematics are singular (docs/design.md pitfall 7); the filter
# only ever sees small tilts, so a floor is enough and keeps the numbers finite.
_COS_PITCH_FLOOR = 1e-6


def wrap_angle(angle: float) -> float:
    """Angle wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


Quat = tuple[float, float, float, float]


def euler_to_quaternion(roll: float, pitch: float, yaw: float) -> Quat:
    """Quaternion (x, y, z, w) of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll / 2.0), math.sin(roll / 2.0)
    cp, sp = math.cos(pitch / 2.0), math.sin(pitch / 2.0)
    cy, sy = math.cos(yaw / 2.0), math.sin(yaw / 2.0)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def quaternion_to_euler(q: Sequence[float] | np.ndarray) -> tuple[float, float, float]:
    """(roll, pitch, yaw) of a quaternion (x, y, z, w); it need not be normalised.

    Plain floats: the norm summed in order is what np.linalg.norm gives for four
    elements, bit for bit (tested), at a tenth of the cost.
    """
    x, y, z, w = q
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    # Clip: rounding can push the argument a hair past +-1 at pitch +-90 deg.
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def matrix_to_quaternion(r: np.ndarray) -> Quat:
    """Quaternion (x, y, z, w), w >= 0, of a rotation matrix (Shepperd's method: the largest
    diagonal term picks the formula, so no branch divides by a small number)."""
    m = np.asarray(r, dtype=float)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > max(m[0, 0], m[1, 1], m[2, 2]):
        w = 0.5 * math.sqrt(1.0 + trace)
        x, y, z = (m[2, 1] - m[1, 2]) / (4 * w), (m[0, 2] - m[2, 0]) / (4 * w), (m[1, 0] - m[0, 1]) / (4 * w)
    elif m[0, 0] >= m[1, 1] and m[0, 0] >= m[2, 2]:
        x = 0.5 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        w, y, z = (m[2, 1] - m[1, 2]) / (4 * x), (m[0, 1] + m[1, 0]) / (4 * x), (m[0, 2] + m[2, 0]) / (4 * x)
    elif m[1, 1] >= m[2, 2]:
        y = 0.5 * math.sqrt(1.0 - m[0, 0] + m[1, 1] - m[2, 2])
        w, x, z = (m[0, 2] - m[2, 0]) / (4 * y), (m[0, 1] + m[1, 0]) / (4 * y), (m[1, 2] + m[2, 1]) / (4 * y)
    else:
        z = 0.5 * math.sqrt(1.0 - m[0, 0] - m[1, 1] + m[2, 2])
        w, x, y = (m[1, 0] - m[0, 1]) / (4 * z), (m[0, 2] + m[2, 0]) / (4 * z), (m[1, 2] + m[2, 1]) / (4 * z)
    sign = -1.0 if w < 0.0 else 1.0
    return (float(sign * x), float(sign * y), float(sign * z), float(sign * w))


def euler_to_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Rotation matrix body -> world, Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def euler_rates(roll: float, pitch: float, rates: Sequence[float] | np.ndarray) -> tuple[float, float, float]:
    """(roll, pitch, yaw) rates from body rates (p, q, r): the paper's sec. III matrix."""
    p, q, r = float(rates[0]), float(rates[1]), float(rates[2])
    sr, cr = math.sin(roll), math.cos(roll)
    cp = math.cos(pitch)
    if abs(cp) < _COS_PITCH_FLOOR:
        cp = math.copysign(_COS_PITCH_FLOOR, cp)
    tp = math.sin(pitch) / cp
    return (p + tp * (sr * q + cr * r), cr * q - sr * r, (sr * q + cr * r) / cp)


def quaternions_to_euler(q: np.ndarray) -> np.ndarray:
    """(n, 4) xyzw quaternions -> (n, 3) roll, pitch, yaw (ZYX), rad; the array form of quaternion_to_euler."""
    x, y, z, w = np.asarray(q, dtype=float).reshape(-1, 4).T
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.stack([roll, pitch, yaw], axis=1)
