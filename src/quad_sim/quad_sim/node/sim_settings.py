"""The simulator node's parameters as data: defaults, units, checks, and which may change live.

ROS-free, so the checks are tested without a graph. Start-up and live changes go
through the same check, so a value the node refuses at start-up is refused by
``param set`` too, with the same reason. Start-up-only parameters shape what the
node builds once (the world, the rates, the noise generator); changing them means
a new run.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from quad_sim.errors import SimConfigError, SimError
from quad_sim.physics.factory import BackendKind
from quad_sim.physics.scenery import load_scenery
from quad_sim.sensors.camera import DEFAULT_RENDERER, Renderer
from quad_sim.sensors.sensor_config import load_sensors
from quad_sim.world.factory import Position, WorldSpec
from quad_sim.world.formation import Formation, formation_positions
from quad_sim.world.vehicle_events import EventKind, EventLimits

if TYPE_CHECKING:
    from quad_msgs_bridge.vehicle import VehicleParams


class TimeoutPolicy(enum.Enum):
    """What the simulator does when no command for the current step arrives within lockstep_timeout."""

    STOP = "stop"  # end the run with exit code 3
    HOLD = "hold"  # fly on with the last valid command, free-running
    MOTORS_OFF = "motors_off"  # rotors to idle (the vehicle's min_speed), free-running


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SimConfigError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def positive(name: str, value: Any) -> float:
    number = _number(name, value)
    if not number > 0.0:
        raise SimConfigError(f"{name} must be > 0, got {value!r}")
    return number


def non_negative(name: str, value: Any) -> float:
    number = _number(name, value)
    if number < 0.0:
        raise SimConfigError(f"{name} must be >= 0, got {value!r}")
    return number


def policy(name: str, value: Any) -> TimeoutPolicy:
    try:
        return TimeoutPolicy(value)
    except ValueError:
        allowed = ", ".join(p.value for p in TimeoutPolicy)
        raise SimConfigError(f"{name}: unknown policy {value!r} (allowed: {allowed})") from None


def event_kinds(name: str, value: Any) -> frozenset[EventKind]:
    """A comma-separated list of event kinds; empty or "none" for none."""
    if not isinstance(value, str):
        raise SimConfigError(f"{name} must be a string such as 'crash,flip', got {value!r}")
    words = [w.strip() for w in value.split(",") if w.strip()]
    if words == ["none"]:
        return frozenset()
    kinds = set()
    for word in words:
        try:
            kinds.add(EventKind(word))
        except ValueError:
            allowed = ", ".join(k.value for k in EventKind)
            raise SimConfigError(f"{name}: unknown event {word!r} (allowed: {allowed}, or none)") from None
    return frozenset(kinds)


# Between two waits a writer must keep what it published: half the depth of 1000 leaves room for
# the re-sends of a long hold; the camera's 100 frames hold 500 steps up to 100 Hz.
MAX_READER_WINDOW = 500


@dataclass(frozen=True)
class Param:
    default: object
    description: str
    live: bool = False


PARAMETERS: dict[str, Param] = {
    "params_file": Param("", "vehicle parameter file; empty = the bundled Hummingbird"),
    "backend": Param("pybullet", "physics backend: pybullet or reference"),
    "lockstep": Param(True, "advance only when the command stamped with the current time has arrived"),
    "lockstep_timeout": Param(10.0, "wall s to wait for a command before on_timeout applies (lockstep)", live=True),
    "on_timeout": Param("stop", "after lockstep_timeout: stop (exit 3), hold (last command) or motors_off", live=True),
    "resend_period": Param(0.1, "wall s between re-sends of the current step while waiting (lockstep)", live=True),
    "physics_rate": Param(1000.0, "physics steps per sim second, Hz"),
    "sensor_rate": Param(500.0, "sensor messages (and control steps) per sim second, Hz"),
    "real_time_factor": Param(1.0, "sim seconds per wall second when free-running", live=True),
    "initial_position": Param([0.0, 0.0, 0.0], "[x, y, z] m of the body origin in odom; z = 0 rests on the ground"),
    "initial_positions": Param(
        [0.0],
        "[x0, y0, z0, x1, ...] m: each vehicle's own start (3 numbers a vehicle); [0.0] = initial_position "
        "and the formation",
    ),
    "initial_rotor_speed": Param(0.0, "rad/s of every rotor at t = 0; below the idle speed means idle"),
    "wait_for_subscribers": Param(0, "before the first step, wait until odom has this many subscribers"),
    "startup_timeout": Param(30.0, "wall s to wait for wait_for_subscribers before giving up (exit 5)"),
    "discovery_settle": Param(
        3.0, "lockstep: at most this many wall s before the first step for discovery of running readers; 0 = none"
    ),
    "reader_window": Param(
        250, "lockstep: steps between waits for reliable readers outside the process to acknowledge; 0 = never"
    ),
    "reader_timeout": Param(2.0, "wall s a reader outside may take to acknowledge before it is no longer waited for"),
    "duration": Param(0.0, "sim seconds to run, then exit 0; 0 runs until stopped"),
    "gui": Param(False, "open the PyBullet GUI (needs a display)"),
    "seed": Param(0, "seed of the sensor noise generator"),
    "aero": Param("none", "aerodynamics and wind: a name in config/aero/ (none, outdoor) or a path"),
    "world": Param("empty", "static scenery: a name in config/worlds/ (empty, checkerboard, fiducials) or a path"),
    "sensors": Param("ideal", "sensor suite: a name in config/sensors/ (ideal, adis16448, camera) or a path"),
    "camera_renderer": Param(
        DEFAULT_RENDERER.value,
        "renderer of the suite's camera: raycast (numpy, on any backend: TinyRenderer's pixels but for a few on "
        "edges, several times faster), tiny (PyBullet's CPU TinyRenderer, the reference) or egl (OpenGL via libEGL)",
    ),
    "camera_workers": Param(
        0,
        "processes that render the camera while the physics steps (0: on the physics client, each frame "
        "published on its own step; W: frames published a fixed number of steps later, world/cameras.py)",
    ),
    "gyro_noise_std": Param(0.0, "white gyro noise, rad/s per sample (0 = ideal)"),
    "accel_noise_std": Param(0.0, "white accelerometer noise, m/s^2 per sample (0 = ideal)"),
    "crash_speed": Param(2.0, "m/s: ground contact faster than this is a crash event", live=True),
    "flip_tilt": Param(90.0, "deg: a tilt beyond this is a flip event", live=True),
    "end_on": Param(
        "crash,flip,collision", "events that end the run with exit code 4: crash, flip, collision, or none", live=True
    ),
    "vehicles": Param(1, "vehicles in the world; more than one puts vehicle i's topics under quad<i>/"),
    "formation": Param("line", "start formation of several vehicles around initial_position: line or grid"),
    "spacing": Param(1.0, "m between neighbouring vehicles of the formation"),
}


@dataclass(frozen=True)
class LiveSettings:
    """The parameters that may change while the simulator runs, checked, in SI units."""

    lockstep_timeout: float  # wall s
    on_timeout: TimeoutPolicy
    resend_period: float  # wall s
    real_time_factor: float
    limits: EventLimits  # crash speed m/s, flip tilt rad
    end_on: frozenset[EventKind]

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> LiveSettings:
        """From parameter values by name (every live parameter must be present)."""
        return cls(
            lockstep_timeout=positive("lockstep_timeout", values["lockstep_timeout"]),
            on_timeout=policy("on_timeout", values["on_timeout"]),
            resend_period=positive("resend_period", values["resend_period"]),
            real_time_factor=positive("real_time_factor", values["real_time_factor"]),
            limits=_limits(values["crash_speed"], values["flip_tilt"]),
            end_on=event_kinds("end_on", values["end_on"]),
        )

    def values(self) -> dict[str, Any]:
        """Back to parameter values by name (the inverse of from_values)."""
        return {
            "lockstep_timeout": self.lockstep_timeout,
            "on_timeout": self.on_timeout.value,
            "resend_period": self.resend_period,
            "real_time_factor": self.real_time_factor,
            "crash_speed": self.limits.crash_speed,
            "flip_tilt": math.degrees(self.limits.flip_tilt),
            "end_on": ",".join(sorted(k.value for k in self.end_on)) or "none",
        }

    def with_changes(self, changes: Mapping[str, Any]) -> LiveSettings:
        """A copy with ``changes`` applied; SimConfigError with the reason when one is refused.

        Names that are not the simulator's own (use_sim_time and the like) pass through.
        """
        own = {k: v for k, v in changes.items() if k in PARAMETERS}
        for name in own:
            if not PARAMETERS[name].live:
                raise SimConfigError(f"{name} is read at start-up only; start a new run to change it")
        if not own:
            return self
        return LiveSettings.from_values({**self.values(), **own})


def _limits(crash_speed: Any, flip_tilt_deg: Any) -> EventLimits:
    speed = positive("crash_speed", crash_speed)
    tilt = _number("flip_tilt", flip_tilt_deg)
    if not 0.0 < tilt <= 180.0:
        raise SimConfigError(f"flip_tilt must be in (0, 180] deg, got {flip_tilt_deg!r}")
    return EventLimits(crash_speed=speed, flip_tilt=math.radians(tilt))


def reader_window(value: Any) -> int:
    """Steps between acknowledgement waits: a whole number, and well under the writers' depth."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise SimConfigError(f"reader_window must be a whole number of steps >= 0, got {value!r}")
    if value > MAX_READER_WINDOW:
        raise SimConfigError(
            f"reader_window must be at most {MAX_READER_WINDOW} steps (half the writers' depth), got {value!r}"
        )
    return value


