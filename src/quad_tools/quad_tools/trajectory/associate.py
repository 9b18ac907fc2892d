"""Association by stamp: pairs of poses of two trajectories at (nearly) the same time.

evo's nearest-time rule: every pose of the shorter trajectory is matched to the nearest stamp
of the longer one, and kept if they are at most ``max_diff_ns`` apart. In lockstep an
estimate is stamped with the step it describes, so against the 500 Hz ground truth the
difference is zero.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import TrajectoryError
from .poses import Trajectory

DEFAULT_MAX_DIFF_NS = 10_000_000  # evo's default, 0.01 s


@dataclass(frozen=True)
class Associated:
    """The matched poses of both, in the same order; ``reference[i]`` and ``estimate[i]`` belong together."""

    reference: Trajectory
    estimate: Trajectory


def associate(reference: Trajectory, estimate: Trajectory, *, max_diff_ns: int = DEFAULT_MAX_DIFF_NS) -> Associated:
    """The pairs; TrajectoryError if none is within ``max_diff_ns``, naming both time spans."""
    if max_diff_ns < 0:
        raise TrajectoryError(f"the association's max time difference must be >= 0, got {max_diff_ns} ns")
    estimate_shorter = len(estimate) <= len(reference)
    short, long_ = (estimate, reference) if estimate_shorter else (reference, estimate)
    if len(short) == 0 or len(long_) == 0:
        raise TrajectoryError("cannot associate an empty trajectory")
    stamps = long_.stamps_ns
    right = np.clip(np.searchsorted(stamps, short.stamps_ns), 1, len(stamps) - 1) if len(stamps) > 1 else None
    if right is None:
        nearest = np.zeros(len(short), dtype=int)
    else:
        left = right - 1
        # The nearer neighbour; a tie goes to the earlier stamp.
        nearest = np.where(
            np.abs(short.stamps_ns - stamps[left]) <= np.abs(stamps[right] - short.stamps_ns), left, right
        )
    keep = np.abs(stamps[nearest] - short.stamps_ns) <= max_diff_ns
    if not np.any(keep):
        raise TrajectoryError(
            f"the estimate ({_span(estimate)}) never overlaps the ground truth ({_span(reference)}) "
            f"within {max_diff_ns * 1e-9:g} s"
        )
    short_ids = np.flatnonzero(keep)
    long_ids = nearest[keep]
    # Two poses of the short one can share a nearest pose (only when the long one has gaps):
    # the first pair keeps it, so both sides stay strictly increasing in time.
    long_ids, first = np.unique(long_ids, return_index=True)
    short_ids = short_ids[first]
    if estimate_shorter:
        return Associated(reference.take(long_ids), estimate.take(short_ids))
    return Associated(reference.take(short_ids), estimate.take(long_ids))


def _span(traj: Trajectory) -> str:
    return f"{len(traj)} poses, {traj.stamps_ns[0] * 1e-9:.3f}-{traj.stamps_ns[-1] * 1e-9:.3f} s"
