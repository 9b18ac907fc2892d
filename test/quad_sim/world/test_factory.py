"""build_world: the world sim_node flies, from a plain WorldSpec, without ROS."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from quad_msgs_bridge.paths import resolve
from quad_msgs_bridge.vehicle import VehicleParams
from quad_sim.errors import SimConfigError, SimError
from quad_sim.physics.factory import BackendKind
from quad_sim.physics.scenery import load_scenery
from quad_sim.sensors.camera import Renderer
from quad_sim.sensors.pybullet_camera import egl_available
from quad_sim.sensors.sensor_config import SensorConfig, load_sensors
from quad_sim.world.factory import BuiltWorld, WorldSpec, build_world

POSITIONS = ((0.0, 0.0, 1.0), (2.0, 0.0, 1.0))


def spec(params: VehicleParams, **options: object) -> WorldSpec:
    base: dict[str, object] = {
        "vehicle": params,
        "positions": ((0.0, 0.0, 1.0),),
        "sensors": load_sensors(resolve("sensors", "ideal")),
        "aero": resolve("aero", "none"),
        "initial_rotor_speed": params.hover_speed,
    }
    return WorldSpec(**(base | options))  # type: ignore[arg-type]


def fly(built: BuiltWorld, steps: int) -> list[np.ndarray]:
    hover = [[built.world.params.hover_speed] * 4] * built.world.n
    try:
        for _ in range(steps):
            frames = built.world.step(hover)
        return [f.imu.angular_velocity for f in frames]
    finally:
        built.world.close()


def test_the_same_spec_builds_the_same_noisy_world(params: VehicleParams) -> None:
    noisy = spec(params, sensors=load_sensors(resolve("sensors", "adis16448")), seed=7)
    a, b = fly(build_world(noisy), 20), fly(build_world(noisy), 20)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    c = fly(build_world(spec(params, sensors=noisy.sensors, seed=8)), 20)
    assert not np.array_equal(a[0], c[0])  # the seed is the noise


@pytest.mark.parametrize("backend", list(BackendKind), ids=lambda k: k.value)
def test_one_vehicle_per_position_on_either_backend(params: VehicleParams, backend: BackendKind) -> None:
    built = build_world(spec(params, backend=backend, positions=((0.0, 0.0, 1.0), (2.0, 0.0, 1.0))))
    assert built.world.n == 2 and built.gps == (None, None) and built.barometers == (None, None)
    assert len(fly(built, 5)) == 2


def test_a_sensors_file_with_gps_and_barometer_gives_each_vehicle_its_own(params: VehicleParams) -> None:
    built = build_world(
        spec(
            params, sensors=load_sensors(resolve("sensors", "adis16448")), positions=((0.0, 0.0, 1.0), (2.0, 0.0, 1.0))
        )
    )
    try:
        assert all(g is not None for g in built.gps) and all(b is not None for b in built.barometers)
        assert built.gps[0] is not built.gps[1]
    finally:
        built.world.close()


def test_white_noise_and_a_noisy_imu_file_are_refused_together(params: VehicleParams) -> None:
    with pytest.raises(SimError, match="gyro_noise_std/accel_noise_std and a sensors file with imu noise"):
        build_world(spec(params, sensors=load_sensors(resolve("sensors", "adis16448")), gyro_noise_std=0.01))


def _camera_suite(tmp_path: Path, **camera: object) -> SensorConfig:
    """The camera suite with some of its camera's fields replaced."""
    data = yaml.safe_load(resolve("sensors", "camera").read_text())
    data["camera"].update(camera)
    path = tmp_path / "camera.yaml"
    path.write_text(yaml.safe_dump(data))
    return load_sensors(path)


def test_a_camera_suite_gives_each_vehicle_its_own_camera_rendering_its_own_view(params: VehicleParams) -> None:
    sensors = load_sensors(resolve("sensors", "camera"))
    built = build_world(
        spec(params, sensors=sensors, scenery=load_scenery(resolve("worlds", "checkerboard")), positions=POSITIONS)
    )
    try:
        a, b = built.cameras
        assert a is not None and b is not None and a is not b
        assert a.source.renderer is Renderer.RAYCAST and a.schedule.period_ns == 2_000_000
        states = built.world.states
        views = [c.sample(0, s.position, s.orientation).rgb for c, s in zip((a, b), states, strict=True)]
        assert views[0].shape == (240, 320, 3) and not np.array_equal(views[0], views[1])
    finally:
        built.world.close()


