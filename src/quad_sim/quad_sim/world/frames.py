"""The vehicle's frame tree (REP-105 names, REP-103 axes): one source for /tf_static and the URDF's joints.

    odom -> base_link                       moving: /tf every step, from the state (sim_node)
            base_link -> imu_link, gps_link  at the body origin (the sensors' frame ids)
            base_link -> rotor_0 .. rotor_3  at the rotor positions, axes as base_link's
            base_link -> camera_link         the camera's mount: position and ZYX angles
                         camera_link -> camera_optical   z forward, x right, y down

With several vehicles every frame of vehicle i but the world's is prefixed ``quad<i>/`` (its
namespace), as tf_prefix and robot_state_publisher's frame_prefix do, so the trees of a swarm
hang from the one ``odom`` side by side.
"""

from __future__ import annotations

from dataclasses import dataclass

from quad_msgs_bridge import contract
from quad_msgs_bridge.rotations import Quat, euler_to_quaternion, matrix_to_quaternion
from quad_msgs_bridge.vehicle import VehicleParams
from quad_sim.sensors.camera import BODY_TO_OPTICAL
from quad_sim.sensors.camera_config import CameraParams

Vec3 = tuple[float, float, float]

CAMERA_LINK = "camera_link"
IDENTITY: Quat = (0.0, 0.0, 0.0, 1.0)
# camera_link (x forward, FLU like the body) -> camera_optical (z forward, x right, y down).
OPTICAL_ROTATION: Quat = matrix_to_quaternion(BODY_TO_OPTICAL)


@dataclass(frozen=True)
class FixedFrame:
    """``child`` rigidly on ``parent``: the child's origin and axes in the parent (m; x, y, z, w)."""

    parent: str
    child: str
    translation: Vec3
    rotation: Quat


def frame_prefix(namespace: str) -> str:
    """``quad0/`` for vehicle quad0 of a swarm, "" for a lone vehicle (the contract's own names)."""
    return f"{namespace}/" if namespace else ""


def vehicle_frames(vehicle: VehicleParams, camera: CameraParams | None = None, *, prefix: str = "") -> list[FixedFrame]:
    """Every fixed frame of one vehicle, parents before children; the camera's only when it is on."""
    body = prefix + contract.BODY_FRAME
    frames = [
        FixedFrame(body, prefix + contract.IMU_FRAME, (0.0, 0.0, 0.0), IDENTITY),
        FixedFrame(body, prefix + contract.GPS_FRAME, (0.0, 0.0, 0.0), IDENTITY),
    ]
    for name, position in zip(vehicle.rotor_names, vehicle.rotor_positions.tolist(), strict=True):
        frames.append(FixedFrame(body, prefix + name, (position[0], position[1], position[2]), IDENTITY))
    if camera is not None and camera.enabled:
        link, optical = prefix + CAMERA_LINK, prefix + contract.CAMERA_FRAME
        frames.append(FixedFrame(body, link, camera.mount_position, euler_to_quaternion(*camera.mount_rpy)))
        frames.append(FixedFrame(link, optical, (0.0, 0.0, 0.0), OPTICAL_ROTATION))
    return frames
