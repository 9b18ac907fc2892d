"""Scenarios as data: initial state, duration and piecewise-constant setpoints on sim time.

File format (config/scenarios/*.yaml), quantities as in the vehicle file::

    name: paper
    initial_state:
      position: {value: [0.0, 0.0, 1.0], unit: m}
      rotor_speed: hover          # or idle (minimum thrust speed), or {value: 3900, unit: RPM}
    duration: {value: 6.0, unit: s}
    setpoints:                    # all four channels; each a list of segments
      altitude:
        - {from: {value: 0.0, unit: s}, value: {value: 1.5, unit: m}}
      roll:
        - {from: {value: 0.0, unit: s}, value: {value: 0.0, unit: deg}}
        - {from: {value: 1.0, unit: s}, value: {value: 10.0, unit: deg}}
      pitch: [...]
      yaw: [...]
    end_on: [crash, flip]         # optional: the events that end the run (default all three:
                                  # crash, flip, collision; [] for none)

A segment holds its value from its ``from`` time until the next segment's; the first
segment starts at 0 s and the times strictly increase.

A mission scenario has a ``trajectory:`` section instead of ``setpoints:`` (a position
reference for the position loop, trajectory_spec.py has its form), an optional ``tracking:``
section, and may leave ``duration`` out when its trajectory has a length of its own (waypoints).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from quad_msgs_bridge import contract
from quad_msgs_bridge.errors import ConfigError, excerpt
from quad_msgs_bridge.paths import resolve
from quad_msgs_bridge.units import quantity, read_yaml
from quad_msgs_bridge.vehicle import VehicleParams

from .controller import Setpoint
from .errors import ControllerError
from .gains import check_mapping
from .reference import Reference
from .trajectory_spec import Tracking, reference_from_mapping, tracking_from_mapping

CHANNELS: dict[str, str] = {"altitude": "length", "roll": "angle", "pitch": "angle", "yaw": "angle"}
_TOP_KEYS = ("name", "initial_state", "duration", "setpoints")
_MISSION_KEYS = ("name", "initial_state", "duration", "trajectory", "tracking")
_ROTOR_SPEED_WORDS = ("hover", "idle")
_END_EVENTS = (contract.EVENT_CRASH, contract.EVENT_FLIP, contract.EVENT_COLLISION)


@dataclass(frozen=True)
class Segment:
    start: float  # s
    value: float  # SI (m or rad)


@dataclass(frozen=True)
class Scenario:
    name: str
    initial_position: tuple[float, float, float]  # m, world ENU
    rotor_speed: str | float  # "hover", "idle" or rad/s
    duration: float  # s
    altitude: tuple[Segment, ...] = ()
    roll: tuple[Segment, ...] = ()
    pitch: tuple[Segment, ...] = ()
    yaw: tuple[Segment, ...] = ()
    end_on: tuple[str, ...] = _END_EVENTS
    # A mission: the position reference the position loop follows (no setpoints then), and its scoring.
    reference: Reference | None = field(default=None, compare=False)
    tracking: Tracking | None = None
    source: str = field(default="<memory>", compare=False)

    @property
    def is_mission(self) -> bool:
        """Flown by the position loop on a trajectory, rather than on altitude and attitude setpoints."""
        return self.reference is not None

    def initial_rotor_speed(self, params: VehicleParams) -> float:
        """rad/s of every rotor at t = 0."""
        if self.rotor_speed == "hover":
            return params.hover_speed
        if self.rotor_speed == "idle":
            return params.min_speed
        speed = float(self.rotor_speed)
        if not params.min_speed <= speed <= params.max_speed:
            raise ConfigError(
                f"{self.source}: initial_state.rotor_speed {speed:.1f} rad/s is outside the vehicle's "
                f"range [{params.min_speed:.1f}, {params.max_speed:.1f}] rad/s"
            )
        return speed

    def setpoint_at(self, t: float) -> Setpoint:
        """The setpoint in force at sim time t (s); after the last segment its value holds."""
        if self.is_mission:
            raise ControllerError(f"{self.name}: a mission scenario has a trajectory, not setpoints")
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t) or t < 0.0:
            raise ControllerError(f"scenario time must be a finite number >= 0 s, got {excerpt(t)}")
        return Setpoint(z=_at(self.altitude, t), roll=_at(self.roll, t), pitch=_at(self.pitch, t), yaw=_at(self.yaw, t))

    def held_over(self, t: float) -> tuple[float, float]:
        """[start, end) in s around sim time t over which no channel's setpoint changes (end inf after the last)."""
        start, end = 0.0, math.inf
        for segments in (self.altitude, self.roll, self.pitch, self.yaw):
            for seg in segments:
                if seg.start <= t:
                    start = max(start, seg.start)
                else:
                    end = min(end, seg.start)
                    break
        return start, end


def _at(segments: tuple[Segment, ...], t: float) -> float:
    value = segments[0].value
    for seg in segments:
        if seg.start > t:
            break
        value = seg.value
    return value


def scenario_path(name_or_path: str) -> Path:
    """``paper`` -> config/scenarios/paper.yaml; a path is used as it is."""
    return resolve("scenarios", name_or_path)