def window_for_camera(window: int, *, sensor_rate: float, camera_rate: float | None, camera_depth: int) -> int:
    """The window of steps that fits a camera's writer history: at most half its depth of frames between waits."""
    if not window or camera_rate is None:
        return window
    return max(1, min(window, int(camera_depth / 2 * sensor_rate / camera_rate)))


def choice(name: str, value: object, allowed: list[str]) -> str:
    if str(value) not in allowed:
        raise SimError(f"{name}: unknown {value!r} (allowed: {', '.join(allowed)})")
    return str(value)


def start_positions(values: Mapping[str, Any]) -> tuple[Position, ...]:
    """Vehicle i at initial_position plus its place in the formation (vehicle 0 at initial_position),
    or at its own place in initial_positions when that is given."""
    position = [float(v) for v in values["initial_position"]]
    if len(position) != 3:
        raise SimError(f"initial_position: expected [x, y, z] in m, got {position}")
    n = values["vehicles"]
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise SimError(f"vehicles must be an integer >= 1, got {n!r}")
    own = [float(v) for v in values.get("initial_positions", [0.0])]
    if own != [0.0]:
        if len(own) != 3 * n or not all(math.isfinite(v) for v in own):
            raise SimError(f"initial_positions: expected {3 * n} finite numbers (x, y, z of {n} vehicles), got {own}")
        if any(own[3 * i + 2] < 0.0 for i in range(n)):
            raise SimError(f"initial_positions: a vehicle starts below the ground (z < 0): {own}")
        return tuple((own[3 * i], own[3 * i + 1], own[3 * i + 2]) for i in range(n))
    spacing = positive("spacing", values["spacing"])
    kind = Formation(choice("formation", values["formation"], [f.value for f in Formation]))
    offsets = formation_positions(n, kind, spacing, z=0.0)
    return tuple((position[0] + dx, position[1] + dy, position[2]) for dx, dy, _ in offsets)


