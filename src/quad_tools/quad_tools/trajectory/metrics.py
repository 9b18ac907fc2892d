"""Absolute and relative pose error, as evo defines them (Sturm et al. 2012, eq. 2 and 3).

APE of pose i: E_i = Q_i^-1 P_i, Q the ground truth and P the (aligned) estimate; its
translation part is |p_i - q_i| in m, its rotation part the angle of R(E_i) in deg.

RPE over distance: pairs (i, j) of consecutive poses whose estimated path between them first
reaches ``delta_m`` (the path restarts from j), E_ij = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j); the same
two parts. Statistics are evo's: rmse, mean, median, std (population), min, max, sse.
"""

from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass

import numpy as np

from .errors import TrajectoryError
from .poses import Trajectory, inverse, rotation_angles


@dataclass(frozen=True)
class ErrorStats:
    rmse: float
    mean: float
    median: float
    std: float
    min: float
    max: float
    sse: float
    count: int

    @classmethod
    def of(cls, errors: np.ndarray) -> ErrorStats:
        if errors.size == 0:
            raise TrajectoryError("no errors to take statistics of")
        return cls(
            rmse=float(np.sqrt(np.mean(errors**2))),
            mean=float(np.mean(errors)),
            median=float(np.median(errors)),
            std=float(np.std(errors)),
            min=float(np.min(errors)),
            max=float(np.max(errors)),
            sse=float(np.sum(errors**2)),
            count=int(errors.size),
        )

    def to_dict(self) -> dict[str, float | int]:
        return asdict(self)


@dataclass(frozen=True)
class PoseError:
    """Per pose (APE) or per pair (RPE): the translation error in m and the rotation error in deg."""

    translation_m: np.ndarray
    rotation_deg: np.ndarray

    @property
    def translation(self) -> ErrorStats:
        return ErrorStats.of(self.translation_m)

    @property
    def rotation(self) -> ErrorStats:
        return ErrorStats.of(self.rotation_deg)


def _check_pairs(reference: Trajectory, estimate: Trajectory) -> None:
    if len(reference) != len(estimate):
        raise TrajectoryError(f"score associated trajectories: {len(reference)} and {len(estimate)} poses")
    if len(reference) == 0:
        raise TrajectoryError("no associated poses to score")


def ape(reference: Trajectory, estimate: Trajectory) -> PoseError:
    """The absolute pose error of each associated pose."""
    _check_pairs(reference, estimate)
    translation = np.linalg.norm(estimate.positions - reference.positions, axis=1)
    relative = np.swapaxes(reference.rotations(), 1, 2) @ estimate.rotations()
    return PoseError(translation, np.degrees(rotation_angles(relative)))


def distance_pairs(positions: np.ndarray, delta_m: float) -> np.ndarray:
    """(K, 2) index pairs: from each start, the first pose where the path since the start reaches ``delta_m``."""
    if not delta_m > 0.0:
        raise TrajectoryError(f"the RPE distance must be > 0 m, got {delta_m}")
    ids = [0]
    travelled = 0.0
    steps = np.linalg.norm(np.diff(positions, axis=0), axis=1)
    for i, step in enumerate(steps, start=1):
        travelled += float(step)
        if travelled >= delta_m:
            ids.append(i)
            travelled = 0.0
    return np.array(list(itertools.pairwise(ids)), dtype=int).reshape(-1, 2)


def rpe(reference: Trajectory, estimate: Trajectory, *, delta_m: float) -> PoseError:
    """The relative pose error over ``delta_m`` of estimated path; TrajectoryError if the path is shorter."""
    _check_pairs(reference, estimate)
    pairs = distance_pairs(estimate.positions, delta_m)
    if len(pairs) == 0:
        raise TrajectoryError(
            f"the estimate's path is {estimate.path_length():.3f} m, shorter than the RPE distance {delta_m:g} m "
            "(set --rpe-delta)"
        )
    q, p = reference.matrices(), estimate.matrices()
    i, j = pairs[:, 0], pairs[:, 1]
    q_rel = inverse(q[i]) @ q[j]
    p_rel = inverse(p[i]) @ p[j]
    error = inverse(q_rel) @ p_rel
    return PoseError(np.linalg.norm(error[:, :3, 3], axis=1), np.degrees(rotation_angles(error[:, :3, :3])))