def test_without_a_camera_section_there_is_no_camera(params: VehicleParams) -> None:
    built = build_world(spec(params, positions=POSITIONS))
    try:
        assert built.cameras == (None, None)
    finally:
        built.world.close()


def test_a_pybullet_camera_on_the_reference_backend_is_refused(params: VehicleParams) -> None:
    sensors = load_sensors(resolve("sensors", "camera"))
    with pytest.raises(
        SimConfigError,
        match=r"camera.yaml: camera: only the pybullet backend renders with 'tiny' \(got backend 'reference'; "
        r"'raycast' renders on any\)",
    ):
        build_world(spec(params, sensors=sensors, backend=BackendKind.REFERENCE, camera_renderer=Renderer.TINY))


def test_the_raycast_camera_renders_on_any_backend(params: VehicleParams) -> None:
    """It draws from the world file and the poses, so the reference backend's world has a camera too."""
    sensors = load_sensors(resolve("sensors", "camera"))
    built = build_world(spec(params, sensors=sensors, backend=BackendKind.REFERENCE))  # raycast: the default
    try:
        camera = built.cameras[0]
        assert camera is not None and camera.source.renderer is Renderer.RAYCAST
        frame = camera.sample(0, (0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))
        assert frame.rgb.shape == (240, 320, 3) and np.isfinite(frame.depth).any()
    finally:
        built.world.close()


def test_a_camera_faster_than_the_sensor_steps_is_refused_naming_the_file_and_the_key(
    params: VehicleParams, tmp_path: Path
) -> None:
    sensors = _camera_suite(tmp_path, rate={"value": 600.0, "unit": "Hz"})
    with pytest.raises(
        SimConfigError, match=r"camera.yaml: camera.rate = 600 Hz is out of range .* sensor rate 500 Hz"
    ):
        build_world(spec(params, sensors=sensors))
    build_world(spec(params, sensors=sensors, sensor_rate=1000.0, physics_rate=1000.0)).world.close()  # fits there


@pytest.mark.skipif(not egl_available(), reason="no EGL here")
def test_an_egl_camera_draws_the_scenery_and_the_vehicles(params: VehicleParams) -> None:
    sensors = load_sensors(resolve("sensors", "camera"))
    board = load_scenery(resolve("worlds", "checkerboard"))
    frames = []
    for renderer in (Renderer.TINY, Renderer.EGL):
        built = build_world(spec(params, sensors=sensors, scenery=board, camera_renderer=renderer))
        try:
            camera, state = built.cameras[0], built.world.states[0]
            assert camera is not None and camera.source.renderer is renderer
            frames.append(camera.sample(0, state.position, state.orientation))
        finally:
            built.world.close()
    tiny, egl = frames
    # Half a pixel apart and filtered differently, but the same scene: the same depth almost everywhere.
    both = np.isfinite(tiny.depth) & np.isfinite(egl.depth)
    assert both.mean() > 0.8
    assert np.median(np.abs(tiny.depth[both] - egl.depth[both]) / tiny.depth[both]) < 0.01
    assert egl.rgb.std() > 30  # the checkerboard, not a blank image


@pytest.mark.skipif(not egl_available(), reason="no EGL here")
def test_an_egl_camera_over_the_bare_ground_sees_the_ground_and_the_flight_is_unchanged(params: VehicleParams) -> None:
    sensors = load_sensors(resolve("sensors", "camera"))
    ideal = load_sensors(resolve("sensors", "ideal"))
    built = build_world(spec(params, sensors=sensors, camera_renderer=Renderer.EGL))
    try:
        camera, state = built.cameras[0], built.world.states[0]
        assert camera is not None
        depth = camera.sample(0, state.position, state.orientation).depth
        assert np.isfinite(depth).mean() > 0.5  # the ground, not only sky
    finally:
        built.world.close()

    # Visual only: a drop onto the ground and the rest on it are the same as without a camera, bit for bit.
    def drop(built: BuiltWorld) -> np.ndarray:
        try:
            idle = [[0.0] * 4]
            return np.array([built.world.step(idle)[0].odometry.position for _ in range(150)])
        finally:
            built.world.close()

    low = ((0.0, 0.0, 0.2),)
    with_camera = drop(build_world(spec(params, sensors=sensors, camera_renderer=Renderer.EGL, positions=low)))
    without = drop(build_world(spec(params, sensors=ideal, positions=low)))
    assert with_camera[-1, 2] < 0.1  # it landed
    np.testing.assert_array_equal(with_camera, without)
