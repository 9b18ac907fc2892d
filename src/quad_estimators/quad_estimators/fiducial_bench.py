"""The fiducial estimator's error against distance and viewing angle, on the simulator's own frames.

No ROS graph: a PyBullet client with a world (scenery.py) and the suite's camera
(pybullet_camera.PyBulletCamera, TinyRenderer: the reference the flights' default ray caster is
tested against, so the figures stay the measured ones) renders the
frame a vehicle at a known pose sees; the estimator's base_link pose is compared with that
pose. docs/localisation.md ("Fiducial estimator") has the numbers; ``python -m
quad_estimators.fiducial_bench`` prints them again.

The grid (``sweep``): one tag lying flat at the origin (its face 2 mm up) on the checkerboard ground, the camera
at ``distance`` from its centre on a line ``angle`` away from the tag's normal (0: straight
above it), coming from ``azimuth`` (not along a tag axis, so that no edge is aligned with the
pixel grid), its optical axis through the tag's centre and level (no roll). The vehicle is
wherever that camera is through the mount; only the camera's view matters to the estimator.

The hover (``hover_poses``): the vehicle level at the paper's start (0, 0, 1) m in
config/worlds/fiducials.yaml, with the default forward camera, which sees the pad's tag 1.8 m
ahead at 57 deg from its normal, and the upright tags behind it; plus small offsets and turns
around that hover, as a position loop holding it would see.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, replace

import cv2
import numpy as np
import pybullet as p

from quad_msgs_bridge.rotations import euler_to_quaternion
from quad_sim.physics.pybullet_scenery import add_scenery
from quad_sim.physics.scenery import TAG_THICKNESS, CheckerboardGround, Scenery, Tag, load_scenery
from quad_sim.sensors.camera import OpticalPose, optical_pose, project
from quad_sim.sensors.camera_config import CameraParams
from quad_sim.sensors.pybullet_camera import PyBulletCamera
from quad_sim.sensors.sensor_config import load_sensors
from quad_sim.state import rotation_matrix

from .fiducial import CameraMount, FiducialEstimator, PoseEstimate, mount_of

GROUND = CheckerboardGround(60.0, 0.5, ((0.92, 0.92, 0.92), (0.12, 0.12, 0.12)))  # fiducials.yaml's
AZIMUTH = math.radians(-150.0)  # where the camera comes from, seen from the tag
DISTANCES = (
    1.0,
    1.5,
    2.0,
    3.0,
    4.0,
    6.0,
)  # m: nearer than 1 m the 0.6 m tag does not fit the 60 deg view at every angle
ANGLES = (0.0, 15.0, 30.0, 45.0, 60.0)  # deg from the tag's normal
HOVER = (0.0, 0.0, 1.0)  # m: the paper's start


@dataclass(frozen=True)
class Sample:
    """One rendered frame: where the camera was, and what the estimator made of it."""

    distance: float  # m, camera_optical to the tag's centre (the grid), or to the nearest tag used (hover)
    angle: float  # rad between the tag's normal and the line of sight (the grid); 0 for the hover
    detected: bool  # a pose came out
    position_error: float  # m, |estimated - true| base_link position; nan when not detected
    rotation_error: float  # rad, the angle of R_true^T R_estimated; nan when not detected
    position_sigma: float  # m, sqrt(trace) of the covariance's position block; nan when not detected
    nees: float  # the 6-dof normalised error e^T P^-1 e (about 6 when the covariance is right); nan when not
    corner_rms: float  # px, the detected corners against the true projections; nan when not detected
    tags: tuple[int, ...]  # the ids used
    in_frame: bool = True  # the grid: all four corners of the tag's black border fall on the image
    ambiguity: float = math.nan  # PoseEstimate.ambiguity: how close IPPE's other pose came


@contextmanager
def _client(scenery: Scenery) -> Iterator[int]:
    cid = p.connect(p.DIRECT)
    try:
        add_scenery(cid, scenery)
        yield cid
    finally:
        p.disconnect(physicsClientId=cid)


def base_pose_of(optical: OpticalPose, mount: CameraMount) -> tuple[np.ndarray, np.ndarray]:
    """(position, odom_R_base_link) of the vehicle whose camera_optical is ``optical``."""
    r_wb = optical.rotation @ mount.rotation.T
    return optical.position - r_wb @ mount.translation, r_wb


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray) -> OpticalPose:
    """camera_optical at ``eye``, its z axis through ``target``, image-up (-y) as near ``up`` as it can be."""
    z = (target - eye) / np.linalg.norm(target - eye)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    return OpticalPose(eye, np.column_stack([x, np.cross(z, x), z]))


def grid_pose(distance: float, angle: float, azimuth: float = AZIMUTH) -> OpticalPose:
    """The camera of the grid: ``distance`` from the origin, ``angle`` off the +z normal, from ``azimuth``."""
    towards = np.array([math.cos(azimuth), math.sin(azimuth), 0.0])  # from the tag to the camera, level
    centre = np.array([0.0, 0.0, TAG_THICKNESS])
    eye = centre + distance * (math.sin(angle) * towards + math.cos(angle) * np.array([0.0, 0.0, 1.0]))
    # Image-up: world up when the camera looks across, the far side of the tag when it looks
    # straight down; in between a blend of both, never along the line of sight.
    up = math.sin(angle) * np.array([0.0, 0.0, 1.0]) - math.cos(angle) * towards
    return look_at(eye, centre, up)


def _score(
    estimate: PoseEstimate | None, position: np.ndarray, rotation: np.ndarray, distance: float, angle: float, rms: float
) -> Sample:
    if estimate is None:
        nan = math.nan
        return Sample(distance, angle, False, nan, nan, nan, nan, nan, ())
    dp = estimate.position - position
    dr = rotation.T @ estimate.rotation
    # The error in the covariance's own terms: position in odom, rotation about odom's axes.
    r_err = np.asarray(_log(estimate.rotation @ rotation.T))
    err = np.concatenate([dp, r_err])
    nees = float(err @ np.linalg.solve(estimate.covariance, err))
    return Sample(
        distance=distance,
        angle=angle,
        detected=True,
        position_error=float(np.linalg.norm(dp)),
        rotation_error=float(math.acos(max(-1.0, min(1.0, 0.5 * (np.trace(dr) - 1.0))))),
        position_sigma=float(math.sqrt(np.trace(estimate.covariance[:3, :3]))),
        nees=nees,
        corner_rms=rms,
        ambiguity=estimate.ambiguity,
        tags=tuple(fix.id for fix in estimate.tags),
    )


def _log(r: np.ndarray) -> np.ndarray:
    """The rotation vector of ``r``."""
    w, _ = cv2.Rodrigues(np.asarray(r, dtype=float))
    return np.asarray(w).ravel()


def _corners(tag: Tag) -> np.ndarray:
    """The black border's corners in the world, in cv2.aruco's order."""
    s = 0.5 * tag.size
    local = np.array([[-s, s, 0.0], [s, s, 0.0], [s, -s, 0.0], [-s, -s, 0.0]])
    return local @ tag.rotation.T + np.asarray(tag.position)


def _in_frame(tag: Tag, optical: OpticalPose, camera: PyBulletCamera) -> bool:
    uv = project(_corners(tag), optical, camera.intrinsics)
    w, h = camera.params.width, camera.params.height
    return bool(np.isfinite(uv).all() and (uv >= 0).all() and (uv[:, 0] <= w - 1).all() and (uv[:, 1] <= h - 1).all())


def _corner_rms(
    estimator: FiducialEstimator, rgb: np.ndarray, optical: OpticalPose, camera: PyBulletCamera, tags: dict[int, Tag]
) -> float:
    """The detector's corners against the true projections of the mapped tags' corners (px, RMS)."""
    errors = []
    for d in estimator.detect(rgb):
        tag = tags.get(d.id)
        if tag is None:
            continue
        truth = project(_corners(tag), optical, camera.intrinsics)
        errors.append(np.sum((d.corners - truth) ** 2, axis=1))
    return float(math.sqrt(np.mean(np.concatenate(errors)))) if errors else math.nan


def sweep(
    distances: Iterable[float] = DISTANCES,
    angles_deg: Iterable[float] = ANGLES,
    *,
    tag_size: float = 0.6,
    camera: CameraParams | None = None,
    azimuth: float = AZIMUTH,
) -> tuple[Sample, ...]:
    """One frame per (distance, angle) of a flat tag (module docstring); the default tag is the pad's."""
    params = camera or load_sensors("camera").camera
    tag = Tag(0, tag_size, (0.0, 0.0, TAG_THICKNESS), (0.0, 0.0, 0.0))  # lying on the ground
    mount = mount_of(params)
    tags = {0: tag}
    estimator = FiducialEstimator(tags, mount)
    samples = []
    with _client(Scenery("fiducial bench", GROUND, (tag,))) as cid:
        renderer = PyBulletCamera(cid, params)
        k = renderer.intrinsics.k
        for distance in distances:
            for angle in (math.radians(a) for a in angles_deg):
                optical = grid_pose(distance, angle, azimuth)
                position, rotation = base_pose_of(optical, mount)
                rgb = renderer.render_pose(optical).rgb
                rms = _corner_rms(estimator, rgb, optical, renderer, tags)
                sample = _score(estimator.estimate(rgb, k), position, rotation, distance, angle, rms)
                samples.append(replace(sample, in_frame=_in_frame(tag, optical, renderer)))
    return tuple(samples)


