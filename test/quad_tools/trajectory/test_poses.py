"""Trajectory records: quaternion and matrix conversions agree, bad series are refused with one line."""

from __future__ import annotations

import numpy as np
import pytest

from quad_tools.trajectory.errors import TrajectoryError
from quad_tools.trajectory.poses import (
    Trajectory,
    inverse,
    matrices_to_quaternions,
    quaternions_to_matrices,
    rotation_angles,
    transform,
)


def _random_quats(n: int, seed: int = 1) -> np.ndarray:
    q = np.random.default_rng(seed).normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return q * np.where(q[:, 3:] < 0, -1, 1)


def test_quaternion_matrix_round_trip_covers_every_branch() -> None:
    q = _random_quats(2000)
    # Rotations by pi about each axis: w = 0, where only the x, y or z branch of Shepperd's method is stable.
    q = np.vstack([q, [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]])
    back = matrices_to_quaternions(quaternions_to_matrices(q))
    # q and -q are one rotation; w >= 0 fixes the sign except at w = 0.
    same = np.minimum(np.abs(back - q).max(axis=1), np.abs(back + q).max(axis=1))
    assert same.max() < 1e-12


def test_matrices_are_rotations_about_the_right_axis() -> None:
    yaw = 0.3
    (r,) = quaternions_to_matrices(np.array([[0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)]]))
    assert r @ np.array([1.0, 0.0, 0.0]) == pytest.approx([np.cos(yaw), np.sin(yaw), 0.0])
    assert np.linalg.det(r) == pytest.approx(1.0)


def test_rotation_angles_are_exact_near_zero_and_at_pi() -> None:
    angles = np.array([1e-9, 1e-5, 0.3, 2.0, np.pi])
    q = np.stack([np.sin(angles / 2), np.zeros(5), np.zeros(5), np.cos(angles / 2)], axis=1)
    assert rotation_angles(quaternions_to_matrices(q)) == pytest.approx(angles, rel=1e-9, abs=1e-15)


def test_inverse_undoes_a_pose() -> None:
    pose = transform(quaternions_to_matrices(_random_quats(1))[0], np.array([1.0, -2.0, 3.0]))
    assert inverse(pose) @ pose == pytest.approx(np.eye(4))


def test_then_mounts_a_child_frame() -> None:
    traj = Trajectory.of([0], [[1.0, 0.0, 0.0]], [[0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)]])  # yaw 90 deg
    child = traj.then(transform(np.eye(3), np.array([0.5, 0.0, 0.0])))
    assert child.positions[0] == pytest.approx([1.0, 0.5, 0.0])


def test_of_normalises_rounded_quaternions() -> None:
    traj = Trajectory.of([0, 1], np.zeros((2, 3)), [[0, 0, 0, 1.0000001], [0, 0, 0, 0.9999999]])
    assert np.linalg.norm(traj.quaternions, axis=1) == pytest.approx([1.0, 1.0])


@pytest.mark.parametrize(
    ("stamps", "positions", "quats", "match"),
    [
        ([0, 0], np.zeros((2, 3)), [[0, 0, 0, 1]] * 2, "strictly increasing"),
        ([1, 0], np.zeros((2, 3)), [[0, 0, 0, 1]] * 2, "strictly increasing"),
        ([0], [[np.nan, 0, 0]], [[0, 0, 0, 1]], "NaN or infinite"),
        ([0], [[0, 0, 0]], [[0, 0, 0, 0]], "norm below 0.5"),
    ],
)
def test_bad_series_are_refused(stamps: list[int], positions: object, quats: object, match: str) -> None:
    with pytest.raises(TrajectoryError, match=match):
        Trajectory.of(stamps, positions, quats)


def test_shapes_must_agree() -> None:
    with pytest.raises(TrajectoryError, match="N stamps, N x 3 positions"):
        Trajectory(np.zeros(2, dtype=np.int64), np.zeros((3, 3)), np.zeros((2, 4)))


def test_unnormalised_quaternion_in_the_record_is_refused() -> None:
    with pytest.raises(TrajectoryError, match="norm 2, not 1"):
        Trajectory(np.zeros(1, dtype=np.int64), np.zeros((1, 3)), np.array([[0.0, 0.0, 0.0, 2.0]]))
