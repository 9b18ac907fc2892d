"""A synthetic flight written as a rosbag2 bag (MCAP, version 9) with rosbags, for the bag-reading tools.

The flight is analytic, so tests know every value the reader must give back: z(t) rises from
1 m towards 1.5 m, roll(t) is a 10 deg sine, and the rotor speeds are sines around hover. The
first steps are re-sent (same stamp, later bag time) the way lockstep does at start-up.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
HOVER = 411.64  # rad/s
WALL_OFFSET_NS = 1_700_000_000 * 10**9  # bag timestamps look like wall time, unlike the stamps
RESEND_MARK = 100.0


def z_of(t: np.ndarray) -> np.ndarray:
    return 1.0 + 0.5 * (1.0 - np.exp(-np.asarray(t) / 0.4))


def roll_of(t: np.ndarray) -> np.ndarray:
    return np.radians(10.0) * np.sin(np.pi * np.asarray(t))


def pitch_of(t: np.ndarray) -> np.ndarray:
    return np.radians(2.0) * np.sin(2 * np.pi * np.asarray(t))


def yaw_of(t: np.ndarray) -> np.ndarray:
    return np.radians(5.0) * np.asarray(t)


def motor_of(t: np.ndarray) -> np.ndarray:
    """(n, 4) rad/s: each rotor its own phase, so a swapped rotor shows."""
    t = np.asarray(t)
    return HOVER + 30.0 * np.sin(2 * np.pi * t[:, None] + np.arange(4)[None, :])


def command_of(t: np.ndarray) -> np.ndarray:
    return motor_of(t) + 5.0


def estimate_roll_of(t: np.ndarray) -> np.ndarray:
    return roll_of(t) + np.radians(0.5)


def roll_setpoint_of(t: np.ndarray) -> np.ndarray:
    t = np.asarray(t)
    return np.radians(np.where((t >= 1.0) & (t < 1.5), 10.0, np.where((t >= 1.5) & (t < 2.0), -10.0, 0.0)))


def quat_zyx(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """ZYX Euler -> xyzw quaternion."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


@dataclass
class FlightSpec:
    duration: float = 2.0  # s
    rate: float = 500.0  # Hz
    namespace: str = ""
    topics: tuple[str, ...] = ("/clock", "odom", "imu/data", "motor_speeds", "command/motor_speed", "setpoint")
    resent_steps: tuple[int, ...] = (0, 0, 1)  # each entry re-sends that step once more
    zero_stamps: bool = False  # a client that never stamps: every header.stamp is 0

    @property
    def steps(self) -> int:
        return round(self.duration * self.rate) + 1

    @property
    def t(self) -> np.ndarray:
        return np.arange(self.steps) / self.rate


def _name(ns: str, rel: str) -> str:
    if rel.startswith("/"):
        return rel
    ns = ns.strip("/")
    return f"/{ns}/{rel}" if ns else f"/{rel}"


def _header(t_ns: int, frame: str) -> Any:
    T = TYPESTORE.types
    return T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9), frame_id=frame
    )


