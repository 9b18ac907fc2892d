"""Read a rosbag2 directory of one flight into numpy series; no rclpy, no ROS installation needed.

The bag is read with the ``rosbags`` library and its Jazzy typestore, so the plot and render
verbs (and summaries computed after the fact) work on any machine that has the bag. Every
series is keyed by ``header.stamp`` (the sim time of the state a message describes, per the
topic contract), not by the bag's receive time: in lockstep the two differ, and the stamp is
what the controller saw. Lockstep re-sends the current step with the same stamp while it waits
for an answer, so each series keeps the first message of every stamp and counts the rest.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.rosbag2 import Reader

from quad_msgs_bridge.rotations import quaternions_to_euler as euler_zyx
from quad_tools.errors import CliError

from .typed_reader import checked_connections, decode, missing_topic, open_bag, stamp_ns

RPM_PER_RAD_S = 60.0 / (2.0 * np.pi)

# Topic names relative to the vehicle namespace (docs/topics-and-lockstep.md, the topic contract), and their types.
ODOM = "odom"
ESTIMATE = "imu/data"
MOTOR_SPEEDS = "motor_speeds"
COMMAND = "command/motor_speed"
SETPOINT = "setpoint"
TRAJECTORY = "command/trajectory"  # a mission's position reference; the paper's attitude flights have none
CLOCK = "/clock"  # global, never under the namespace
TYPES = {
    ODOM: "nav_msgs/msg/Odometry",
    ESTIMATE: "sensor_msgs/msg/Imu",
    MOTOR_SPEEDS: "sensor_msgs/msg/JointState",
    COMMAND: "sensor_msgs/msg/JointState",
    SETPOINT: "geometry_msgs/msg/PoseStamped",
    TRAJECTORY: "trajectory_msgs/msg/MultiDOFJointTrajectory",
    CLOCK: "rosgraph_msgs/msg/Clock",
}
ROTORS = 4


def topic_name(namespace: str, relative: str) -> str:
    """``("quad0", "odom") -> "/quad0/odom"``; ``("", "odom") -> "/odom"``; global names stay."""
    if relative.startswith("/"):
        return relative
    ns = namespace.strip("/")
    return f"/{ns}/{relative}" if ns else f"/{relative}"


# --- the record -------------------------------------------------------------------------------


@dataclass(frozen=True)
class Odometry:
    """Ground truth from ``odom``: pose in the world frame ``odom``, twist in ``base_link``."""

    t: np.ndarray  # (n,) s
    position: np.ndarray  # (n, 3) x, y, z in m (ENU)
    orientation: np.ndarray  # (n, 4) quaternion x, y, z, w
    velocity: np.ndarray  # (n, 3) u, v, w in m/s (body FLU)
    angular_velocity: np.ndarray  # (n, 3) p, q, r in rad/s (body FLU)
    euler: np.ndarray  # (n, 3) roll, pitch, yaw in rad (ZYX)

    @property
    def roll(self) -> np.ndarray:
        return self.euler[:, 0]

    @property
    def pitch(self) -> np.ndarray:
        return self.euler[:, 1]

    @property
    def yaw(self) -> np.ndarray:
        return self.euler[:, 2]


@dataclass(frozen=True)
class Estimate:
    """The filter's attitude from ``imu/data``."""

    t: np.ndarray  # (n,) s
    orientation: np.ndarray  # (n, 4) xyzw
    roll: np.ndarray  # (n,) rad
    pitch: np.ndarray  # (n,) rad


@dataclass(frozen=True)
class RotorSpeeds:
    """``motor_speeds`` (measured, after the motor lag) or ``command/motor_speed``, in rotor order."""

    t: np.ndarray  # (n,) s
    speeds: np.ndarray  # (n, 4) rad/s

    @property
    def rpm(self) -> np.ndarray:
        return self.speeds * RPM_PER_RAD_S


@dataclass(frozen=True)
class Setpoints:
    """``setpoint``: position.z is the altitude, orientation the attitude reference."""

    t: np.ndarray  # (n,) s
    altitude: np.ndarray  # (n,) m
    roll: np.ndarray  # (n,) rad
    pitch: np.ndarray  # (n,) rad
    yaw: np.ndarray  # (n,) rad