def world_spec(values: Mapping[str, Any], vehicle: VehicleParams, *, resolve: Callable[[str, str], Path]) -> WorldSpec:
    """The world the start-up parameters describe (``resolve(kind, name)`` finds a config file)."""
    physics_rate = positive("physics_rate", values["physics_rate"])
    sensor_rate = positive("sensor_rate", values["sensor_rate"])
    positions = start_positions(values)
    sensors = load_sensors(resolve("sensors", str(values["sensors"])))
    return WorldSpec(
        vehicle=vehicle,
        positions=positions,
        backend=BackendKind(choice("backend", values["backend"], [k.value for k in BackendKind])),
        physics_rate=physics_rate,
        sensor_rate=sensor_rate,
        sensors=sensors,
        aero=resolve("aero", str(values["aero"])),
        scenery=load_scenery(resolve("worlds", str(values["world"]))),
        seed=int(values["seed"]),
        initial_rotor_speed=float(values["initial_rotor_speed"]),
        gyro_noise_std=non_negative("gyro_noise_std", values["gyro_noise_std"]),
        accel_noise_std=non_negative("accel_noise_std", values["accel_noise_std"]),
        gui=bool(values["gui"]),
        camera_renderer=Renderer(choice("camera_renderer", values["camera_renderer"], [r.value for r in Renderer])),
    )
