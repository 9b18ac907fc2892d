"""Alignments recover a known motion exactly, are least-squares optimal, and refuse what they cannot align."""

from __future__ import annotations

import numpy as np
import pytest

from quad_tools.trajectory.align import Alignment, align, posyaw, umeyama
from quad_tools.trajectory.errors import TrajectoryError
from quad_tools.trajectory.poses import Trajectory, quaternions_to_matrices

RNG = np.random.default_rng(11)
POINTS = RNG.normal(size=(40, 3)) * [2.0, 2.0, 0.5]


def _rot_z(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _tilted() -> np.ndarray:
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    angle = 0.7
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def test_se3_recovers_a_rotation_and_translation() -> None:
    r, t = _tilted(), np.array([1.0, -2.0, 0.5])
    target = POINTS @ r.T + t
    found = umeyama(POINTS, target, with_scale=False)
    assert found.rotation == pytest.approx(r, abs=1e-12)
    assert found.translation == pytest.approx(t, abs=1e-12)
    assert found.scale == 1.0


def test_sim3_recovers_the_scale() -> None:
    target = 0.8 * POINTS @ _tilted().T + 3.0
    found = umeyama(POINTS, target, with_scale=True)
    assert found.scale == pytest.approx(0.8, rel=1e-12)
    assert 0.8 * POINTS @ found.rotation.T + found.translation == pytest.approx(target, abs=1e-12)


def test_posyaw_recovers_a_yaw_and_keeps_roll_and_pitch() -> None:
    target = POINTS @ _rot_z(2.5).T + [0.4, 0.1, -0.3]
    found = posyaw(POINTS, target)
    assert found.rotation == pytest.approx(_rot_z(2.5), abs=1e-12)
    assert found.translation == pytest.approx([0.4, 0.1, -0.3], abs=1e-12)


def test_posyaw_is_the_least_squares_yaw() -> None:
    # A tilt posyaw cannot undo, and noise: the closed form must beat every yaw of a fine search.
    target = POINTS @ (_rot_z(-1.0) @ _tilted()).T + RNG.normal(0, 0.05, POINTS.shape)
    found = posyaw(POINTS, target)

    def cost(yaw: float) -> float:
        moved = POINTS @ _rot_z(yaw).T
        return float(np.sum((target - moved - (target.mean(0) - moved.mean(0))) ** 2))

    best = cost(float(np.arctan2(found.rotation[1, 0], found.rotation[0, 0])))
    assert best <= min(cost(y) for y in np.linspace(-np.pi, np.pi, 20001)) + 1e-12


def test_apply_turns_orientations_too() -> None:
    traj = Trajectory.of([0, 1, 2], POINTS[:3], [[0, 0, 0, 1]] * 3)
    moved = posyaw(POINTS, POINTS @ _rot_z(0.5).T).apply(traj)
    assert quaternions_to_matrices(moved.quaternions)[0] == pytest.approx(_rot_z(0.5), abs=1e-12)


def test_none_is_the_identity() -> None:
    traj = Trajectory.of(range(40), POINTS, [[0, 0, 0, 1]] * 40)
    assert align(traj, traj, Alignment.NONE).apply(traj).positions == pytest.approx(POINTS)


def test_a_hover_cannot_be_rotated_into_place() -> None:
    still = np.tile([1.0, 2.0, 3.0], (10, 1))
    with pytest.raises(TrajectoryError, match="lie on a line or a point"):
        umeyama(still, still, with_scale=False)


def test_too_few_poses() -> None:
    with pytest.raises(TrajectoryError, match="at least 3 associated poses, got 2"):
        umeyama(POINTS[:2], POINTS[:2], with_scale=True)


def test_unassociated_lengths_are_refused() -> None:
    a = Trajectory.of(range(3), POINTS[:3], [[0, 0, 0, 1]] * 3)
    b = Trajectory.of(range(4), POINTS[:4], [[0, 0, 0, 1]] * 4)
    with pytest.raises(TrajectoryError, match="3 and 4 poses"):
        align(a, b, Alignment.SE3)
