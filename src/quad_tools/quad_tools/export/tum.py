"""``quadsim export --format tum``: the ground truth of the body and of the camera's optical frame as TUM files.

``groundtruth.tum`` is base_link in ``odom`` at every step; ``groundtruth_camera.tum``
(runs with a camera) is camera_optical in ``odom`` at every camera frame, through /tf_static's
fixed mount, the pose a visual method estimates. ``--estimate TOPIC`` adds ``<topic>.tum``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from quad_msgs_bridge import contract
from quad_sim.world.frames import frame_prefix
from quad_tools.bag.bagdata import topic_name
from quad_tools.bag.images import COLOUR, image_stamps, image_topics
from quad_tools.bag.poses import fixed_transform, read_estimate, read_ground_truth, read_static_frames
from quad_tools.trajectory.tum import write_tum

BODY_FILE = "groundtruth.tum"
CAMERA_FILE = "groundtruth_camera.tum"


def topic_file(topic: str) -> str:
    """``/fiducial/pose -> fiducial_pose.tum``: a topic's file name."""
    return topic.strip("/").replace("/", "_") + ".tum"


def export_tum(bag: Path, out: Path, *, namespace: str = "", estimates: Sequence[str] = ()) -> list[Path]:
    """Write the TUM files into ``out``; the paths written."""
    truth = read_ground_truth(bag, namespace)
    written = [write_tum(out / BODY_FILE, truth.poses)]
    colour = topic_name(namespace, COLOUR)
    if colour in image_topics(bag):
        prefix = frame_prefix(namespace)
        mount = fixed_transform(read_static_frames(bag), prefix + contract.BODY_FRAME, prefix + contract.CAMERA_FRAME)
        frames = image_stamps(bag, colour)
        index = truth.poses.stamps_ns.searchsorted(frames)
        keep = (index < len(truth.poses)) & (truth.poses.stamps_ns[index.clip(0, len(truth.poses) - 1)] == frames)
        written.append(write_tum(out / CAMERA_FILE, truth.poses.take(index[keep]).then(mount)))
    for topic in estimates:
        written.append(write_tum(out / topic_file(topic), read_estimate(bag, topic)))
    return written
