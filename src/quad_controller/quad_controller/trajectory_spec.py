"""A scenario's ``trajectory:`` section, read into a Reference; and how its tracking is scored.

    trajectory:
      type: circle                      # circle, figure8, min_snap or waypoints
      center: {value: [0.0, 0.0], unit: m}
      radius: {value: 1.0, unit: m}
      altitude: {value: 1.5, unit: m}
      speed: {value: 1.0, unit: m/s}
      direction: counter_clockwise      # or clockwise
      ramp: {value: 2.0, unit: s}       # from rest to full speed
      yaw: {value: 0.0, unit: deg}      # optional, held
    tracking:                           # optional
      settle_time: {value: 7.3, unit: s}      # default: a periodic path's first lap, else 0
      settling_radius: {value: 0.1, unit: m}  # default 0.1 (RotorS's waypoints_eval)
      settled_for: {value: 3.0, unit: s}      # default 3 (RotorS's min_settled_time)

``figure8`` takes center, width, altitude, speed, ramp, yaw; ``min_snap`` takes waypoints
({value: [[x, y, z], ...], unit: m}), speed (the average that sets each piece's time) and yaw;
``waypoints`` takes file (a RotorS waypoint file: a name in config/waypoints/ or a path,
relative paths from the scenario's folder) and optionally smooth_speed (m/s: minimum snap
through them instead of steps). Each mistake is one ConfigError naming the file and key.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from quad_msgs_bridge.errors import ConfigError, excerpt
from quad_msgs_bridge.paths import resolve
from quad_msgs_bridge.units import DIMENSIONS, quantity

from .errors import ControllerError
from .gains import check_mapping
from .min_snap import minimum_snap, segment_times
from .reference import Reference
from .trajectories import MinimumSnap, PeriodicCurve, WaypointSteps, circle, figure_eight, smoothed
from .waypoints import load_waypoints

TYPES = ("circle", "figure8", "min_snap", "waypoints")
DIRECTIONS = ("counter_clockwise", "clockwise")
_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {  # type -> (required, optional)
    "circle": (("center", "radius", "altitude", "speed", "direction", "ramp"), ("yaw",)),
    "figure8": (("center", "width", "altitude", "speed", "ramp"), ("yaw",)),
    "min_snap": (("waypoints", "speed"), ("yaw",)),
    "waypoints": (("file",), ("smooth_speed",)),
}
_TRACKING_KEYS = ("settle_time", "settling_radius", "settled_for")


@dataclass(frozen=True)
class Tracking:
    """How a flight's tracking is scored (summary.json): after settle_time; settling as RotorS measures it."""

    settle_time: float = 0.0  # s: errors are taken from here on
    settling_radius: float = 0.1  # m
    settled_for: float = 3.0  # s: how long inside the radius counts as settled


def _number(node: Any, dimension: str, where: str, *, positive: bool = False, at_least: float | None = None) -> float:
    value = quantity(node, dimension, where=where)
    if isinstance(value, list):
        raise ConfigError(f"{where}: expected a single number")
    if positive and not value > 0.0:
        raise ConfigError(f"{where}: must be > 0, got {value:g}")
    if at_least is not None and value < at_least:
        raise ConfigError(f"{where}: must be >= {at_least:g}, got {value:g}")
    return value


def _vector(node: Any, length: int, where: str) -> list[float]:
    value = quantity(node, "length", where=where)
    if not isinstance(value, list) or len(value) != length:
        raise ConfigError(f"{where}: expected {length} lengths")
    return value


def _altitude(node: Any, where: str) -> float:
    z = _number(node, "length", where)
    if z < 0.0:
        raise ConfigError(f"{where}: {z:g} m is below the ground (z = 0)")
    return z


def reference_from_mapping(node: Any, *, where: str, duration: float | None, base: Path | None) -> Reference:
    """The Reference a trajectory section describes; ``duration`` (s) where the scenario gives one.

    ``base``: the scenario file's folder, for a waypoint file given by a relative path.
    """
    if not isinstance(node, Mapping) or "type" not in node:
        raise ConfigError(f"{where}: expected a mapping with a type ({', '.join(TYPES)})")
    kind = node["type"]
    if kind not in TYPES:
        raise ConfigError(f"{where}.type: unknown trajectory type {kind!r} (allowed: {', '.join(TYPES)})")
    required, optional = _KEYS[kind]
    body = {k: v for k, v in node.items() if k != "type"}
    check_mapping(body, required + optional, where, required=required)
    yaw = _number(body["yaw"], "angle", f"{where}.yaw") if "yaw" in body else 0.0
    try:
        if kind in ("circle", "figure8"):
            return _periodic(kind, body, where, yaw, duration)
        if kind == "min_snap":
            rows = _points(body["waypoints"], f"{where}.waypoints")
            speed = _number(body["speed"], "velocity", f"{where}.speed", positive=True)
            path = minimum_snap(rows, segment_times(rows, speed))
            return MinimumSnap(path, yaw, max(duration or 0.0, path.duration))
        return _waypoint_file(body, where, base)
    except ControllerError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def _points(node: Any, where: str) -> list[tuple[float, float, float]]:
    """{value: [[x, y, z], ...], unit: m}: a list of points in one length unit (quantity() takes flat lists)."""
    if not isinstance(node, Mapping) or set(node) != {"value", "unit"} or not isinstance(node["value"], list):
        raise ConfigError(f"{where}: expected {{value: [[x, y, z], ...], unit: m}}, got {excerpt(node)}")
    units = DIMENSIONS["length"]
    unit = node["unit"]
    if not isinstance(unit, str) or unit not in units:
        raise ConfigError(f"{where}: unit {unit!r} is not a length unit (allowed: {', '.join(sorted(units))})")
    rows = []
    for i, point in enumerate(node["value"]):
        here = f"{where}[{i}]"
        if not isinstance(point, list) or len(point) != 3:
            raise ConfigError(f"{here}: expected [x, y, z], got {excerpt(point)}")
        for v in point:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ConfigError(f"{here}: expected finite numbers, got {excerpt(point)}")
        x, y, z = (float(v) * units[unit] for v in point)
        if z < 0.0:
            raise ConfigError(f"{here}: z = {z:g} m is below the ground (z = 0)")
        rows.append((x, y, z))
    if len(rows) < 2:
        raise ConfigError(f"{where}: expected at least two points")
    return rows


