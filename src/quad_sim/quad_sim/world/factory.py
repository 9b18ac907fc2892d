"""A World and its vehicles' optional sensors, built from one plain description: what sim_node builds.

ROS-free: sim_node reads its parameters into a WorldSpec and calls build_world, so the same
world (the same noise, bit for bit) can be built in a test or a campaign without a graph.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from quad_sim.errors import SimConfigError, SimError
from quad_sim.physics.aero_config import load_effects
from quad_sim.physics.backend import PhysicsBackend
from quad_sim.physics.factory import BackendKind, make_backend
from quad_sim.physics.scenery import EMPTY, CheckerboardGround, PlainGround, Scenery, in_the_way
from quad_sim.sensors.barometer import Barometer
from quad_sim.sensors.camera import DEFAULT_RENDERER, Renderer
from quad_sim.sensors.camera_config import check_camera_rate
from quad_sim.sensors.camera_sensor import CameraSensor
from quad_sim.sensors.gps import Gps
from quad_sim.sensors.imu import IdealNoise, NoiseModel, WhiteNoise
from quad_sim.sensors.imu_noise import ImuNoise
from quad_sim.sensors.sensor_config import ImuNoiseParams, SensorConfig

from .world import World

if TYPE_CHECKING:
    from quad_msgs_bridge.vehicle import VehicleParams

# Per vehicle: the IMU, GPS, barometer and wind each draw from their own stream, so
# switching one sensor on changes no other's noise.
STREAMS_PER_VEHICLE = 4

Position = tuple[float, float, float]

# The bare ground as an EGL camera sees it: 1 m squares in the colours TinyRenderer gives the plane.
EGL_GROUND = Scenery(
    "plane for egl",
    CheckerboardGround(size=200.0, square_size=1.0, colours=((0.95, 0.95, 0.95), (0.63, 0.72, 0.95))),
    (),
)


@dataclass(frozen=True, kw_only=True)
class WorldSpec:
    """Everything a world is built from, checked by the loaders that made its parts."""

    vehicle: VehicleParams
    positions: tuple[Position, ...]  # one per vehicle, m, world
    backend: BackendKind = BackendKind.PYBULLET
    physics_rate: float = 1000.0  # Hz
    sensor_rate: float = 500.0  # Hz
    sensors: SensorConfig
    aero: Path  # an aero file (config/aero/none.yaml for none)
    seed: int = 0
    initial_rotor_speed: float = 0.0  # rad/s; below the vehicle's idle speed means idle
    gyro_noise_std: float = 0.0  # rad/s, white, when the sensors file has no IMU noise
    accel_noise_std: float = 0.0  # m/s^2, likewise
    gui: bool = False
    scenery: Scenery = EMPTY  # the static world (config/worlds/); empty: the bare ground
    camera_renderer: Renderer = DEFAULT_RENDERER  # when the sensors file has a camera


@dataclass(frozen=True)
class BuiltWorld:
    world: World
    gps: tuple[Gps | None, ...]  # per vehicle, None when the sensors file has none
    barometers: tuple[Barometer | None, ...]
    # Per vehicle, None when the sensors file has no camera; one each, so each renders its own view.
    cameras: tuple[CameraSensor | None, ...]


def build_world(spec: WorldSpec) -> BuiltWorld:
    """The world of ``spec``; SimError (SimConfigError) naming what is wrong."""
    n = len(spec.positions)
    check_clear(spec)
    seeds = np.random.SeedSequence(spec.seed).spawn(STREAMS_PER_VEHICLE * n)
    streams = [seeds[i : i + STREAMS_PER_VEHICLE] for i in range(0, len(seeds), STREAMS_PER_VEHICLE)]
    noises = [_noise(spec, spec.sensors.imu, i, imu) for i, (imu, _, _, _) in enumerate(streams)]
    effects = [load_effects(spec.aero, spec.vehicle, np.random.default_rng(wind)) for *_, wind in streams]
    speed = None if spec.initial_rotor_speed < spec.vehicle.min_speed else spec.initial_rotor_speed
    backend = build_backend(spec)
    try:
        world = World(
            spec.vehicle,
            backend=backend,
            initial_positions=spec.positions,
            noise_models=noises,
            effects=effects,
            physics_rate=spec.physics_rate,
            sensor_rate=spec.sensor_rate,
            initial_rotor_speed=speed,
        )
    except BaseException:
        backend.close()
        raise
    try:
        gps, baro = _optional_sensors(spec, [(g, b) for _, g, b, _ in streams])
        cameras = _cameras(spec, backend, n)
    except BaseException:
        world.close()
        raise
    return BuiltWorld(world, gps, baro, cameras)


def build_backend(spec: WorldSpec, *, gui: bool | None = None) -> PhysicsBackend:
    """The engine with the ground, the scenery and the bodies of ``spec``, as build_world makes it.

    A camera's render worker (world/render_worker.py) builds its copy of the world here too, so
    whatever a world file adds is in both (``gui``: override the spec's, the worker has none).
    """
    return make_backend(
        spec.backend,
        spec.vehicle,
        dt=1.0 / spec.physics_rate,
        positions=_load_positions(spec),
        gui=spec.gui if gui is None else gui,
        scenery=spec.scenery,
        prepare=_check_camera(spec),
    )


def check_clear(spec: WorldSpec) -> None:
    """No vehicle starts inside a scenery object: SimConfigError naming the two (PyBullet would
    push the body out of it at the first step, or leave it stuck)."""
    body = spec.vehicle.body_size
    radius = 0.5 * math.sqrt(sum(v * v for v in body))  # the body box's bounding sphere
    for i, start in enumerate(_load_positions(spec)):
        hit = in_the_way(spec.scenery, start, radius)
        if hit is not None:
            who = "the vehicle" if len(spec.positions) == 1 else f"vehicle {i}"
            shown = ", ".join(f"{v:g}" for v in start)
            raise SimConfigError(
                f"{who} would start inside the world's {hit} ({spec.scenery.name}) at [{shown}] m: "
                "move it or the object"
            )


def _load_positions(spec: WorldSpec) -> list[Position]:
    """Where the bodies are loaded: at their start, on the ground at their resting height at least."""
    rest = 0.5 * spec.vehicle.body_size[2]
    return [(x, y, max(z, rest)) for x, y, z in spec.positions]


def _noise(spec: WorldSpec, imu: ImuNoiseParams, index: int, seed: np.random.SeedSequence) -> NoiseModel:
    gyro, accel = spec.gyro_noise_std, spec.accel_noise_std
    white = gyro > 0.0 or accel > 0.0
    if imu.enabled and white:
        raise SimError("gyro_noise_std/accel_noise_std and a sensors file with imu noise: choose one")
    if imu.enabled:
        return ImuNoise(imu, np.random.default_rng(seed))
    if not white:
        return IdealNoise()
    # Vehicle 0 draws the white noise a lone vehicle draws (from the seed itself); the others their own.
    rng = np.random.default_rng(spec.seed if index == 0 else seed)
    return WhiteNoise(gyro_std=gyro, accel_std=accel, rng=rng)


def _optional_sensors(
    spec: WorldSpec, seeds: list[tuple[np.random.SeedSequence, np.random.SeedSequence]]
) -> tuple[tuple[Gps | None, ...], tuple[Barometer | None, ...]]:
    sensors, period_ns = spec.sensors, round(1e9 / spec.sensor_rate)
    try:
        gps = tuple(
            Gps(sensors.gps, period_ns, np.random.default_rng(g)) if sensors.gps.enabled else None for g, _ in seeds
        )
        baro = tuple(
            Barometer(sensors.baro, period_ns, np.random.default_rng(b)) if sensors.baro.enabled else None
            for _, b in seeds
        )
    except SimError as exc:
        raise SimConfigError(f"{sensors.source}: {exc}") from None
    return gps, baro


def _check_camera(spec: WorldSpec) -> Callable[[int], object] | None:
    """Refuse a camera this world cannot have, before anything is built; the backend's prepare step.

    EGL draws only bodies made after its plugin is loaded, so the backend loads it (the
    returned callable) before the scenery and the vehicles.
    """
    camera, source = spec.sensors.camera, spec.sensors.source
    if not camera.enabled:
        return None
    try:
        check_camera_rate(camera.rate, spec.sensor_rate)
    except SimConfigError as exc:
        raise SimConfigError(f"{source}: {exc}") from None
    if spec.camera_renderer is Renderer.RAYCAST:
        return None  # the ray caster draws from the world file and the poses: any backend will do
    kind = getattr(spec.backend, "value", spec.backend)
    if kind != BackendKind.PYBULLET.value:
        raise SimConfigError(
            f"{source}: camera: only the pybullet backend renders with {spec.camera_renderer.value!r} "
            f"(got backend {kind!r}; 'raycast' renders on any)"
        )
    if spec.camera_renderer is not Renderer.EGL:
        return None
    from quad_sim.physics.pybullet_scenery import add_scenery
    from quad_sim.sensors.pybullet_camera import load_egl

    # EGL never draws the collision plane (made before it), where TinyRenderer draws it
    # checkered: without a visual ground an EGL camera over the bare ground would see only sky.
    # Visual only, so contact and every number of the flight stay the same.
    ground = EGL_GROUND if isinstance(spec.scenery.ground, PlainGround) else None

    def prepare(cid: int) -> None:
        load_egl(cid)
        if ground is not None:
            add_scenery(cid, ground)

    return prepare


def _cameras(spec: WorldSpec, backend: object, n: int) -> tuple[CameraSensor | None, ...]:
    if not spec.sensors.camera.enabled:
        return (None,) * n
    period_ns = round(1e9 / spec.sensor_rate)
    if spec.camera_renderer is Renderer.RAYCAST:
        from quad_sim.sensors.raycast import RaycastCamera
        from quad_sim.sensors.raycast_scene import scene_of

        scene = scene_of(spec.scenery, spec.vehicle)
        return tuple(CameraSensor(RaycastCamera(spec.sensors.camera, scene), period_ns) for _ in range(n))
    from quad_sim.physics.pybullet_backend import PyBulletBackend
    from quad_sim.sensors.pybullet_camera import PyBulletCamera

    assert isinstance(backend, PyBulletBackend)  # _check_camera refused every other
    return tuple(
        CameraSensor(PyBulletCamera(backend.client_id, spec.sensors.camera, renderer=spec.camera_renderer), period_ns)
        for _ in range(n)
    )
