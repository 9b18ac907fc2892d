"""Controller gains as one frozen, validated record, loaded from config/controller/*.yaml.

Quantities use the vehicle file's ``{value, unit}`` form. quad_msgs_bridge.units knows the
physical dimensions (time, angle, acceleration); the gain dimensions (1/s, 1/s^2, ...) are
listed here, because only the controller uses them.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from quad_msgs_bridge.errors import ConfigError, excerpt
from quad_msgs_bridge.paths import resolve
from quad_msgs_bridge.units import quantity, read_yaml

_DEG = math.pi / 180.0

# Per PID channel: accepted units and their factor to SI, for each key.
_ALTITUDE_UNITS: dict[str, dict[str, float]] = {
    "kp": {"1/s^2": 1.0},  # (m/s^2) per m
    "ki": {"1/s^3": 1.0},  # (m/s^2) per (m s)
    "kd": {"1/s": 1.0},  # (m/s^2) per (m/s)
    "integral_limit": {"m s": 1.0},
    "output_limit": {"m/s^2": 1.0},
}
_ANGLE_UNITS: dict[str, dict[str, float]] = {
    "kp": {"1/s^2": 1.0},  # (rad/s^2) per rad
    "ki": {"1/s^3": 1.0},
    "kd": {"1/s": 1.0},
    "integral_limit": {"rad s": 1.0, "deg s": _DEG},
    "output_limit": {"rad/s^2": 1.0, "deg/s^2": _DEG},
}
_CHANNELS = ("altitude", "roll", "pitch", "yaw")
_PID_KEYS = ("kp", "ki", "kd", "integral_limit", "output_limit")
_TOP_KEYS = (*_CHANNELS, "max_tilt", "max_tilt_compensation", "filter")


@dataclass(frozen=True)
class PIDGains:
    kp: float
    ki: float
    kd: float
    integral_limit: float | None  # bound on the integral state (error x s); None: unbounded
    output_limit: float | None  # bound on the PID output; None: unbounded


@dataclass(frozen=True)
class ControllerGains:
    """SI throughout: altitude PID output in m/s^2, attitude PID outputs in rad/s^2."""

    altitude: PIDGains
    roll: PIDGains
    pitch: PIDGains
    yaw: PIDGains
    max_tilt: float  # rad, roll and pitch setpoints are clamped to +-max_tilt
    max_tilt_compensation: float  # rad, thrust / cos(roll) cos(pitch) uses at most this tilt
    filter_time_constant: float  # s, complementary filter tau
    source: str = field(default="<memory>", compare=False)


def default_gains_path() -> Path:
    return resolve("controller", "pid")


def load_gains(path: str | Path) -> ControllerGains:
    """Read, convert and validate a gains file; raise ConfigError naming file and key."""
    data = read_yaml(path, "gains")
    return gains_from_mapping(data, source=str(path))


def check_mapping(node: Any, allowed: tuple[str, ...], where: str, *, required: tuple[str, ...] | None = None) -> None:
    if not isinstance(node, Mapping):
        raise ConfigError(f"{where}: expected a mapping with the keys {', '.join(allowed)}, got {excerpt(node)}")
    unknown = sorted(str(k) for k in set(node) - set(allowed))
    if unknown:
        raise ConfigError(f"{where}: unknown key {unknown[0]!r} (allowed: {', '.join(allowed)})")
    missing = [k for k in (allowed if required is None else required) if k not in node]
    if missing:
        raise ConfigError(f"{where}: missing key {missing[0]!r}")


def unit_value(node: Any, units: dict[str, float], where: str) -> float:
    if not isinstance(node, Mapping) or set(node) != {"value", "unit"}:
        raise ConfigError(f"{where}: expected a mapping {{value: ..., unit: ...}}, got {excerpt(node)}")
    if not isinstance(node["unit"], str) or node["unit"] not in units:  # a list or mapping is not hashable
        raise ConfigError(f"{where}: unit {node['unit']!r} not allowed here (allowed: {', '.join(units)})")
    value = node["value"]
    # abs(value) <= max: not NaN or +-inf, nor an int beyond the float range (math.isfinite overflows on it).
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not abs(value) <= sys.float_info.max:
        raise ConfigError(f"{where}: expected a finite number, got {excerpt(value)}")
    return float(value) * units[node["unit"]]


def _pid(node: Any, units: dict[str, dict[str, float]], where: str) -> PIDGains:
    check_mapping(node, _PID_KEYS, where)
    values: dict[str, float | None] = {}
    for key in _PID_KEYS:
        here = f"{where}.{key}"
        if key in ("integral_limit", "output_limit") and node[key] is None:
            values[key] = None  # explicit null: no limit
            continue
        v = unit_value(node[key], units[key], here)
        if key in ("kp", "ki", "kd") and v < 0.0:
            raise ConfigError(f"{here}: must be >= 0 (allowed range [0, inf)), got {v}")
        if key in ("integral_limit", "output_limit") and not v > 0.0:
            raise ConfigError(f"{here}: must be > 0 or null (allowed range (0, inf)), got {v}")
        values[key] = v
    return PIDGains(**values)  # type: ignore[arg-type]


def gains_from_mapping(data: Any, *, source: str = "<memory>") -> ControllerGains:
    check_mapping(data, _TOP_KEYS, source)
    pids = {
        ch: _pid(data[ch], _ALTITUDE_UNITS if ch == "altitude" else _ANGLE_UNITS, f"{source}: {ch}") for ch in _CHANNELS
    }

    def angle(key: str, lo: float, hi: float) -> float:
        v = quantity(data[key], "angle", where=f"{source}: {key}")
        if isinstance(v, list) or not lo < v < hi:
            raise ConfigError(
                f"{source}: {key}: must be a single angle in ({lo / _DEG:g}, {hi / _DEG:g}) deg, got {excerpt(v)}"
            )
        return v

    check_mapping(data["filter"], ("time_constant",), f"{source}: filter")
    tau = quantity(data["filter"]["time_constant"], "time", where=f"{source}: filter.time_constant")
    if isinstance(tau, list) or not tau > 0.0:
        raise ConfigError(
            f"{source}: filter.time_constant: must be a single time > 0 s (allowed (0, inf)), got {excerpt(tau)}"
        )
    return ControllerGains(
        **pids,
        max_tilt=angle("max_tilt", 0.0, 90.0 * _DEG),
        max_tilt_compensation=angle("max_tilt_compensation", 0.0, 90.0 * _DEG),
        filter_time_constant=tau,
        source=source,
    )
