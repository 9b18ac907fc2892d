"""``quadsim export --format euroc``: a camera run as an EuRoC MAV dataset (``mav0/``).

The layout and headers of Burri et al. 2016's ASL format, which VINS-Mono, OpenVINS,
ORB-SLAM3 and Kalibr read:

- ``cam0/``: the colour frames as PNG, ``data/<stamp ns>.png``, with ``data.csv``;
- ``depth0/``: the depth frames as 16-bit PNG in millimetres (0 where nothing lies within
  range), the convention of RGB-D drivers; ``depth_scale: 1000`` in its sensor.yaml says so;
- ``imu0/data.csv``: gyro (rad/s) and specific force (m/s^2) in imu_link at every sensor step;
- ``state_groundtruth_estimate0/data.csv``: the pose of imu_link (S) in ``odom`` (R), its velocity
  in R and the IMU's biases;
- every ``sensor.yaml``: T_BS (the sensor in base_link, B), the rate, the camera's intrinsics,
  the IMU's noise densities and random walks from the run's suite.

The camera's frames fall on sensor steps by its schedule (quad_sim/sensors/camera_sensor.py:
frame k goes out on the step nearest k / rate), so every image stamp has an IMU sample; the
export checks that rather than assumes it.

The bag does not hold the IMU's true biases: ``b_w`` and ``b_a`` are written as 0, which is
the truth for the ideal IMU and not for a noisy suite (the export then says so).
"""

from __future__ import annotations

import csv
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from quad_msgs_bridge import contract
from quad_sim.world.frames import frame_prefix
from quad_tools.bag.bagdata import topic_name
from quad_tools.bag.images import CAMERA_INFO, COLOUR, DEPTH, image_stamps, image_topics, read_images
from quad_tools.bag.poses import fixed_transform, read_ground_truth, read_imu, read_static_frames
from quad_tools.bag.typed_reader import checked_connections, decode, open_bag
from quad_tools.errors import CliError

from .run_sensors import RunSensors

ROOT = "mav0"
IMU_HEADER = (
    "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
    "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]"
)
STATE_HEADER = (
    "#timestamp,p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z [],"
    "v_RS_R_x [m s^-1],v_RS_R_y [m s^-1],v_RS_R_z [m s^-1],"
    "b_w_RS_S_x [rad s^-1],b_w_RS_S_y [rad s^-1],b_w_RS_S_z [rad s^-1],"
    "b_a_RS_S_x [m s^-2],b_a_RS_S_y [m s^-2],b_a_RS_S_z [m s^-2]"
)
IMAGE_HEADER = "#timestamp [ns],filename"
DEPTH_SCALE = 1000.0  # depth PNG units per metre
CHUNK = 32  # frames converted at a time: a flight's frames do not fit comfortably in memory at once


@dataclass(frozen=True)
class EurocExport:
    root: Path
    frames: int
    imu_samples: int
    states: int
    warnings: tuple[str, ...]


@dataclass(frozen=True)
class Intrinsics:
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    distortion: tuple[float, ...]


def _intrinsics(bag: Path, topic: str) -> Intrinsics:
    reader = open_bag(bag)
    try:
        connections = checked_connections(reader, {topic: "sensor_msgs/msg/CameraInfo"})
        for conn, _, raw in reader.messages(connections=connections):
            msg = decode(raw, conn)
            k = [float(v) for v in msg.k]
            return Intrinsics(int(msg.width), int(msg.height), k[0], k[4], k[2], k[5], tuple(float(d) for d in msg.d))
    finally:
        reader.close()
    raise CliError(f"the bag {bag} has no {topic} message: the camera's intrinsics are unknown")


def _matrix_yaml(t: np.ndarray) -> list[str]:
    values = ", ".join(f"{v:.17g}" for v in t.ravel())
    return ["T_BS:", "  cols: 4", "  rows: 4", f"  data: [{values}]"]


