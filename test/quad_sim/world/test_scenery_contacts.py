"""Scenery is part of the world's events: touching an object is a collision, starting inside one is refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quad_msgs_bridge.paths import resolve
from quad_msgs_bridge.vehicle import VehicleParams
from quad_sim.errors import SimConfigError
from quad_sim.physics.pybullet_backend import PyBulletBackend
from quad_sim.physics.scenery import Box, LandingPad, PlainGround, Pole, Scenery, distance_to, in_the_way, load_scenery
from quad_sim.state import RigidBodyState
from quad_sim.world.vehicle_events import EventKind, SceneryCollisionDetector

BOX = Box(size=(1.0, 2.0, 0.5), position=(4.0, 0.0, 0.0), yaw=math.radians(90.0), colour=(1.0, 0.0, 0.0))
POLE = Pole(radius=0.05, height=3.0, position=(0.0, 2.0, 0.0), colour=(1.0, 1.0, 0.0))
PAD = LandingPad(size=1.0, thickness=0.02, position=(-2.0, 0.0, 0.0), yaw=0.0)
WORLD = Scenery("test", PlainGround(), (BOX, POLE, PAD))


def test_distance_to_each_kind_of_object() -> None:
    # The box turned 90 deg: its 2 m side along world x, its 1 m side along y.
    assert distance_to(BOX, (4.0, 0.0, 0.25)) == 0.0  # inside
    assert distance_to(BOX, (5.0 + 0.3, 0.0, 0.25)) == pytest.approx(0.3)  # beyond the 2 m side
    assert distance_to(BOX, (4.0, 0.5 + 0.2, 0.25)) == pytest.approx(0.2)  # beyond the 1 m side
    assert distance_to(BOX, (4.0, 0.0, 0.5 + 1.0)) == pytest.approx(1.0)  # above
    assert distance_to(POLE, (0.0, 2.0 + 0.05 + 0.1, 1.0)) == pytest.approx(0.1)
    assert distance_to(POLE, (0.0, 2.0, 3.5)) == pytest.approx(0.5)
    assert distance_to(PAD, (-2.0, 0.0, 0.1)) == pytest.approx(0.08)


def test_the_first_object_in_the_way_is_named() -> None:
    assert in_the_way(WORLD, (4.0, 0.0, 0.6), radius=0.09) is None  # 10 cm above the box
    assert in_the_way(WORLD, (4.0, 0.0, 0.55), radius=0.09) == "box 0"
    assert in_the_way(WORLD, (0.0, 2.1, 1.0), radius=0.09) == "pole 1"
    assert in_the_way(WORLD, (0.0, 0.0, 1.0), radius=0.09) is None


def test_a_start_inside_an_object_is_refused(params: VehicleParams) -> None:
    from quad_sim.sensors.sensor_config import load_sensors
    from quad_sim.world.factory import WorldSpec, build_world

    sensors, aero = load_sensors(resolve("sensors", "ideal")), resolve("aero", "none")
    free = ((0.0, 0.0, 1.0),)
    build_world(WorldSpec(vehicle=params, positions=free, sensors=sensors, aero=aero, scenery=WORLD)).world.close()
    bad = WorldSpec(vehicle=params, positions=(*free, (0.0, 2.0, 1.0)), sensors=sensors, aero=aero, scenery=WORLD)
    match = r"^vehicle 1 would start inside the world's pole 1 \(test\) at \[0, 2, 1\] m"
    with pytest.raises(SimConfigError, match=match):
        build_world(bad)


def test_the_bundled_worlds_leave_the_usual_starts_free() -> None:
    board = load_scenery(resolve("worlds", "checkerboard"))
    for start in ((0.0, 0.0, 0.03), (0.0, 0.0, 1.0), (1.0, 0.0, 1.0), (0.0, 1.0, 1.0)):
        assert in_the_way(board, start, radius=0.09) is None, start


def test_a_vehicle_resting_on_a_box_touches_it_and_not_the_others(params: VehicleParams) -> None:
    rest = 0.5 * params.body_size[2]
    backend = PyBulletBackend(params, dt=0.001, positions=[(4.0, 0.0, 0.5 + rest + 0.01)], scenery=WORLD)
    try:
        assert backend.scenery_contacts() == []
        nothing = (np.zeros((1, 3)), np.zeros((1, 3)), np.zeros(3))  # no rotor loads: it drops
        for _ in range(300):  # it falls 1 cm and settles on the box
            backend.step([nothing])
        assert backend.scenery_contacts() == [(0, 0)]
        assert backend.contacts() == []  # not a vehicle-vehicle contact
    finally:
        backend.close()


def test_each_touch_is_one_latched_collision_and_a_pad_is_ground() -> None:
    detector = SceneryCollisionDetector(["quad0", "quad1"], ["box 0", "pole 1", "landing_pad 2"], ["landing_pad 2"])
    states = [RigidBodyState(np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]), np.array([0.6, 0.8, 0.0]), np.zeros(3))] * 2
    first = detector.update(2_000_000, [(1, 0), (0, 2)], states)
    assert [(i, e.kind) for i, e in first] == [(1, EventKind.COLLISION)]  # the pad is landed on, not hit
    assert first[0][1].message == "collision at 0.002 s: quad1 touched the world's box 0 at 1.00 m/s"
    assert detector.update(4_000_000, [(1, 0)], states) == []  # latched
    assert len(detector.update(6_000_000, [(1, 0), (0, 1)], states)) == 1  # another pair is new
    detector.reset()
    assert len(detector.update(8_000_000, [(1, 0)], states)) == 1
