"""A trajectory as one record of arrays: stamps in integer nanoseconds, positions, quaternions.

Quaternions are (x, y, z, w), the order of geometry_msgs and of TUM files. Poses map their
frame into the trajectory's world frame: p_world = R p_frame + t.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import TrajectoryError


@dataclass(frozen=True)
class Trajectory:
    """``stamps_ns`` (N,) int64 ascending; ``positions`` (N, 3) m; ``quaternions`` (N, 4) x, y, z, w, unit."""

    stamps_ns: np.ndarray
    positions: np.ndarray
    quaternions: np.ndarray

    def __post_init__(self) -> None:
        n = self.stamps_ns.shape[0] if self.stamps_ns.ndim == 1 else -1
        if n < 0 or self.positions.shape != (n, 3) or self.quaternions.shape != (n, 4):
            raise TrajectoryError(
                f"a trajectory needs N stamps, N x 3 positions and N x 4 quaternions; got "
                f"{self.stamps_ns.shape}, {self.positions.shape} and {self.quaternions.shape}"
            )
        if n > 1 and np.any(np.diff(self.stamps_ns) <= 0):
            raise TrajectoryError("the stamps of a trajectory must be strictly increasing")
        if not (np.all(np.isfinite(self.positions)) and np.all(np.isfinite(self.quaternions))):
            raise TrajectoryError("a trajectory holds a NaN or infinite position or quaternion")
        norms = np.linalg.norm(self.quaternions, axis=1)
        if n and np.any(np.abs(norms - 1.0) > 1e-6):
            raise TrajectoryError(f"a quaternion of norm {norms[np.argmax(np.abs(norms - 1.0))]:.6g}, not 1")

    @classmethod
    def of(cls, stamps_ns: object, positions: object, quaternions: object) -> Trajectory:
        """From anything array-like; quaternions are normalised (messages carry them rounded)."""
        q = np.asarray(quaternions, dtype=float).reshape(-1, 4)
        norms = np.linalg.norm(q, axis=1, keepdims=True)
        if np.any(norms < 0.5):
            raise TrajectoryError("a quaternion of norm below 0.5 is not a rotation")
        return cls(
            np.asarray(stamps_ns, dtype=np.int64).reshape(-1),
            np.asarray(positions, dtype=float).reshape(-1, 3),
            q / norms,
        )

    @classmethod
    def from_matrices(cls, stamps_ns: np.ndarray, poses: np.ndarray) -> Trajectory:
        """From (N, 4, 4) homogeneous poses."""
        stamps = np.asarray(stamps_ns, dtype=np.int64)
        return cls(stamps, poses[:, :3, 3].copy(), matrices_to_quaternions(poses[:, :3, :3]))

    def __len__(self) -> int:
        return int(self.stamps_ns.shape[0])

    @property
    def times(self) -> np.ndarray:
        """The stamps in seconds (float)."""
        return self.stamps_ns * 1e-9

    def rotations(self) -> np.ndarray:
        """(N, 3, 3) rotation matrices."""
        return quaternions_to_matrices(self.quaternions)

    def matrices(self) -> np.ndarray:
        """(N, 4, 4) homogeneous poses."""
        out = np.zeros((len(self), 4, 4))
        out[:, :3, :3] = self.rotations()
        out[:, :3, 3] = self.positions
        out[:, 3, 3] = 1.0
        return out

    def take(self, index: np.ndarray) -> Trajectory:
        """The poses at ``index`` (ascending), as a new trajectory."""
        return Trajectory(self.stamps_ns[index], self.positions[index], self.quaternions[index])

    def then(self, transform: np.ndarray) -> Trajectory:
        """Each pose followed by the fixed 4x4 ``transform`` of a child frame (pose @ transform):
        the trajectory of a frame mounted on this one, such as the camera on the body."""
        return Trajectory.from_matrices(self.stamps_ns, self.matrices() @ transform)

    def path_length(self) -> float:
        """Metres along the positions."""
        return float(np.sum(np.linalg.norm(np.diff(self.positions, axis=0), axis=1))) if len(self) > 1 else 0.0


def quaternions_to_matrices(q: np.ndarray) -> np.ndarray:
    """(N, 4) unit quaternions x, y, z, w -> (N, 3, 3) rotation matrices."""
    x, y, z, w = (q[:, i] for i in range(4))
    r = np.empty((q.shape[0], 3, 3))
    r[:, 0, 0] = 1 - 2 * (y * y + z * z)
    r[:, 0, 1] = 2 * (x * y - z * w)
    r[:, 0, 2] = 2 * (x * z + y * w)
    r[:, 1, 0] = 2 * (x * y + z * w)
    r[:, 1, 1] = 1 - 2 * (x * x + z * z)
    r[:, 1, 2] = 2 * (y * z - x * w)
    r[:, 2, 0] = 2 * (x * z - y * w)
    r[:, 2, 1] = 2 * (y * z + x * w)
    r[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return r


def matrices_to_quaternions(r: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotation matrices -> (N, 4) quaternions x, y, z, w with w >= 0.

    Shepperd's method, vectorised: per matrix the largest of w, x, y, z is found from the
    diagonal first, so no formula divides by a small number.
    """
    m = np.asarray(r, dtype=float)
    tr = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]
    # 4 * squares of w, x, y, z from the diagonal; pick the largest per matrix.
    cand = np.stack([1 + tr, 1 + 2 * m[:, 0, 0] - tr, 1 + 2 * m[:, 1, 1] - tr, 1 + 2 * m[:, 2, 2] - tr], axis=1)
    pick = np.argmax(cand, axis=1)
    s = 2.0 * np.sqrt(np.maximum(cand[np.arange(len(m)), pick], 0.0))  # 4 * the largest component
    a = m[:, 2, 1] - m[:, 1, 2]
    b = m[:, 0, 2] - m[:, 2, 0]
    c = m[:, 1, 0] - m[:, 0, 1]
    d = m[:, 0, 1] + m[:, 1, 0]
    e = m[:, 0, 2] + m[:, 2, 0]
    f = m[:, 1, 2] + m[:, 2, 1]
    q = np.empty((len(m), 4))
    rows = [
        (a, b, c, s * s / 4),  # w largest: x, y, z, w (times s)
        (s * s / 4, d, e, a),  # x largest
        (d, s * s / 4, f, b),  # y largest
        (e, f, s * s / 4, c),  # z largest
    ]
    for k, (qx, qy, qz, qw) in enumerate(rows):
        sel = pick == k
        q[sel] = np.stack([qx[sel], qy[sel], qz[sel], qw[sel]], axis=1) / s[sel, None]
    q *= np.where(q[:, 3:4] < 0.0, -1.0, 1.0)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def rotation_angles(r: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotations -> (N,) angles in rad, in [0, pi].

    atan2 of the skew part against the trace, not arccos of the trace alone: arccos loses
    half the digits near 0, where the errors of a good estimator are.
    """
    skew = np.stack([r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]], axis=1)
    return np.arctan2(0.5 * np.linalg.norm(skew, axis=1), 0.5 * (np.trace(r, axis1=1, axis2=2) - 1.0))


def inverse(poses: np.ndarray) -> np.ndarray:
    """(N, 4, 4) or (4, 4) rigid transforms, inverted."""
    out = np.zeros_like(poses)
    rt = np.swapaxes(poses[..., :3, :3], -1, -2)
    out[..., :3, :3] = rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", rt, poses[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def transform(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """A 4x4 rigid transform from a 3x3 rotation and a translation."""
    out = np.eye(4)
    out[:3, :3] = rotation
    out[:3, 3] = translation
    return out
