"""pid_node's reading of its inputs (shared with the in-process replay): attitude, rates, altitude,
vertical speed in the world, and the setpoint's Euler angles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quad_controller.controller import ControllerInput, Setpoint
from quad_controller.inputs import (
    controller_input,
    heading,
    position_state,
    setpoint_record,
    thrust_axis,
    world_velocity,
    world_vertical_speed,
)
from quad_controller.position import PositionState
from quad_msgs_bridge.rotations import euler_to_matrix, euler_to_quaternion, quaternion_to_euler

LEVEL = (0.0, 0.0, 0.0, 1.0)


def test_level_the_vertical_speed_is_the_body_z_and_tilted_it_mixes_in_x() -> None:
    assert world_vertical_speed(LEVEL, (1.0, 2.0, 3.0)) == 3.0
    pitched = euler_to_quaternion(0.0, math.radians(90.0), 0.0)  # nose down: body +x points to world -z
    assert world_vertical_speed(pitched, (1.0, 0.0, 0.0)) == pytest.approx(-1.0)
    rolled = euler_to_quaternion(math.radians(90.0), 0.0, 0.0)  # right side down: body +y points to world +z
    assert world_vertical_speed(rolled, (0.0, 1.0, 0.0)) == pytest.approx(1.0)
    # The quaternion need not be normalised, as in a message.
    assert world_vertical_speed((0.0, 0.0, 0.0, 2.0), (1.0, 2.0, 3.0)) == 3.0


def test_the_state_comes_from_the_attitude_and_the_odometry() -> None:
    attitude = euler_to_quaternion(0.1, -0.2, 0.3)
    state = controller_input(
        attitude=attitude, rates=(0.01, 0.02, 0.03), altitude=1.5, orientation=LEVEL, body_velocity=(0.0, 0.0, 0.4)
    )
    assert isinstance(state, ControllerInput)
    assert (state.roll, state.pitch, state.yaw) == pytest.approx((0.1, -0.2, 0.3))
    assert (state.p, state.q, state.r, state.z, state.vz) == (0.01, 0.02, 0.03, 1.5, 0.4)


@pytest.mark.parametrize("which", ["attitude", "orientation"])
def test_an_all_zero_quaternion_gives_no_state(which: str) -> None:
    kwargs = {"attitude": LEVEL, "orientation": LEVEL, which: (0.0, 0.0, 0.0, 0.0)}
    assert controller_input(rates=(0, 0, 0), altitude=1.0, body_velocity=(0, 0, 0), **kwargs) is None  # type: ignore[arg-type]


def test_the_setpoint_record_is_the_quaternion_s_euler_angles() -> None:
    record = setpoint_record(1.5, euler_to_quaternion(math.radians(10.0), 0.0, 0.0))
    assert isinstance(record, Setpoint)
    assert (record.z, record.roll, record.pitch, record.yaw) == pytest.approx((1.5, math.radians(10.0), 0.0, 0.0))


# -- the position loop's inputs -----------------------------------------------------------------

# (roll, pitch, yaw) in deg: level, each axis alone, mixed, and near the ends of the ranges.
ATTITUDES = [
    (0.0, 0.0, 0.0),
    (30.0, 0.0, 0.0),
    (0.0, -25.0, 0.0),
    (0.0, 0.0, 120.0),
    (10.0, -20.0, 170.0),
    (-35.0, 15.0, -100.0),
    (5.0, 85.0, 45.0),
    (170.0, -10.0, -179.0),
]
SCALES = [1.0, 2.5, 0.01, -1.0]  # a message's quaternion need not be normalised, and -q is the same rotation


@pytest.mark.parametrize("angles", ATTITUDES)
def test_world_velocity_is_r_of_q_times_the_body_velocity(angles: tuple[float, float, float]) -> None:
    roll, pitch, yaw = (math.radians(a) for a in angles)
    R = euler_to_matrix(roll, pitch, yaw)
    q = euler_to_quaternion(roll, pitch, yaw)
    for v in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (0.3, -1.2, 2.0)):
        for k in SCALES:
            scaled = (k * q[0], k * q[1], k * q[2], k * q[3])
            np.testing.assert_allclose(world_velocity(scaled, v), R @ np.array(v), atol=1e-12)


def test_world_velocity_signs_by_hand() -> None:
    yawed = euler_to_quaternion(0.0, 0.0, math.pi / 2)  # nose to world +y: forward is north
    assert world_velocity(yawed, (1.0, 0.0, 0.0)) == pytest.approx((0.0, 1.0, 0.0), abs=1e-15)
    assert world_velocity(yawed, (0.0, 1.0, 0.0)) == pytest.approx((-1.0, 0.0, 0.0), abs=1e-15)  # left is west
    assert world_velocity(LEVEL, (1.0, 2.0, 3.0)) == (1.0, 2.0, 3.0)


@pytest.mark.parametrize("angles", ATTITUDES)
def test_heading_is_the_zyx_yaw(angles: tuple[float, float, float]) -> None:
    roll, pitch, yaw = (math.radians(a) for a in angles)
    q = euler_to_quaternion(roll, pitch, yaw)
    R = euler_to_matrix(roll, pitch, yaw)
    expected = quaternion_to_euler(q)[2]
    assert expected == pytest.approx(math.atan2(R[1, 0], R[0, 0]), abs=1e-9)
    for k in SCALES:
        assert heading((k * q[0], k * q[1], k * q[2], k * q[3])) == pytest.approx(expected, abs=1e-9)
    if abs(angles[0]) < 90.0 and abs(angles[1]) < 90.0:  # the Euler angles given are the canonical ones
        assert math.remainder(heading(q) - yaw, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("angles", ATTITUDES)
def test_thrust_axis_is_the_third_column_of_r(angles: tuple[float, float, float]) -> None:
    roll, pitch, yaw = (math.radians(a) for a in angles)
    q = euler_to_quaternion(roll, pitch, yaw)
    column = euler_to_matrix(roll, pitch, yaw)[:, 2]
    for k in SCALES:
        axis = thrust_axis((k * q[0], k * q[1], k * q[2], k * q[3]))
        np.testing.assert_allclose(axis, column, atol=1e-12)
        assert math.hypot(*axis) == pytest.approx(1.0, abs=1e-12)


def test_thrust_axis_signs_by_hand() -> None:
    assert thrust_axis(LEVEL) == (0.0, 0.0, 1.0)
    nose_down = euler_to_quaternion(0.0, math.radians(10.0), 0.0)  # positive pitch tips body z towards +x
    assert thrust_axis(nose_down) == pytest.approx((math.sin(math.radians(10.0)), 0.0, math.cos(math.radians(10.0))))
    right_down = euler_to_quaternion(math.radians(10.0), 0.0, 0.0)  # positive roll tips body z towards -y
    assert thrust_axis(right_down) == pytest.approx((0.0, -math.sin(math.radians(10.0)), math.cos(math.radians(10.0))))


def test_the_position_state_comes_from_the_odometry() -> None:
    roll, pitch, yaw = 0.1, -0.2, 2.0
    q = euler_to_quaternion(roll, pitch, yaw)
    R = euler_to_matrix(roll, pitch, yaw)
    state = position_state(position=(1.0, -2.0, 1.5), orientation=q, body_velocity=(0.5, 0.1, -0.2))
    assert isinstance(state, PositionState)
    assert state.position == (1.0, -2.0, 1.5)
    np.testing.assert_allclose(state.velocity, R @ np.array([0.5, 0.1, -0.2]), atol=1e-12)
    assert state.yaw == pytest.approx(yaw)
    np.testing.assert_allclose(state.thrust_axis, R[:, 2], atol=1e-12)
    assert position_state(position=(0.0, 0.0, 0.0), orientation=(0.0, 0.0, 0.0, 0.0), body_velocity=(0, 0, 0)) is None
