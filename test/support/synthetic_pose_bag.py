"""A flight's ground truth and an estimate of it with known errors, written as a rosbag2 bag (MCAP) without ROS.

The ground truth (``/odom``) flies a 1 m circle at 500 Hz for ``duration`` s, climbing and
turning; the estimate is it at 30 Hz, moved by a known similarity (``scale``, ``yaw``,
``offset``) and perturbed by seeded noise, as PoseStamped (``/est``),
PoseWithCovarianceStamped (``/est_cov``) and Odometry (``/est_odom``). A camera run's fixed
frames go to /tf_static. Messages are built with the rosbags typestore, so no rclpy.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from synthetic_camera_bag import TYPESTORE, Message, write_bag

T = TYPESTORE.types
ODOM = "nav_msgs/msg/Odometry"
POSE = "geometry_msgs/msg/PoseStamped"
POSE_COV = "geometry_msgs/msg/PoseWithCovarianceStamped"
TF = "tf2_msgs/msg/TFMessage"
IMU = "sensor_msgs/msg/Imu"
STEP_NS = 2_000_000


@dataclass(frozen=True)
class PoseBagSpec:
    duration: float = 3.0
    estimate_rate: float = 30.0
    scale: float = 1.0
    yaw: float = 0.0  # rad, of the estimate's frame
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    noise: float = 0.01  # m, per axis; the orientation gets noise / 10 rad per axis
    seed: int = 7
    estimate_start: float = 0.0  # s: the estimate begins here (a late start, or none in the truth's span)


def _stamp(ns: int) -> Any:
    return T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)


def _header(ns: int, frame: str) -> Any:
    return T["std_msgs/msg/Header"](stamp=_stamp(ns), frame_id=frame)


def _quat_z(yaw: float) -> np.ndarray:
    return np.array([0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)])


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    )


def truth_at(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, quaternion (x, y, z, w) and body velocity of the ground truth at t s."""
    p = np.array([np.cos(t), np.sin(t), 1.0 + 0.2 * t])
    roll, pitch, yaw = 0.1 * np.sin(3 * t), 0.05 * np.cos(2 * t), 0.5 * t
    q = _qmul(
        _quat_z(yaw),
        _qmul(np.array([0, np.sin(pitch / 2), 0, np.cos(pitch / 2)]), [np.sin(roll / 2), 0, 0, np.cos(roll / 2)]),
    )
    return p, q / np.linalg.norm(q), np.array([0.1, 0.0, 0.0])


def _pose(p: np.ndarray, q: np.ndarray) -> Any:
    return T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=p[0], y=p[1], z=p[2]),
        orientation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]),
    )


def _vector(v: np.ndarray) -> Any:
    return T["geometry_msgs/msg/Vector3"](x=float(v[0]), y=float(v[1]), z=float(v[2]))


def odometry(ns: int, p: np.ndarray, q: np.ndarray, v: np.ndarray, frame: str = "odom") -> Any:
    return T[ODOM](
        header=_header(ns, frame),
        child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=_pose(p, q), covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](
            twist=T["geometry_msgs/msg/Twist"](linear=_vector(v), angular=_vector(np.zeros(3))), covariance=np.zeros(36)
        ),
    )


def imu(ns: int) -> Any:
    return T[IMU](
        header=_header(ns, "imu_link"),
        orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        orientation_covariance=np.array([-1.0] + [0.0] * 8),
        angular_velocity=_vector(np.array([0.01, 0.02, 0.5])),
        angular_velocity_covariance=np.zeros(9),
        linear_acceleration=_vector(np.array([0.0, 0.0, 9.81])),
        linear_acceleration_covariance=np.zeros(9),
    )


def static_frames() -> Any:
    def tf(parent: str, child: str, xyz: tuple[float, float, float], q: tuple[float, float, float, float]) -> Any:
        return T["geometry_msgs/msg/TransformStamped"](
            header=_header(0, parent),
            child_frame_id=child,
            transform=T["geometry_msgs/msg/Transform"](
                translation=_vector(np.array(xyz)),
                rotation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]),
            ),
        )

    s = np.sin(np.radians(10.0))  # half of the 20 deg the camera looks down, as the suite mounts it
    c = np.cos(np.radians(10.0))
    return T[TF](
        transforms=[
            tf("base_link", "imu_link", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)),
            tf("base_link", "camera_link", (0.1, 0.0, -0.02), (0.0, s, 0.0, c)),
            tf("camera_link", "camera_optical", (0.0, 0.0, 0.0), (-0.5, 0.5, -0.5, 0.5)),
        ]
    )


def estimate_of(spec: PoseBagSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stamps (ns), positions and quaternions of the estimate the spec describes."""
    rng = np.random.default_rng(spec.seed)
    period = round(1e9 / spec.estimate_rate / STEP_NS) * STEP_NS  # on the ground truth's steps
    end = round(spec.duration * 1e9)
    stamps = np.arange(round(spec.estimate_start * 1e9 / STEP_NS) * STEP_NS, end + 1, period, dtype=np.int64)
    c, s = np.cos(spec.yaw), np.sin(spec.yaw)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    qz = _quat_z(spec.yaw)
    positions, quats = [], []
    for ns in stamps:
        p, q, _ = truth_at(ns * 1e-9)
        positions.append(spec.scale * rot @ p + np.array(spec.offset) + rng.normal(0.0, spec.noise, 3))
        dq = np.concatenate([rng.normal(0.0, spec.noise / 20, 3), [1.0]])
        quat = _qmul(_qmul(qz, q), dq / np.linalg.norm(dq))
        quats.append(quat / np.linalg.norm(quat))
    return stamps, np.array(positions), np.array(quats)


def pose_messages(spec: PoseBagSpec, *, camera_frames: bool = True) -> list[Message]:
    out: list[Message] = [("/tf_static", TF, 0, static_frames())] if camera_frames else []
    for k in range(round(spec.duration * 1e9 / STEP_NS) + 1):
        ns = k * STEP_NS
        p, q, v = truth_at(ns * 1e-9)
        out.append(("/odom", ODOM, ns, odometry(ns, p, q, v)))
        out.append(("/imu/data_raw", IMU, ns, imu(ns)))
    for ns, p, q in zip(*estimate_of(spec), strict=True):
        header = _header(int(ns), "odom")
        out.append(("/est", POSE, int(ns), T[POSE](header=header, pose=_pose(p, q))))
        cov = T["geometry_msgs/msg/PoseWithCovariance"](pose=_pose(p, q), covariance=np.eye(6).ravel() * 1e-4)
        out.append(("/est_cov", POSE_COV, int(ns), T[POSE_COV](header=header, pose=cov)))
        out.append(("/est_odom", ODOM, int(ns), odometry(int(ns), p, q, np.zeros(3))))
    out.sort(key=lambda m: m[2])
    return out


def write_pose_bag(path: Path, spec: PoseBagSpec | None = None, *, camera_frames: bool = True) -> PoseBagSpec:
    spec = spec or PoseBagSpec()
    write_bag(path, pose_messages(spec, camera_frames=camera_frames))
    return spec
