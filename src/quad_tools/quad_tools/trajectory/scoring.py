"""A run's estimate scored from its bag: the ground truth in the asked frame, the evaluation, summary.json.

What ``quadsim eval`` does, as functions a sweep's flight calls too (campaign/flights.py), so a
campaign row's APE is the number ``quadsim eval`` prints for that flight. Every failure is one
CliError naming the topic or the file.
"""

from __future__ import annotations

import enum
import json
from pathlib import Path

from quad_msgs_bridge import contract
from quad_sim.world.frames import frame_prefix
from quad_tools.bag.bagdata import topic_name
from quad_tools.bag.images import COLOUR, image_topics
from quad_tools.bag.poses import fixed_transform, read_estimate, read_ground_truth, read_static_frames
from quad_tools.errors import CliError

from .align import Alignment
from .associate import DEFAULT_MAX_DIFF_NS
from .errors import TrajectoryError
from .evaluate import DEFAULT_RPE_DELTA_M, Evaluation, evaluate
from .poses import Trajectory

SUMMARY_KEY = "localisation"  # summary.json: topic -> Evaluation.figures()


class Frame(enum.Enum):
    """What an estimate is the pose of."""

    BODY = "body"  # base_link
    CAMERA = "camera"  # camera_optical


def ground_truth(bag: Path, namespace: str, frame: Frame) -> Trajectory:
    """The reference: base_link at every step, or camera_optical at every step (camera runs only)."""
    truth = read_ground_truth(bag, namespace).poses
    if frame is Frame.BODY:
        return truth
    if topic_name(namespace, COLOUR) not in image_topics(bag):
        raise CliError(
            f"--frame camera needs a run with a camera; the bag {bag} has no {topic_name(namespace, COLOUR)}"
        )
    prefix = frame_prefix(namespace)
    mount = fixed_transform(read_static_frames(bag), prefix + contract.BODY_FRAME, prefix + contract.CAMERA_FRAME)
    return truth.then(mount)


def score(
    bag: Path,
    topic: str,
    *,
    alignment: Alignment = Alignment.NONE,
    frame: Frame = Frame.BODY,
    namespace: str = "",
    rpe_delta_m: float = DEFAULT_RPE_DELTA_M,
    max_diff_ns: int = DEFAULT_MAX_DIFF_NS,
) -> tuple[Trajectory, Evaluation]:
    """The estimate on ``topic`` (full name) as recorded, and its evaluation against the ground truth."""
    estimate = read_estimate(bag, topic)
    reference = ground_truth(bag, namespace, frame)
    try:
        result = evaluate(reference, estimate, alignment=alignment, rpe_delta_m=rpe_delta_m, max_diff_ns=max_diff_ns)
    except TrajectoryError as exc:
        raise CliError(f"{topic}: {exc}") from None
    return estimate, result


def record_in_summary(path: Path, topic: str, result: Evaluation) -> None:
    """Add (or replace) ``localisation[topic]`` in a run's summary.json, keeping everything else."""
    try:
        summary = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise CliError(f"cannot read {path}: {exc}") from None
    if not isinstance(summary, dict):
        raise CliError(f"{path} is not a run's summary (not a JSON object)")
    entries = summary.get(SUMMARY_KEY)
    entries = entries if isinstance(entries, dict) else {}
    entries[topic] = result.figures()
    summary[SUMMARY_KEY] = entries
    path.write_text(json.dumps(summary, indent=2) + "\n")
