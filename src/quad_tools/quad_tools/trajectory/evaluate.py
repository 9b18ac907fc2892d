"""One estimate scored against the ground truth: associate, align, APE and RPE, in one record.

The steps and their order are evo's (``evo_ape``/``evo_rpe``): associate by nearest stamp,
align the associated estimate (on all its poses), then score; RPE pairs are picked on the
aligned estimate's path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .align import Alignment, AlignmentResult, align
from .associate import DEFAULT_MAX_DIFF_NS, associate
from .errors import TrajectoryError
from .metrics import ErrorStats, PoseError, ape, rpe
from .poses import Trajectory

DEFAULT_RPE_DELTA_M = 1.0


@dataclass(frozen=True)
class Evaluation:
    alignment: Alignment
    transform: AlignmentResult
    reference: Trajectory  # associated ground truth
    estimate: Trajectory  # associated estimate, aligned
    estimate_poses: int  # before association
    ape: PoseError
    rpe_delta_m: float
    rpe: PoseError | None  # None when the path is shorter than rpe_delta_m
    rpe_note: str = ""

    def figures(self) -> dict[str, object]:
        """The numbers for summary.json and campaign rows: flat, units in the names."""
        out: dict[str, object] = {
            "alignment": self.alignment.value,
            "associated_poses": len(self.estimate),
            "estimate_poses": self.estimate_poses,
            "alignment_scale": self.transform.scale,
            "alignment_yaw_deg": float(
                np.degrees(np.arctan2(self.transform.rotation[1, 0], self.transform.rotation[0, 0]))
            ),
            "alignment_translation_m": [float(v) for v in self.transform.translation],
        }
        out |= _stats("ape_translation", "m", self.ape.translation)
        out |= _stats("ape_rotation", "deg", self.ape.rotation)
        out["rpe_delta_m"] = self.rpe_delta_m
        if self.rpe is None:
            out["rpe_note"] = self.rpe_note
        else:
            out["rpe_pairs"] = int(self.rpe.translation_m.size)
            out |= _stats("rpe_translation", "m", self.rpe.translation)
            out |= _stats("rpe_rotation", "deg", self.rpe.rotation)
        return out


def _stats(name: str, unit: str, stats: ErrorStats) -> dict[str, object]:
    return {f"{name}_{key}_{unit}": value for key, value in stats.to_dict().items() if key != "count"}


def evaluate(
    reference: Trajectory,
    estimate: Trajectory,
    *,
    alignment: Alignment = Alignment.NONE,
    rpe_delta_m: float = DEFAULT_RPE_DELTA_M,
    max_diff_ns: int = DEFAULT_MAX_DIFF_NS,
) -> Evaluation:
    """Score ``estimate`` against ``reference``; TrajectoryError if they never overlap in time."""
    if not rpe_delta_m > 0.0:
        raise TrajectoryError(f"the RPE distance must be > 0 m, got {rpe_delta_m}")
    pairs = associate(reference, estimate, max_diff_ns=max_diff_ns)
    transform = align(pairs.estimate, pairs.reference, alignment)
    aligned = transform.apply(pairs.estimate)
    relative: PoseError | None
    note = ""
    try:
        relative = rpe(pairs.reference, aligned, delta_m=rpe_delta_m)
    except TrajectoryError as exc:
        relative, note = None, str(exc)
    return Evaluation(
        alignment,
        transform,
        pairs.reference,
        aligned,
        len(estimate),
        ape(pairs.reference, aligned),
        rpe_delta_m,
        relative,
        note,
    )
