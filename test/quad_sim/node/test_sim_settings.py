"""The simulator's parameters as data: defaults valid, one check for start-up and live changes."""

from __future__ import annotations

import math

import pytest

from quad_msgs_bridge.errors import ConfigError
from quad_msgs_bridge.paths import default_vehicle, resolve
from quad_msgs_bridge.vehicle import load_vehicle
from quad_sim.errors import SimConfigError, SimError
from quad_sim.node.sim_settings import PARAMETERS, LiveSettings, TimeoutPolicy, event_kinds, world_spec
from quad_sim.sensors.camera import Renderer
from quad_sim.world.vehicle_events import EventKind


def defaults() -> LiveSettings:
    return LiveSettings.from_values({n: p.default for n, p in PARAMETERS.items() if p.live})


def test_the_defaults_are_valid_and_documented() -> None:
    s = defaults()
    assert s.on_timeout is TimeoutPolicy.STOP
    assert s.end_on == {EventKind.CRASH, EventKind.FLIP, EventKind.COLLISION}
    assert math.isclose(s.limits.flip_tilt, math.pi / 2)
    assert all(p.description for p in PARAMETERS.values())


def test_values_round_trip() -> None:
    s = defaults()
    assert LiveSettings.from_values(s.values()) == s
    changed = s.with_changes({"end_on": "none", "flip_tilt": 120.0, "on_timeout": "hold"})
    assert LiveSettings.from_values(changed.values()) == changed


def test_foreign_parameters_pass_through() -> None:
    s = defaults()
    assert s.with_changes({"use_sim_time": True}) is s


def test_start_up_parameters_are_refused_live() -> None:
    with pytest.raises(SimConfigError, match=r"physics_rate is read at start-up only; start a new run"):
        defaults().with_changes({"physics_rate": 2000.0})


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"lockstep_timeout": -1.0}, r"lockstep_timeout must be > 0, got -1.0"),
        ({"resend_period": math.nan}, r"resend_period must be a finite number, got nan"),
        ({"real_time_factor": True}, r"real_time_factor must be a finite number, got True"),
        ({"crash_speed": 0.0}, r"crash_speed must be > 0"),
        ({"flip_tilt": -5.0}, r"flip_tilt must be in \(0, 180\] deg, got -5.0"),
        ({"on_timeout": "explode"}, r"on_timeout: unknown policy 'explode' \(allowed: stop, hold, motors_off\)"),
        ({"end_on": 3}, r"end_on must be a string such as 'crash,flip', got 3"),
    ],
)
def test_a_bad_value_names_the_parameter_and_the_range(changes: dict[str, object], match: str) -> None:
    with pytest.raises(SimConfigError, match=match):
        defaults().with_changes(changes)


@pytest.mark.parametrize(
    ("text", "kinds"),
    [
        ("crash,flip", {EventKind.CRASH, EventKind.FLIP}),
        (" flip ", {EventKind.FLIP}),
        ("", set()),
        ("none", set()),
    ],
)
def test_event_kinds(text: str, kinds: set[EventKind]) -> None:
    assert event_kinds("end_on", text) == kinds


def test_an_unknown_event_kind() -> None:
    with pytest.raises(
        SimConfigError, match=r"end_on: unknown event 'landing' \(allowed: crash, flip, collision, or none\)"
    ):
        event_kinds("end_on", "crash,landing")


def start_up(**changes: object) -> dict[str, object]:
    return {n: p.default for n, p in PARAMETERS.items()} | changes


def test_the_world_parameter_picks_a_world_file_and_defaults_to_the_bare_ground() -> None:
    vehicle = load_vehicle(default_vehicle())
    assert world_spec(start_up(), vehicle, resolve=resolve).scenery.empty
    spec = world_spec(start_up(world="checkerboard"), vehicle, resolve=resolve)
    assert spec.scenery.name == "checkerboard" and spec.scenery.objects
    with pytest.raises(ConfigError, match=r"no world named 'moon' \(available: checkerboard, empty, fiducials\)"):
        world_spec(start_up(world="moon"), vehicle, resolve=resolve)


def test_the_camera_renderer_parameter_defaults_to_raycast_and_names_the_choices() -> None:
    vehicle = load_vehicle(default_vehicle())
    assert world_spec(start_up(), vehicle, resolve=resolve).camera_renderer is Renderer.RAYCAST
    assert world_spec(start_up(camera_renderer="tiny"), vehicle, resolve=resolve).camera_renderer is Renderer.TINY
    assert world_spec(start_up(camera_renderer="egl"), vehicle, resolve=resolve).camera_renderer is Renderer.EGL
    raycast = world_spec(start_up(camera_renderer="raycast"), vehicle, resolve=resolve)
    assert raycast.camera_renderer is Renderer.RAYCAST
    with pytest.raises(SimError, match=r"camera_renderer.*'vulkan'.*tiny, egl, raycast"):
        world_spec(start_up(camera_renderer="vulkan"), vehicle, resolve=resolve)
