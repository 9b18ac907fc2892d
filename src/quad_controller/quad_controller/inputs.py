"""What the controller sees, from what the topics carry: pid_node's reading of its inputs.

One function for the node and for the in-process replay of the graph
(quad_tools.analysis.filter_check), so that the replay does the node's arithmetic in the
node's order and gives its figures.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from quad_msgs_bridge.rotations import Quat, quaternion_to_euler

from .controller import ControllerInput, Setpoint
from .position import PositionState

Vec3 = Sequence[float]


def world_vertical_speed(orientation: Quat, body_velocity: Vec3) -> float:
    """The world z component of a body-frame velocity: the last row of R(q) of the normalised q.

    No trigonometry: the row is 2(xz - wy), 2(yz + wx), 1 - 2(x^2 + y^2). It agrees with the
    row of the Euler matrix of the same quaternion to a few ulp (test_inputs.py).
    """
    x, y, z, w = orientation
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    vx, vy, vz = body_velocity
    return 2.0 * (x * z - w * y) * vx + 2.0 * (y * z + w * x) * vy + (1.0 - 2.0 * (x * x + y * y)) * vz


def controller_input(
    *,
    attitude: Quat,
    rates: Vec3,
    altitude: float,
    orientation: Quat,
    body_velocity: Vec3,
) -> ControllerInput | None:
    """The controller's state: roll, pitch, yaw of ``attitude`` (imu/data's quaternion, or the
    odometry's for ground truth), body ``rates``, the odometry's altitude and world vertical speed
    (from its ``orientation`` and base_link ``body_velocity``). None for an all-zero quaternion,
    which a message may carry and no rotation is."""
    if not any(attitude) or not any(orientation):
        return None
    roll, pitch, yaw = quaternion_to_euler(attitude)
    p, q, r = rates
    return ControllerInput(
        roll=roll,
        pitch=pitch,
        yaw=yaw,
        p=p,
        q=q,
        r=r,
        z=altitude,
        vz=world_vertical_speed(orientation, body_velocity),
    )


def setpoint_record(altitude: float, orientation: Quat) -> Setpoint:
    """The controller's Setpoint from the setpoint topic: altitude and the attitude's Euler angles."""
    roll, pitch, yaw = quaternion_to_euler(orientation)
    return Setpoint(z=altitude, roll=roll, pitch=pitch, yaw=yaw)


def world_velocity(orientation: Quat, body_velocity: Vec3) -> tuple[float, float, float]:
    """R(q) v: a base_link velocity in the world, with q normalised (odometry's twist is in base_link)."""
    x, y, z, w = orientation
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    u, v, s = body_velocity
    return (
        (1.0 - 2.0 * (y * y + z * z)) * u + 2.0 * (x * y - w * z) * v + 2.0 * (x * z + w * y) * s,
        2.0 * (x * y + w * z) * u + (1.0 - 2.0 * (x * x + z * z)) * v + 2.0 * (y * z - w * x) * s,
        2.0 * (x * z - w * y) * u + 2.0 * (y * z + w * x) * v + (1.0 - 2.0 * (x * x + y * y)) * s,
    )


def heading(orientation: Quat) -> float:
    """The ZYX yaw (rad) of a quaternion (x, y, z, w); its norm cancels out."""
    x, y, z, w = orientation
    return math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)


def position_state(*, position: Vec3, orientation: Quat, body_velocity: Vec3) -> PositionState | None:
    """The position loop's state from odometry: world position and velocity, heading and thrust axis.

    One pass over the rotation matrix of the normalised q (world_velocity, heading and thrust_axis
    each on their own agree with it to a few ulp: test_inputs.py). None for an all-zero
    quaternion, which a message may carry and no rotation is."""
    x, y, z, w = orientation
    n = x * x + y * y + z * z + w * w
    if n == 0.0:
        return None
    s = 2.0 / n
    xx, yy, zz = s * x * x, s * y * y, s * z * z
    xy, xz, yz = s * x * y, s * x * z, s * y * z
    wx, wy, wz = s * w * x, s * w * y, s * w * z
    u, v, c = body_velocity
    px, py, pz = position
    return PositionState(
        (px, py, pz),
        (
            (1.0 - yy - zz) * u + (xy - wz) * v + (xz + wy) * c,
            (xy + wz) * u + (1.0 - xx - zz) * v + (yz - wx) * c,
            (xz - wy) * u + (yz + wx) * v + (1.0 - xx - yy) * c,
        ),
        math.atan2(xy + wz, 1.0 - yy - zz),
        (xz + wy, yz - wx, 1.0 - xx - yy),
    )


def thrust_axis(orientation: Quat) -> tuple[float, float, float]:
    """R(q) e3: the body z axis in the world, with q normalised (the thrust's direction)."""
    x, y, z, w = orientation
    n = x * x + y * y + z * z + w * w
    return 2.0 * (x * z + w * y) / n, 2.0 * (y * z - w * x) / n, 1.0 - 2.0 * (x * x + y * y) / n
