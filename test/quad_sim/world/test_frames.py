"""The frame tree: /tf_static and the URDF's joints come from it, so it must be the simulator's geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from quad_msgs_bridge.rotations import euler_to_matrix, matrix_to_quaternion
from quad_msgs_bridge.vehicle import VehicleParams
from quad_sim.sensors.camera import mount_rotation, optical_pose
from quad_sim.sensors.camera_config import CameraParams
from quad_sim.state import rotation_matrix
from quad_sim.world.frames import OPTICAL_ROTATION, frame_prefix, vehicle_frames


def _matrix(q: tuple[float, float, float, float]) -> np.ndarray:
    return rotation_matrix(np.asarray(q, dtype=float))


def test_optical_rotation_is_rep103s() -> None:
    # z forward (camera_link's x), x right (its -y), y down (its -z).
    r = _matrix(OPTICAL_ROTATION)
    assert r[:, 2] == pytest.approx([1, 0, 0]) and r[:, 0] == pytest.approx([0, -1, 0])
    assert r[:, 1] == pytest.approx([0, 0, -1])


def test_camera_frames_compose_to_the_simulators_optical_pose(params: VehicleParams) -> None:
    camera = CameraParams(enabled=True, mount_position=(0.08, -0.01, -0.02), mount_rpy=(0.05, 0.4, 0.1))
    frames = {f.child: f for f in vehicle_frames(params, camera)}
    link, optical = frames["camera_link"], frames["camera_optical"]
    assert (link.parent, optical.parent) == ("base_link", "camera_link")
    base_r_optical = _matrix(link.rotation) @ _matrix(optical.rotation)
    assert base_r_optical == pytest.approx(mount_rotation(camera), abs=1e-12)
    # A vehicle somewhere, tilted: odom -> base_link -> camera_link -> camera_optical.
    position, orientation = np.array([1.0, -2.0, 3.0]), np.array([0.1, -0.2, 0.3, 0.9])
    orientation /= np.linalg.norm(orientation)
    world_r_base = _matrix(tuple(orientation))
    origin = position + world_r_base @ (np.asarray(link.translation) + _matrix(link.rotation) @ optical.translation)
    want = optical_pose(position, orientation, camera)
    assert origin == pytest.approx(want.position, abs=1e-12)
    assert world_r_base @ base_r_optical == pytest.approx(want.rotation, abs=1e-12)


def test_rotors_and_sensors_hang_from_base_link(params: VehicleParams) -> None:
    frames = vehicle_frames(params)
    assert [f.child for f in frames] == ["imu_link", "gps_link", *params.rotor_names]
    assert all(f.parent == "base_link" for f in frames)
    for frame, pos in zip(frames[2:], params.rotor_positions, strict=True):
        assert frame.translation == pytest.approx(pos) and frame.rotation == (0.0, 0.0, 0.0, 1.0)
    assert vehicle_frames(params, CameraParams(enabled=False)) == frames  # a camera that is off has no frame


def test_a_swarm_prefixes_every_frame_but_the_world(params: VehicleParams) -> None:
    assert frame_prefix("") == "" and frame_prefix("quad2") == "quad2/"
    frames = vehicle_frames(params, CameraParams(enabled=True), prefix="quad2/")
    assert all(f.parent.startswith("quad2/") and f.child.startswith("quad2/") for f in frames)


angles = st.floats(min_value=-math.pi, max_value=math.pi, allow_nan=False)


@given(angles, st.floats(min_value=-1.5, max_value=1.5), angles)
def test_matrix_to_quaternion_round_trips(roll: float, pitch: float, yaw: float) -> None:
    r = euler_to_matrix(roll, pitch, yaw)
    q = matrix_to_quaternion(r)
    assert math.isclose(sum(c * c for c in q), 1.0, rel_tol=1e-12) and q[3] >= 0.0
    assert _matrix(q) == pytest.approx(r, abs=1e-12)


@pytest.mark.parametrize("r", [np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0])])
def test_matrix_to_quaternion_half_turns(r: np.ndarray) -> None:
    assert _matrix(matrix_to_quaternion(r)) == pytest.approx(r, abs=1e-12)