def hover_poses(
    offsets: Sequence[float] = (-0.1, 0.0, 0.1), turns_deg: Sequence[float] = (-5.0, 0.0, 5.0)
) -> tuple[tuple[tuple[float, float, float], tuple[float, float, float, float]], ...]:
    """The hover and poses around it: each of x, y, z offset by ``offsets`` (m) while level, and each
    of roll, pitch, yaw by ``turns_deg`` at the hover point; (position, orientation xyzw)."""
    poses = []
    for axis in range(3):
        for offset in offsets:
            position = list(HOVER)
            position[axis] += offset
            poses.append(((position[0], position[1], position[2]), (0.0, 0.0, 0.0, 1.0)))
    for axis in range(3):
        for turn in turns_deg:
            if turn == 0.0:
                continue
            rpy = [0.0, 0.0, 0.0]
            rpy[axis] = math.radians(turn)
            poses.append((HOVER, euler_to_quaternion(*rpy)))
    return tuple(poses)


def hover(
    poses: Iterable[tuple[Sequence[float], Sequence[float]]] | None = None,
    *,
    world: str = "fiducials",
    camera: CameraParams | None = None,
    only: Sequence[int] | None = None,
) -> tuple[Sample, ...]:
    """Frames of the world from vehicle poses (position m, orientation xyzw), estimated with the world's
    tags (or ``only`` those ids: the pad's tag alone is ``only=(0,)``)."""
    params = camera or load_sensors("camera").camera
    scenery = load_scenery(world)
    tags = scenery.tags if only is None else {i: scenery.tags[i] for i in only}
    mount = mount_of(params)
    estimator = FiducialEstimator(tags, mount)
    samples = []
    with _client(scenery) as cid:
        renderer = PyBulletCamera(cid, params)
        k = renderer.intrinsics.k
        for position, orientation in hover_poses() if poses is None else poses:
            optical = optical_pose(position, orientation, params)
            truth = np.asarray(position, dtype=float), rotation_matrix(np.asarray(orientation, dtype=float))
            rgb = renderer.render_pose(optical).rgb
            estimate = estimator.estimate(rgb, k)
            nearest = min((fix.distance for fix in estimate.tags), default=math.nan) if estimate else math.nan
            rms = _corner_rms(estimator, rgb, optical, renderer, tags)
            samples.append(_score(estimate, truth[0], truth[1], nearest, 0.0, rms))
    return tuple(samples)