def _messages(step: int, t: float, resend: bool = False, zero_stamps: bool = False) -> dict[str, tuple[str, Any]]:
    """Relative topic -> (type, message) for one step.

    A re-send carries RESEND_MARK added to x and to the rotor speeds (real re-sends are
    identical), so a test can tell that the reader kept the first message of a stamp.
    """
    T = TYPESTORE.types
    mark = RESEND_MARK if resend else 0.0
    t_ns = 0 if zero_stamps else round(t * 1e9)
    ta = np.array([t])
    V3, Q = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]
    q = Q(*quat_zyx(float(roll_of(ta)[0]), float(pitch_of(ta)[0]), float(yaw_of(ta)[0])))
    odom = T["nav_msgs/msg/Odometry"](
        header=_header(t_ns, "odom"),
        child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](
            pose=T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=0.01 * t + mark, y=-0.02 * t, z=float(z_of(ta)[0])),
                orientation=q,
            ),
            covariance=np.zeros(36),
        ),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](
            twist=T["geometry_msgs/msg/Twist"](
                linear=V3(x=0.1 * t, y=0.2 * t, z=0.3 * t), angular=V3(x=math.sin(t), y=math.cos(t), z=0.05)
            ),
            covariance=np.zeros(36),
        ),
    )
    est_q = Q(*quat_zyx(float(estimate_roll_of(ta)[0]), float(pitch_of(ta)[0]), 0.0))
    imu = T["sensor_msgs/msg/Imu"](
        header=_header(t_ns, "imu_link"),
        orientation=est_q,
        orientation_covariance=np.zeros(9),
        angular_velocity=V3(x=0.0, y=0.0, z=0.0),
        angular_velocity_covariance=np.zeros(9),
        linear_acceleration=V3(x=0.0, y=0.0, z=9.81),
        linear_acceleration_covariance=np.zeros(9),
    )

    def joints(values: np.ndarray) -> Any:
        return T["sensor_msgs/msg/JointState"](
            header=_header(t_ns, "base_link"),
            name=[f"rotor_{i}" for i in range(4)],
            position=np.zeros(0),
            velocity=np.asarray(values, dtype=np.float64),
            effort=np.zeros(0),
        )

    sp_q = Q(*quat_zyx(float(roll_setpoint_of(ta)[0]), 0.0, 0.0))
    setpoint = T["geometry_msgs/msg/PoseStamped"](
        header=_header(t_ns, "odom"),
        pose=T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=1.5), orientation=sp_q),
    )
    clock = T["rosgraph_msgs/msg/Clock"](
        clock=T["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9)
    )
    return {
        "/clock": ("rosgraph_msgs/msg/Clock", clock),
        "odom": ("nav_msgs/msg/Odometry", odom),
        "imu/data": ("sensor_msgs/msg/Imu", imu),
        "motor_speeds": ("sensor_msgs/msg/JointState", joints(motor_of(ta)[0] + mark)),
        "command/motor_speed": ("sensor_msgs/msg/JointState", joints(command_of(ta)[0] + mark)),
        "setpoint": ("geometry_msgs/msg/PoseStamped", setpoint),
    }


def write_flight_bag(
    path: Path, spec: FlightSpec | None = None, extra: Sequence[tuple[str, str, int, Any]] = ()
) -> FlightSpec:
    """Write the synthetic flight to the (new) bag directory ``path``; returns the spec used.

    ``extra`` adds messages of other topics, each (full topic, type, stamp ns, message), written
    among the flight's steps in stamp order (e.g. synthetic_camera_bag.camera_messages).
    """
    spec = spec or FlightSpec()
    pending = sorted(extra, key=lambda m: m[2])
    types = {rel: typ for rel, (typ, _) in _messages(0, 0.0).items()}
    # Lockstep order: step k, then its re-sends while waiting, then step k+1.
    order: list[tuple[int, bool]] = []
    for step in range(spec.steps):
        order.append((step, False))
        order.extend([(step, True)] * spec.resent_steps.count(step))
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = {
            rel: writer.add_connection(_name(spec.namespace, rel), types[rel], typestore=TYPESTORE)
            for rel in spec.topics
        }
        extra_conns: dict[str, Any] = {}
        for topic, typ, _, _ in pending:
            if topic not in extra_conns:
                extra_conns[topic] = writer.add_connection(topic, typ, typestore=TYPESTORE)

        def write_extra(until_ns: float) -> None:
            while pending and pending[0][2] <= until_ns:
                topic, typ, stamp, msg = pending.pop(0)
                writer.write(extra_conns[topic], WALL_OFFSET_NS + stamp, bytes(TYPESTORE.serialize_cdr(msg, typ)))

        last_step, seq = -1, 0
        for step, resend in order:
            write_extra(round(step / spec.rate * 1e9))
            msgs = _messages(step, step / spec.rate, resend, spec.zero_stamps)
            seq = seq if step == last_step else 0
            last_step = step
            for rel, conn in conns.items():
                typ, msg = msgs[rel]
                # Receive time: wall-clock-like, following sim time, 1 us apart within a step
                # (lockstep re-sends come later in bag time with the same stamp).
                seq += 1
                bag_ns = WALL_OFFSET_NS + round(step / spec.rate * 1e9) + seq * 1000
                writer.write(conn, bag_ns, bytes(TYPESTORE.serialize_cdr(msg, typ)))
        write_extra(float("inf"))
    return spec