def _write_yaml(path: Path, lines: Iterable[str]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")


def _write_csv(path: Path, header: str, rows: Iterable[Iterable[object]]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        f.write(header + "\n")
        csv.writer(f, lineterminator="\n").writerows(rows)


def _write_frames(
    bag: Path, topic: str, stamps: np.ndarray, folder: Path, encode: Callable[[np.ndarray], np.ndarray]
) -> None:
    (folder / "data").mkdir(parents=True, exist_ok=True)
    for start in range(0, len(stamps), CHUNK):
        for frame in read_images(bag, topic, stamps[start : start + CHUNK]):
            if not cv2.imwrite(str(folder / "data" / f"{frame.stamp_ns}.png"), encode(frame.pixels)):
                raise CliError(f"cannot write {folder / 'data' / f'{frame.stamp_ns}.png'}")
    _write_csv(folder / "data.csv", IMAGE_HEADER, ((int(s), f"{int(s)}.png") for s in stamps))


def _colour_png(rgb: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(rgb[..., ::-1]) if rgb.ndim == 3 else rgb  # OpenCV writes BGR


def depth_png(metres: np.ndarray) -> np.ndarray:
    """float32 metres (+inf: no return) -> uint16 millimetres, 0 where there is no return."""
    finite = np.isfinite(metres)
    mm = np.where(finite, np.rint(np.where(finite, metres, 0.0) * DEPTH_SCALE), 0.0)
    return np.clip(mm, 0, 65535).astype(np.uint16)


def export_euroc(bag: Path, out: Path, sensors: RunSensors, *, namespace: str = "") -> EurocExport:
    """Write ``out/mav0``; CliError if the run has no camera (naming what is missing)."""
    colour, depth = topic_name(namespace, COLOUR), topic_name(namespace, DEPTH)
    have = image_topics(bag)
    if colour not in have:
        raise CliError(
            f"the bag {bag} has no {colour} topic: --format euroc needs a run with a camera "
            "(quadsim fly --sensors camera)"
        )
    root = out / ROOT
    prefix = frame_prefix(namespace)
    body = prefix + contract.BODY_FRAME
    frames_tf = read_static_frames(bag)
    t_imu = fixed_transform(frames_tf, body, prefix + contract.IMU_FRAME)
    t_cam = fixed_transform(frames_tf, body, prefix + contract.CAMERA_FRAME)
    camera = sensors.suite.camera
    info = _intrinsics(bag, topic_name(namespace, CAMERA_INFO))
    warnings: list[str] = []

    imu = read_imu(bag, namespace)
    stamps = image_stamps(bag, colour)
    off_imu = np.setdiff1d(stamps, imu.stamps_ns)
    if off_imu.size:
        raise CliError(f"{off_imu.size} camera frames have no IMU sample at their stamp (first at {off_imu[0]} ns)")

    _write_frames(bag, colour, stamps, root / "cam0", _colour_png)
    _write_yaml(
        root / "cam0" / "sensor.yaml",
        [
            "# General sensor definitions.",
            "sensor_type: camera",
            f"comment: quadsim colour camera ({colour}, frame {prefix}{contract.CAMERA_FRAME})",
            "",
            "# Sensor extrinsics wrt. the body-frame (base_link).",
            *_matrix_yaml(t_cam),
            "",
            "# Camera specific definitions.",
            f"rate_hz: {camera.rate:g}",
            f"resolution: [{info.width}, {info.height}]",
            "camera_model: pinhole",
            f"intrinsics: [{info.fx:.17g}, {info.fy:.17g}, {info.cx:.17g}, {info.cy:.17g}]",
            "distortion_model: radial-tangential",
            f"distortion_coefficients: [{', '.join(f'{d:g}' for d in (list(info.distortion) + [0.0] * 4)[:4])}]",
        ],
    )
    if depth in have:
        depth_stamps = image_stamps(bag, depth)
        _write_frames(bag, depth, depth_stamps, root / "depth0", depth_png)
        _write_yaml(
            root / "depth0" / "sensor.yaml",
            [
                "sensor_type: camera",
                f"comment: quadsim depth camera ({depth}): 16-bit PNG, mm along the optical axis, 0 = no return",
                *_matrix_yaml(t_cam),
                f"rate_hz: {camera.rate:g}",
                f"resolution: [{info.width}, {info.height}]",
                "camera_model: pinhole",
                f"intrinsics: [{info.fx:.17g}, {info.fy:.17g}, {info.cx:.17g}, {info.cy:.17g}]",
                f"depth_scale: {DEPTH_SCALE:g}",
            ],
        )

    _write_csv(
        root / "imu0" / "data.csv",
        IMU_HEADER,
        (
            [int(s), *(f"{v:.17g}" for v in (*w, *a))]
            for s, w, a in zip(imu.stamps_ns, imu.angular_velocity, imu.linear_acceleration, strict=True)
        ),
    )
    noise = sensors.imu
    _write_yaml(
        root / "imu0" / "sensor.yaml",
        [
            "sensor_type: imu",
            f"comment: quadsim IMU, suite {sensors.suite.name} ({imu.frame_id})",
            *_matrix_yaml(t_imu),
            f"rate_hz: {sensors.sensor_rate:g}",
            "",
            "# inertial sensor noise model parameters (static)",
            f"gyroscope_noise_density: {noise.gyroscope_noise_density:.6g}     # [ rad / s / sqrt(Hz) ]",
            f"gyroscope_random_walk: {noise.gyroscope_random_walk:.6g}       # [ rad / s^2 / sqrt(Hz) ]",
            f"accelerometer_noise_density: {noise.accelerometer_noise_density:.6g}  # [ m / s^2 / sqrt(Hz) ]",
            f"accelerometer_random_walk: {noise.accelerometer_random_walk:.6g}    # [ m / s^3 / sqrt(Hz) ]",
        ],
    )

    truth = read_ground_truth(bag, namespace)
    sensor = truth.poses.then(t_imu)
    # The IMU's velocity: the body's plus the rotation's share at the lever arm r (zero when S = B).
    lever = np.cross(truth.angular_velocity_body, t_imu[:3, 3])
    velocity = truth.velocity_world + np.einsum("nij,nj->ni", truth.poses.rotations(), lever)
    rows = (
        [int(s), *(f"{v:.17g}" for v in (*p, q[3], q[0], q[1], q[2], *v_, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))]
        for s, p, q, v_ in zip(sensor.stamps_ns, sensor.positions, sensor.quaternions, velocity, strict=True)
    )
    _write_csv(root / "state_groundtruth_estimate0" / "data.csv", STATE_HEADER, rows)
    _write_yaml(
        root / "state_groundtruth_estimate0" / "sensor.yaml",
        [
            "sensor_type: visual-inertial",
            "comment: quadsim ground truth (the simulator's odom), the pose of imu0 in odom",
            *_matrix_yaml(t_imu),
        ],
    )
    if noise.biased:
        warnings.append(
            f"the suite {sensors.suite.name} has IMU biases, which the bag does not record: "
            "state_groundtruth_estimate0's b_w and b_a are written as 0"
        )
    return EurocExport(root, len(stamps), len(imu.stamps_ns), len(sensor), tuple(warnings))