@dataclass(frozen=True)
class Reference:
    """``command/trajectory``: the first point of each message, in ``odom``, as position_node reads it.

    ``values`` are the reference rows of flight/tracking.py: x y z (m), yaw (rad), vx vy vz
    (m/s), ax ay az (m/s^2); a point without velocities or accelerations reads them as zero.
    """

    t: np.ndarray  # (n,) s
    values: np.ndarray  # (n, 10)

    @property
    def position(self) -> np.ndarray:
        return self.values[:, 0:3]

    @property
    def yaw(self) -> np.ndarray:
        return self.values[:, 3]

    @property
    def velocity(self) -> np.ndarray:
        return self.values[:, 4:7]

    @property
    def acceleration(self) -> np.ndarray:
        return self.values[:, 7:10]


@dataclass(frozen=True)
class TopicStats:
    messages: int  # as stored in the bag
    duplicates: int  # same stamp again (lockstep re-sends), dropped
    malformed: int  # rows that break the contract (e.g. not 4 rotor speeds), dropped
    bag_time_fallback: bool  # header stamps were all zero, so bag timestamps are used


@dataclass(frozen=True)
class FlightData:
    """One flight as read from a bag. Only ``odom`` is required; other topics are None if absent."""

    path: Path
    namespace: str
    odom: Odometry
    estimate: Estimate | None
    motor_speeds: RotorSpeeds | None
    command: RotorSpeeds | None
    setpoint: Setpoints | None
    clock: np.ndarray | None  # (n,) s, /clock values
    reference: Reference | None = None  # a mission's command/trajectory
    stats: dict[str, TopicStats] = field(default_factory=dict)  # keyed by full topic name

    @property
    def duration(self) -> float:
        """Sim time covered by the odometry, s."""
        return float(self.odom.t[-1] - self.odom.t[0]) if len(self.odom.t) else 0.0


# --- reading ----------------------------------------------------------------------------------


def _vec(v: Any) -> tuple[float, float, float]:
    return (float(v.x), float(v.y), float(v.z))


def _quat(q: Any) -> tuple[float, float, float, float]:
    return (float(q.x), float(q.y), float(q.z), float(q.w))


def _odom_row(msg: Any) -> list[float] | None:
    pose, twist = msg.pose.pose, msg.twist.twist
    return [*_vec(pose.position), *_quat(pose.orientation), *_vec(twist.linear), *_vec(twist.angular)]


def _imu_row(msg: Any) -> list[float] | None:
    return list(_quat(msg.orientation))


def _joint_row(msg: Any) -> list[float] | None:
    velocity = np.asarray(msg.velocity, dtype=float).ravel()
    return velocity.tolist() if velocity.size == ROTORS else None


def _pose_row(msg: Any) -> list[float] | None:
    return [float(msg.pose.position.z), *_quat(msg.pose.orientation)]


def _trajectory_row(msg: Any) -> list[float] | None:
    # The first point's first transform (a point without one breaks the contract); yaw of its
    # rotation, ZYX; empty velocities or accelerations are zero (a position-only waypoint).
    if not msg.points or not msg.points[0].transforms:
        return None
    point = msg.points[0]
    tf = point.transforms[0]
    x, y, z, w = _quat(tf.rotation)
    row = [*_vec(tf.translation), math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)]
    for twists in (point.velocities, point.accelerations):
        row += list(_vec(twists[0].linear)) if twists else [0.0, 0.0, 0.0]
    return row


def _clock_row(msg: Any) -> list[float] | None:
    return []


ROWS: dict[str, Callable[[Any], list[float] | None]] = {
    ODOM: _odom_row,
    ESTIMATE: _imu_row,
    MOTOR_SPEEDS: _joint_row,
    COMMAND: _joint_row,
    SETPOINT: _pose_row,
    TRAJECTORY: _trajectory_row,
    CLOCK: _clock_row,
}
WIDTH = {ODOM: 13, ESTIMATE: 4, MOTOR_SPEEDS: ROTORS, COMMAND: ROTORS, SETPOINT: 5, TRAJECTORY: 10, CLOCK: 0}


@dataclass
class _Collected:
    """Raw rows of one topic in bag order, before dedup."""

    stamps: list[int] = field(default_factory=list)
    bag_times: list[int] = field(default_factory=list)
    rows: list[list[float]] = field(default_factory=list)
    malformed: int = 0