def _periodic(kind: str, body: Mapping[str, Any], where: str, yaw: float, duration: float | None) -> PeriodicCurve:
    if duration is None:
        raise ConfigError(f"{where}: a {kind} needs the scenario's duration")
    # The curve goes round for as long as the flight lasts (fly --duration may make it longer than
    # the scenario's): a reference that stopped dead at the scenario's end would be a step in speed.
    duration = math.inf
    center = _vector(body["center"], 2, f"{where}.center")
    altitude = _altitude(body["altitude"], f"{where}.altitude")
    speed = _number(body["speed"], "velocity", f"{where}.speed", positive=True)
    ramp = _number(body["ramp"], "time", f"{where}.ramp", at_least=0.0)
    if kind == "circle":
        direction = body["direction"]
        if direction not in DIRECTIONS:
            raise ConfigError(f"{where}.direction: expected one of {', '.join(DIRECTIONS)}, got {excerpt(direction)}")
        radius = _number(body["radius"], "length", f"{where}.radius", positive=True)
        return circle(
            center=(center[0], center[1]),
            radius=radius,
            altitude=altitude,
            speed=speed,
            clockwise=direction == "clockwise",
            ramp=ramp,
            duration=duration,
            yaw=yaw,
        )
    width = _number(body["width"], "length", f"{where}.width", positive=True)
    return figure_eight(
        center=(center[0], center[1]),
        width=width,
        altitude=altitude,
        speed=speed,
        ramp=ramp,
        duration=duration,
        yaw=yaw,
    )


def waypoint_file_path(name: str, base: Path | None) -> Path:
    """A waypoint file by name (config/waypoints/NAME.txt) or path (relative to ``base``)."""
    candidate = Path(name)
    if base is not None and not candidate.is_absolute() and (candidate.suffix or "/" in name):
        # A path in a scenario is the scenario's folder's, never the working directory's.
        return resolve("waypoints", str(base / candidate), suffix=".txt")
    return resolve("waypoints", name, suffix=".txt")


def _waypoint_file(body: Mapping[str, Any], where: str, base: Path | None) -> Reference:
    name = body["file"]
    if not isinstance(name, str) or not name:
        raise ConfigError(f"{where}.file: expected a waypoint file's name or path, got {excerpt(name)}")
    try:
        path = waypoint_file_path(name, base)
    except ConfigError as exc:  # a file not found: say which scenario key names it
        raise ConfigError(f"{where}.file: {exc}") from None
    waypoints = load_waypoints(path)
    if "smooth_speed" not in body or body["smooth_speed"] is None:
        return WaypointSteps(waypoints)
    speed = _number(body["smooth_speed"], "velocity", f"{where}.smooth_speed", positive=True)
    return smoothed(waypoints, speed)


def tracking_from_mapping(node: Any, *, where: str, reference: Reference) -> Tracking:
    """A scenario's optional tracking section; its defaults follow the reference."""
    settle = reference.first_lap_end if isinstance(reference, PeriodicCurve) else 0.0
    if node is None:
        return Tracking(settle_time=settle)
    if not isinstance(node, Mapping):
        raise ConfigError(f"{where}: expected a mapping with some of {', '.join(_TRACKING_KEYS)}")
    check_mapping(node, _TRACKING_KEYS, where, required=())
    get = {
        key: _number(node[key], "time" if key != "settling_radius" else "length", f"{where}.{key}", at_least=0.0)
        for key in _TRACKING_KEYS
        if key in node
    }
    if "settling_radius" in get and not get["settling_radius"] > 0.0:
        raise ConfigError(f"{where}.settling_radius: must be > 0 m")
    return Tracking(
        settle_time=get.get("settle_time", settle),
        settling_radius=get.get("settling_radius", 0.1),
        settled_for=get.get("settled_for", 3.0),
    )