def load_scenario(path: str | Path) -> Scenario:
    """Read, convert and validate a scenario file; raise ConfigError naming file and key."""
    data = read_yaml(path, "scenario")
    return scenario_from_mapping(data, source=str(path))


def _single(node: Any, dimension: str, where: str) -> float:
    value = quantity(node, dimension, where=where)
    if isinstance(value, list):
        raise ConfigError(f"{where}: expected a single number")
    return value


def scenario_from_mapping(data: Any, *, source: str = "<memory>") -> Scenario:
    end_on: tuple[str, ...] = _END_EVENTS
    if isinstance(data, Mapping) and "end_on" in data:  # the one optional key
        end_on = _end_on(data["end_on"], f"{source}: end_on")
        data = {k: v for k, v in data.items() if k != "end_on"}
    mission = isinstance(data, Mapping) and "trajectory" in data
    if mission:
        check_mapping(data, _MISSION_KEYS, source, required=("name", "initial_state", "trajectory"))
    else:
        check_mapping(data, _TOP_KEYS, source)
    if not isinstance(data["name"], str) or not data["name"]:
        raise ConfigError(f"{source}: name: expected a non-empty string, got {excerpt(data['name'])}")

    init = data["initial_state"]
    check_mapping(init, ("position", "rotor_speed"), f"{source}: initial_state")
    position = quantity(init["position"], "length", where=f"{source}: initial_state.position")
    if not isinstance(position, list) or len(position) != 3:
        raise ConfigError(f"{source}: initial_state.position: expected three lengths [x, y, z]")
    if position[2] < 0.0:
        raise ConfigError(f"{source}: initial_state.position: z must be >= 0 m (the ground), got {position[2]}")
    speed_node = init["rotor_speed"]
    rotor_speed: str | float
    if isinstance(speed_node, str):
        if speed_node not in _ROTOR_SPEED_WORDS:
            raise ConfigError(
                f"{source}: initial_state.rotor_speed: expected hover, idle or {{value, unit}}, "
                f"got {excerpt(speed_node)}"
            )
        rotor_speed = speed_node
    else:
        rotor_speed = _single(speed_node, "angular_rate", f"{source}: initial_state.rotor_speed")
        if rotor_speed < 0.0:
            raise ConfigError(f"{source}: initial_state.rotor_speed: must be >= 0, got {rotor_speed}")

    duration: float | None = None
    if "duration" in data:
        duration = _single(data["duration"], "time", f"{source}: duration")
        if not duration > 0.0:
            raise ConfigError(f"{source}: duration: must be > 0 s, got {duration}")
    if mission:
        base = Path(source).parent if source != "<memory>" else None
        reference = reference_from_mapping(
            data["trajectory"], where=f"{source}: trajectory", duration=duration, base=base
        )
        return Scenario(
            name=data["name"],
            initial_position=(position[0], position[1], position[2]),
            rotor_speed=rotor_speed,
            duration=duration if duration is not None else reference.duration,
            end_on=end_on,
            reference=reference,
            tracking=tracking_from_mapping(data.get("tracking"), where=f"{source}: tracking", reference=reference),
            source=source,
        )
    assert duration is not None  # a required key of a setpoint scenario

    sp = data["setpoints"]
    check_mapping(sp, tuple(CHANNELS), f"{source}: setpoints")
    channels = {ch: _segments(sp[ch], dim, f"{source}: setpoints.{ch}") for ch, dim in CHANNELS.items()}
    return Scenario(
        name=data["name"],
        initial_position=(position[0], position[1], position[2]),
        rotor_speed=rotor_speed,
        duration=duration,
        end_on=end_on,
        source=source,
        **channels,  # type: ignore[arg-type]
    )


def _end_on(node: Any, where: str) -> tuple[str, ...]:
    if not isinstance(node, list) or not all(isinstance(e, str) for e in node):
        raise ConfigError(f"{where}: expected a list of event names, e.g. [crash, flip], got {excerpt(node)}")
    unknown = [e for e in node if e not in _END_EVENTS]
    if unknown:
        raise ConfigError(f"{where}: unknown event {unknown[0]!r} (allowed: {', '.join(_END_EVENTS)})")
    return tuple(dict.fromkeys(node))


def _segments(node: Any, dimension: str, where: str) -> tuple[Segment, ...]:
    if not isinstance(node, list) or not node:
        raise ConfigError(f"{where}: expected a non-empty list of {{from: ..., value: ...}} segments")
    segments: list[Segment] = []
    for i, entry in enumerate(node):
        here = f"{where}[{i}]"
        check_mapping(entry, ("from", "value"), here)
        start = _single(entry["from"], "time", f"{here}.from")
        value = _single(entry["value"], dimension, f"{here}.value")
        if i == 0 and start != 0.0:
            raise ConfigError(f"{here}.from: the first segment must start at 0 s, got {start} s")
        if segments and not start > segments[-1].start:
            raise ConfigError(f"{here}.from: times must strictly increase, got {start} s after {segments[-1].start} s")
        segments.append(Segment(start, value))
    return tuple(segments)
