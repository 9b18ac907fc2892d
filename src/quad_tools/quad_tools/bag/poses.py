"""Poses, velocities, IMU samples and fixed frames of a bag, for export and eval; no rclpy.

Series are keyed by header stamp and keep the first message of a repeated stamp (lockstep
re-sends the current step while it waits, bagdata.py). Frame names carry the vehicle's prefix
with several vehicles (quad_sim/world/frames.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.rosbag2 import Reader

from quad_msgs_bridge.conversions import is_no_fix
from quad_tools.errors import CliError
from quad_tools.trajectory.errors import TrajectoryError
from quad_tools.trajectory.poses import Trajectory, quaternions_to_matrices, transform

from .bagdata import topic_name
from .typed_reader import checked_connections, decode, missing_topic, open_bag, stamp_ns

ODOMETRY = "nav_msgs/msg/Odometry"
POSE = "geometry_msgs/msg/PoseStamped"
POSE_COV = "geometry_msgs/msg/PoseWithCovarianceStamped"
IMU = "sensor_msgs/msg/Imu"
TF = "tf2_msgs/msg/TFMessage"
ESTIMATE_TYPES = (POSE, POSE_COV, ODOMETRY)


@dataclass(frozen=True)
class GroundTruth:
    """The body's (base_link's) poses in ``odom`` with its velocity in ``odom`` (m/s) and body rates (rad/s)."""

    poses: Trajectory
    velocity_world: np.ndarray  # (N, 3)
    angular_velocity_body: np.ndarray  # (N, 3)


@dataclass(frozen=True)
class ImuSeries:
    stamps_ns: np.ndarray
    angular_velocity: np.ndarray  # (N, 3) rad/s in the IMU's frame
    linear_acceleration: np.ndarray  # (N, 3) m/s^2 specific force in the IMU's frame
    frame_id: str


def _first_per_stamp(reader: Reader, topic: str, msgtype: str) -> list[tuple[int, Any]]:
    connections = checked_connections(reader, {topic: msgtype})
    if not connections:
        raise missing_topic(reader, topic, msgtype, msgtype.rsplit("/", 1)[-1])
    seen: dict[int, Any] = {}
    for conn, _, raw in reader.messages(connections=connections):
        msg = decode(raw, conn)
        stamp = stamp_ns(msg.header.stamp)
        seen.setdefault(stamp, msg)
    if not seen:
        raise CliError(f"the bag {reader.path} has a {topic} topic but no messages in it")
    return sorted(seen.items(), key=lambda item: item[0])


def _xyz(v: Any) -> list[float]:
    return [float(v.x), float(v.y), float(v.z)]


def _xyzw(q: Any) -> list[float]:
    return [float(q.x), float(q.y), float(q.z), float(q.w)]


def _trajectory(stamps: list[int], positions: list[list[float]], quats: list[list[float]], topic: str) -> Trajectory:
    try:
        return Trajectory.of(stamps, positions, quats)
    except TrajectoryError as exc:
        raise CliError(f"{topic}: {exc}") from None


def read_ground_truth(bag: Path, namespace: str = "") -> GroundTruth:
    """The vehicle's ``odom`` (the simulator's ground truth); CliError if the bag has none."""
    topic = topic_name(namespace, "odom")
    reader = open_bag(bag)
    try:
        series = _first_per_stamp(reader, topic, ODOMETRY)
    finally:
        reader.close()
    stamps = [s for s, _ in series]
    poses = _trajectory(
        stamps,
        [_xyz(m.pose.pose.position) for _, m in series],
        [_xyzw(m.pose.pose.orientation) for _, m in series],
        topic,
    )
    # The contract's twist is in base_link (REP-105's child frame); EuRoC wants the velocity in the world.
    body_velocity = np.array([_xyz(m.twist.twist.linear) for _, m in series])
    world_velocity = np.einsum("nij,nj->ni", poses.rotations(), body_velocity)
    rates = np.array([_xyz(m.twist.twist.angular) for _, m in series])
    return GroundTruth(poses, world_velocity, rates)


def read_estimate(bag: Path, topic: str) -> Trajectory:
    """The poses of an estimate topic (PoseStamped, PoseWithCovarianceStamped or Odometry), without its "no fix"
    answers; one-line CliError naming the estimate topics the bag has when ``topic`` is missing or of another type."""
    reader = open_bag(bag)
    try:
        conns = [c for c in reader.connections if c.topic == topic]
        if not conns:
            have = sorted({c.topic for c in reader.connections if c.msgtype in ESTIMATE_TYPES})
            raise CliError(
                f"the bag {reader.path} has no {topic} topic; topics it has of an estimate's types "
                f"({', '.join(t.rsplit('/', 1)[-1] for t in ESTIMATE_TYPES)}): {', '.join(have) or 'none'}"
            )
        msgtype = conns[0].msgtype
        if msgtype not in ESTIMATE_TYPES:
            raise CliError(
                f"{topic} in {reader.path} has type {msgtype}; an estimate is one of {', '.join(ESTIMATE_TYPES)}"
            )
        series = _first_per_stamp(reader, topic, msgtype)
    finally:
        reader.close()
    if msgtype != POSE:
        # An estimator's "no fix" answer to a frame (docs/localisation.md): not a pose to score.
        series = [(s, m) for s, m in series if not is_no_fix(m.pose.covariance)]
        if not series:
            raise CliError(f'{topic} in {bag} holds only "no fix" answers (pose.covariance[0] < 0): nothing to score')
    pose = (lambda m: m.pose) if msgtype == POSE else (lambda m: m.pose.pose)
    return _trajectory(
        [s for s, _ in series],
        [_xyz(pose(m).position) for _, m in series],
        [_xyzw(pose(m).orientation) for _, m in series],
        topic,
    )


def read_imu(bag: Path, namespace: str = "") -> ImuSeries:
    """The simulated IMU (``imu/data_raw``): gyro and specific force at every sensor step."""
    topic = topic_name(namespace, "imu/data_raw")
    reader = open_bag(bag)
    try:
        series = _first_per_stamp(reader, topic, IMU)
    finally:
        reader.close()
    return ImuSeries(
        np.array([s for s, _ in series], dtype=np.int64),
        np.array([_xyz(m.angular_velocity) for _, m in series]),
        np.array([_xyz(m.linear_acceleration) for _, m in series]),
        str(series[0][1].header.frame_id),
    )


def read_static_frames(bag: Path) -> dict[str, tuple[str, np.ndarray]]:
    """``/tf_static``'s fixed frames: child -> (parent, 4x4 pose of the child in the parent)."""
    reader = open_bag(bag)
    frames: dict[str, tuple[str, np.ndarray]] = {}
    try:
        connections = checked_connections(reader, {"/tf_static": TF})
        for conn, _, raw in reader.messages(connections=connections):
            for tr in decode(raw, conn).transforms:
                q = np.array([_xyzw(tr.transform.rotation)])
                q /= np.linalg.norm(q)
                frames[str(tr.child_frame_id)] = (
                    str(tr.header.frame_id),
                    transform(quaternions_to_matrices(q)[0], np.array(_xyz(tr.transform.translation))),
                )
    finally:
        reader.close()
    return frames


def fixed_transform(frames: dict[str, tuple[str, np.ndarray]], parent: str, child: str) -> np.ndarray:
    """The 4x4 pose of ``child`` in ``parent`` through the fixed frames; CliError if the chain is not there."""
    chain = np.eye(4)
    frame = child
    for _ in range(len(frames) + 1):
        if frame == parent:
            return chain
        if frame not in frames:
            break
        up, pose = frames[frame]
        chain = pose @ chain
        frame = up
    raise CliError(f"/tf_static has no chain of fixed frames from {parent} to {child}")