def _dedup(col: _Collected, width: int, bag_start: int) -> tuple[np.ndarray, np.ndarray, int, bool]:
    """First message of each stamp, sorted by stamp -> (t in s, values (n, width), duplicates, fallback)."""
    stamps = np.asarray(col.stamps, dtype=np.int64)
    fallback = bool(len(stamps) > 1 and not np.any(stamps))
    if fallback:
        # A client that never stamps: the bag's receive time is all there is, made relative
        # to the bag's start so it reads like sim time from zero.
        stamps = np.asarray(col.bag_times, dtype=np.int64) - bag_start
    # np.unique's return_index gives the first occurrence of every stamp, which is the one to
    # keep: a lockstep re-send repeats a step the controller has already answered.
    unique, first = np.unique(stamps, return_index=True)
    values = np.asarray(col.rows, dtype=float).reshape(len(col.rows), width)[first]
    return unique.astype(float) * 1e-9, values, len(stamps) - len(unique), fallback


def _collect(reader: Reader, wanted: dict[str, str]) -> dict[str, _Collected]:
    """Deserialize only the wanted topics (full name -> relative key) from an open reader."""
    connections = checked_connections(reader, {topic: TYPES[key] for topic, key in wanted.items()})
    out = {topic: _Collected() for topic in {c.topic for c in connections}}
    for conn, bag_time, raw in reader.messages(connections=connections):
        key = wanted[conn.topic]
        msg = decode(raw, conn)
        col = out[conn.topic]
        row = ROWS[key](msg)
        if row is None:
            col.malformed += 1
            continue
        col.stamps.append(stamp_ns(msg.clock if key == CLOCK else msg.header.stamp))
        col.bag_times.append(bag_time)
        col.rows.append(row)
    return out


def read_flight(path: str | Path, namespace: str = "") -> FlightData:
    """Read the flight in the rosbag2 directory ``path``; vehicle topics under ``namespace``.

    Raises CliError (one line) for a missing directory, a directory without metadata.yaml, a bag
    that cannot be opened, a topic of the wrong type, or a bag without ``odom`` messages.
    """
    path = Path(path)
    wanted = {topic_name(namespace, rel): rel for rel in TYPES}
    reader = open_bag(path)
    try:
        odom_topic = topic_name(namespace, ODOM)
        present = {c.topic for c in reader.connections}
        if odom_topic not in present:
            raise missing_topic(reader, odom_topic, TYPES[ODOM], "odometry")
        collected = _collect(reader, wanted)
        bag_start = reader.start_time
    finally:
        reader.close()

    series: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    stats: dict[str, TopicStats] = {}
    for topic, col in collected.items():
        key = wanted[topic]
        if not col.rows:
            continue
        t, values, duplicates, fallback = _dedup(col, WIDTH[key], bag_start)
        series[key] = (t, values)
        stats[topic] = TopicStats(len(col.rows) + col.malformed, duplicates, col.malformed, fallback)
    if ODOM not in series:
        raise CliError(f"the bag {path} has a {odom_topic} topic but no odometry messages in it")

    t, v = series[ODOM]
    odom = Odometry(t, v[:, 0:3], v[:, 3:7], v[:, 7:10], v[:, 10:13], euler_zyx(v[:, 3:7]))
    estimate = None
    if ESTIMATE in series:
        t, v = series[ESTIMATE]
        rpy = euler_zyx(v)
        estimate = Estimate(t, v, rpy[:, 0], rpy[:, 1])
    setpoint = None
    if SETPOINT in series:
        t, v = series[SETPOINT]
        rpy = euler_zyx(v[:, 1:5])
        setpoint = Setpoints(t, v[:, 0], rpy[:, 0], rpy[:, 1], rpy[:, 2])
    return FlightData(
        path=path,
        namespace=namespace,
        odom=odom,
        estimate=estimate,
        motor_speeds=RotorSpeeds(*series[MOTOR_SPEEDS]) if MOTOR_SPEEDS in series else None,
        command=RotorSpeeds(*series[COMMAND]) if COMMAND in series else None,
        setpoint=setpoint,
        clock=series[CLOCK][0] if CLOCK in series else None,
        reference=Reference(*series[TRAJECTORY]) if TRAJECTORY in series else None,
        stats=stats,
    )


def hold(t: np.ndarray, series_t: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Sample a series at times t, holding the previous value (setpoints are piecewise constant)."""
    idx = np.clip(np.searchsorted(series_t, t, side="right") - 1, 0, len(series_t) - 1)
    return values[idx]


def output_dir(bag: Path, out: str | None) -> Path:
    """Where a verb writes its files: ``-o`` if given, else next to (beside) the bag directory."""
    target = Path(out) if out else bag.resolve().parent
    try:
        target.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CliError(f"cannot create the output directory {target}: {exc.strerror}") from exc
    return target
