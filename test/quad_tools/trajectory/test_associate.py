"""Association by nearest stamp within a bound, as evo does; no overlap is one line naming both spans."""

from __future__ import annotations

import numpy as np
import pytest

from quad_tools.trajectory.associate import associate
from quad_tools.trajectory.errors import TrajectoryError
from quad_tools.trajectory.poses import Trajectory


def _traj(stamps: list[int]) -> Trajectory:
    n = len(stamps)
    return Trajectory.of(stamps, np.arange(3 * n, dtype=float).reshape(n, 3), [[0, 0, 0, 1]] * n)


def test_exact_stamps_pair_up() -> None:
    ref = _traj(list(range(0, 100, 2)))
    est = _traj([10, 20, 30])
    pairs = associate(ref, est, max_diff_ns=0)
    assert pairs.reference.stamps_ns.tolist() == [10, 20, 30]
    assert pairs.estimate.stamps_ns.tolist() == [10, 20, 30]


def test_nearest_within_the_bound_and_the_rest_dropped() -> None:
    ref = _traj([0, 10, 20, 30])
    est = _traj([4, 16, 100])
    pairs = associate(ref, est, max_diff_ns=5)
    assert pairs.reference.stamps_ns.tolist() == [0, 20]
    assert pairs.estimate.stamps_ns.tolist() == [4, 16]


def test_a_longer_estimate_is_matched_from_the_reference() -> None:
    ref = _traj([10, 20])
    est = _traj([9, 10, 11, 19, 21])
    pairs = associate(ref, est, max_diff_ns=2)
    assert pairs.estimate.stamps_ns.tolist() == [10, 19]


def test_no_overlap_names_both_spans() -> None:
    with pytest.raises(TrajectoryError, match=r"never overlaps the ground truth \(4 poses, 0.000-0.000 s\) within"):
        associate(_traj([0, 1, 2, 3]), _traj([5_000_000_000]), max_diff_ns=10)


def test_negative_bound_is_refused() -> None:
    with pytest.raises(TrajectoryError, match="must be >= 0"):
        associate(_traj([0]), _traj([0]), max_diff_ns=-1)
