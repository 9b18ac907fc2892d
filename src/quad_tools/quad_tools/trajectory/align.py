"""Alignment of an estimate to the ground truth before it is scored.

An estimator's world frame is its own (visual odometry starts wherever it starts), so APE is
taken after the rigid motion, and for monocular methods the scale, that best maps the
estimate's positions onto the ground truth's in the least-squares sense:

- ``none``: the estimate is in the ground truth's frame already (the fiducial estimator's is);
- ``se3``: rotation and translation (Umeyama 1991 without scale);
- ``sim3``: rotation, translation and scale (Umeyama with scale);
- ``posyaw``: translation and a rotation about z only, the four unobservable degrees of
  freedom of a visual-inertial estimator (gravity fixes roll and pitch), as
  rpg_trajectory_evaluation defines it.

Every alignment is found on the positions alone and then applied to the whole poses.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from .errors import TrajectoryError
from .poses import Trajectory, matrices_to_quaternions


class Alignment(enum.Enum):
    NONE = "none"
    SE3 = "se3"
    SIM3 = "sim3"
    POSYAW = "posyaw"


@dataclass(frozen=True)
class AlignmentResult:
    """p_aligned = scale * rotation @ p + translation; the rotation also turns the orientations."""

    rotation: np.ndarray
    translation: np.ndarray
    scale: float

    def apply(self, traj: Trajectory) -> Trajectory:
        positions = self.scale * traj.positions @ self.rotation.T + self.translation
        rotations = self.rotation[None] @ traj.rotations()
        return Trajectory(traj.stamps_ns, positions, matrices_to_quaternions(rotations))


IDENTITY = AlignmentResult(np.eye(3), np.zeros(3), 1.0)


def umeyama(source: np.ndarray, target: np.ndarray, *, with_scale: bool) -> AlignmentResult:
    """The similarity (or rigid motion) minimising sum |target_i - (s R source_i + t)|^2; (N, 3) points."""
    n = source.shape[0]
    if n < 3:
        raise TrajectoryError(f"an SE(3) or Sim(3) alignment needs at least 3 associated poses, got {n}")
    mu_s, mu_t = source.mean(axis=0), target.mean(axis=0)
    ds, dt = source - mu_s, target - mu_t
    cov = dt.T @ ds / n
    u, d, vt = np.linalg.svd(cov)
    if np.count_nonzero(d > np.finfo(float).eps) < 2:
        raise TrajectoryError(
            "the positions lie on a line or a point (a hover), so a rotation cannot be aligned; "
            "use --align none or posyaw"
        )
    flip = np.eye(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0.0:
        flip[2, 2] = -1.0
    rotation = u @ flip @ vt
    variance = float(np.sum(ds * ds)) / n
    scale = float(np.trace(np.diag(d) @ flip)) / variance if with_scale else 1.0
    return AlignmentResult(rotation, mu_t - scale * rotation @ mu_s, scale)


def posyaw(source: np.ndarray, target: np.ndarray) -> AlignmentResult:
    """The yaw about z and translation minimising sum |target_i - (R_z t) source_i - t|^2.

    Closed form: with both sets centred, the best yaw is atan2 of the summed 2D cross and dot
    products of their horizontal parts (z does not depend on the yaw).
    """
    n = source.shape[0]
    if n < 1:
        raise TrajectoryError("a position and yaw alignment needs at least 1 associated pose")
    mu_s, mu_t = source.mean(axis=0), target.mean(axis=0)
    ds, dt = source - mu_s, target - mu_t
    cross = float(np.sum(ds[:, 0] * dt[:, 1] - ds[:, 1] * dt[:, 0]))
    dot = float(np.sum(ds[:, 0] * dt[:, 0] + ds[:, 1] * dt[:, 1]))
    yaw = np.arctan2(cross, dot) if (cross or dot) else 0.0
    c, s = np.cos(yaw), np.sin(yaw)
    rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return AlignmentResult(rotation, mu_t - rotation @ mu_s, 1.0)


def align(estimate: Trajectory, reference: Trajectory, alignment: Alignment) -> AlignmentResult:
    """The transform that maps the (associated) estimate onto the reference."""
    if len(estimate) != len(reference):
        raise TrajectoryError(f"align associated trajectories: {len(estimate)} and {len(reference)} poses")
    if alignment is Alignment.NONE:
        return IDENTITY
    if alignment is Alignment.POSYAW:
        return posyaw(estimate.positions, reference.positions)
    return umeyama(estimate.positions, reference.positions, with_scale=alignment is Alignment.SIM3)