def _cell(s: Sample) -> str:
    if not s.detected:
        return "not detected" if s.in_frame else "out of frame"
    return f"{100 * s.position_error:.2f} / {math.degrees(s.rotation_error):.2f} ({100 * s.position_sigma:.1f})"


def table(samples: Sequence[Sample]) -> str:
    """A markdown table: a row per distance, a column per angle, each cell "position error cm /
    rotation error deg (sigma cm)", then the consistency of the covariance and the corners."""
    angles = sorted({s.angle for s in samples})
    distances = sorted({s.distance for s in samples})
    cells = {(s.distance, s.angle): _cell(s) for s in samples}
    lines = [
        "| distance | " + " | ".join(f"{math.degrees(a):.0f} deg" for a in angles) + " |",
        "|---" * (len(angles) + 1) + "|",
    ]
    lines += [f"| {d:g} m | " + " | ".join(cells[(d, a)] for a in angles) + " |" for d in distances]
    found = [s for s in samples if s.detected]
    lines.append("")
    lines.append(
        f"{len(found)} of {len(samples)} frames gave a pose; NEES mean {np.mean([s.nees for s in found]):.1f} "
        f"(6 if the covariance is right), corners {math.sqrt(np.mean([s.corner_rms**2 for s in found])):.2f} px RMS "
        "from the true projections"
    )
    return "\n".join(lines)


SMALL_TAG = 0.2  # m: a tag a third of the pad's, for the near end of the grid
SMALL_DISTANCES = (0.5, 0.75, 1.0, 1.5, 2.0)  # m


def main() -> None:
    for size, distances in ((0.6, DISTANCES), (SMALL_TAG, SMALL_DISTANCES)):
        print(f"tag {size} m (the black border's side):\n")
        print(table(sweep(distances, tag_size=size)) + "\n")
    for name, only in (("all tags", None), ("pad tag only", (0,))):
        samples = hover(only=only)
        found = [s for s in samples if s.detected]
        print(
            f"hover, {name}: {len(found)}/{len(samples)} detected, position error max "
            f"{100 * max(s.position_error for s in found):.2f} cm, rotation max "
            f"{max(math.degrees(s.rotation_error) for s in found):.2f} deg, NEES mean "
            f"{np.mean([s.nees for s in found]):.1f}, corners {np.nanmean([s.corner_rms for s in found]):.2f} px RMS"
        )


if __name__ == "__main__":
    main()
