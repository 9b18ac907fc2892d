"""Rotation helpers agree with PyBullet's own conversions; records are immutable."""

import numpy as np
import pybullet as p
import pytest

from quad_sim.state import (
    Odometry,
    RigidBodyState,
    quat_exp,
    quat_from_euler,
    quat_multiply,
    rotation_matrix,
)

ANGLES = [(0.3, -0.2, 1.1), (0.0, 0.0, np.pi / 2), (np.pi / 2, 0.0, 0.0), (-1.0, 0.7, -2.5)]


@pytest.mark.parametrize("rpy", ANGLES)
def test_quat_from_euler_and_matrix_match_pybullet(rpy: tuple[float, float, float]) -> None:
    q = quat_from_euler(*rpy)
    q_pb = np.array(p.getQuaternionFromEuler(rpy))
    assert np.allclose(q, q_pb, atol=1e-12) or np.allclose(q, -q_pb, atol=1e-12)
    m_pb = np.array(p.getMatrixFromQuaternion(q_pb)).reshape(3, 3)
    assert np.allclose(rotation_matrix(q), m_pb, atol=1e-12)


def test_quat_exp_and_multiply_compose_rotations() -> None:
    q = quat_multiply(quat_exp(np.array([0.0, 0.0, 0.4])), quat_exp(np.array([0.0, 0.0, 0.6])))
    assert np.allclose(q, quat_exp(np.array([0.0, 0.0, 1.0])), atol=1e-14)
    # A body-frame +x vector of a body yawed 90 deg points along world +y.
    assert np.allclose(rotation_matrix(quat_exp(np.array([0.0, 0.0, np.pi / 2]))) @ [1, 0, 0], [0, 1, 0])


def test_state_is_frozen_and_normalised() -> None:
    s = RigidBodyState.at_rest((1.0, 2.0, 3.0), (0.0, 0.0, 0.0, 2.0))
    assert np.array_equal(s.orientation, [0, 0, 0, 1])
    assert np.array_equal(s.linear_velocity, np.zeros(3))
    with pytest.raises(ValueError):
        s.position[0] = 5.0
    with pytest.raises(ValueError, match="orientation"):
        RigidBodyState.at_rest((0, 0, 0), (0, 0, 0, 0))


def test_odometry_twist_is_in_the_body_frame() -> None:
    yaw90 = quat_from_euler(0.0, 0.0, np.pi / 2)
    s = RigidBodyState((0, 0, 1), yaw90, (1.0, 0.0, 0.0), (0.0, 0.0, 0.5))
    odom = Odometry.from_state(s)
    # Moving along world +x while facing world +y: the body sees it on its right (-y).
    assert np.allclose(odom.linear_velocity, [0.0, -1.0, 0.0], atol=1e-12)
    assert np.allclose(odom.angular_velocity, [0.0, 0.0, 0.5], atol=1e-12)
    assert np.array_equal(odom.position, s.position)
