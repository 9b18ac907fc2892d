"""The position controller's gains as one frozen, validated record (config/controller/position.yaml).

The file has pid.yaml's form: every quantity ``{value, unit}``; the gain units (1/s, 1/s^2)
are listed here, as gains.py lists its own. LIVE names the gains that position_node takes as
live parameters (``position.kp`` ...), which are also the names a campaign's grid uses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from quad_msgs_bridge.errors import ConfigError, excerpt
from quad_msgs_bridge.paths import resolve
from quad_msgs_bridge.units import read_yaml

from .gains import check_mapping, unit_value

_DEG = math.pi / 180.0
SECTION = "position"
# Per key of the position section: its accepted units and their factors to SI, and whether 0 is allowed.
_UNITS: dict[str, dict[str, float]] = {
    "kp": {"1/s": 1.0},
    "vel_kp": {"1/s": 1.0},
    "vel_ki": {"1/s^2": 1.0},
    "vel_kd": {"1": 1.0},
    "vel_integral_limit": {"m": 1.0},
    "max_speed": {"m/s": 1.0},
    "max_tilt": {"deg": _DEG, "rad": 1.0},
}
_FEEDFORWARD_KEYS = ("velocity", "acceleration", "attitude_lag", "natural_frequency", "damping")
_OBSERVER_KEYS = ("enabled", "time_constant")
# The live parameters of position_node, by name: the gains a designer turns while flying.
LIVE = ("kp", "vel_kp", "vel_ki", "vel_kd", "max_speed", "max_tilt")
PARAMETER_NAMES = tuple(f"{SECTION}.{key}" for key in LIVE)


@dataclass(frozen=True)
class PositionGains:
    """SI throughout; see config/controller/position.yaml for what each does."""

    kp: float  # 1/s: position error -> velocity
    vel_kp: float  # 1/s: velocity error -> acceleration
    vel_ki: float  # 1/s^2
    vel_kd: float  # dimensionless, on the measured velocity's rate
    vel_integral_limit: float | None  # m (m/s x s); None: unbounded
    max_speed: float  # m/s, horizontal velocity setpoint
    max_tilt: float  # rad, thrust vector from vertical
    velocity_feedforward: bool = True
    acceleration_feedforward: bool = True
    attitude_lag_feedforward: bool = True
    lag_natural_frequency: float = 5.0  # rad/s of the attitude loops' lag
    lag_damping: float = 0.6
    disturbance_observer: bool = True
    observer_time_constant: float = 0.2  # s
    source: str = field(default="<memory>", compare=False)

    def __post_init__(self) -> None:
        for name in ("kp", "vel_kp", "vel_ki", "vel_kd"):
            check_gain(name, getattr(self, name))
        if not (math.isfinite(self.max_speed) and self.max_speed > 0.0):
            raise ConfigError(f"{self.source}: position.max_speed must be > 0 m/s, got {excerpt(self.max_speed)}")
        check_tilt(self.max_tilt, self.source)
        if self.vel_integral_limit is not None and not self.vel_integral_limit > 0.0:
            raise ConfigError(f"{self.source}: position.vel_integral_limit must be > 0 m or null")
        if not self.lag_natural_frequency > 0.0 or not self.lag_damping > 0.0:
            raise ConfigError(f"{self.source}: feedforward.natural_frequency and damping must be > 0")
        if not self.observer_time_constant > 0.0:
            raise ConfigError(f"{self.source}: disturbance_observer.time_constant must be > 0 s")

    def with_values(self, **values: float) -> PositionGains:
        """A copy with some LIVE values changed (SI: max_tilt in rad), checked as at start-up."""
        unknown = sorted(set(values) - set(LIVE))
        if unknown:
            raise ConfigError(f"position.{unknown[0]} is not a live gain (live: {', '.join(LIVE)})")
        return replace(self, **values)  # type: ignore[arg-type]


def check_gain(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0.0:
        raise ConfigError(f"position.{name} must be a finite number >= 0, got {excerpt(value)}")
    return float(value)


def check_tilt(value: float, source: str = "<memory>") -> float:
    if not 0.0 < value < 90.0 * _DEG:
        raise ConfigError(f"{source}: position.max_tilt must be in (0, 90) deg, got {math.degrees(value):g} deg")
    return value


def default_position_gains_path() -> Path:
    return resolve("controller", "position")


def load_position_gains(path: str | Path) -> PositionGains:
    """Read, convert and validate a position gains file; ConfigError naming the file and key."""
    return position_gains_from_mapping(read_yaml(path, "position gains"), source=str(path))


def position_gains_from_mapping(data: Any, *, source: str = "<memory>") -> PositionGains:
    check_mapping(data, (SECTION, "feedforward", "disturbance_observer"), source)
    section = data[SECTION]
    check_mapping(section, tuple(_UNITS), f"{source}: {SECTION}")
    values: dict[str, float | None] = {}
    for key, units in _UNITS.items():
        here = f"{source}: {SECTION}.{key}"
        if key == "vel_integral_limit" and section[key] is None:
            values[key] = None
            continue
        values[key] = unit_value(section[key], units, here)
        if values[key] < 0.0:  # type: ignore[operator]
            raise ConfigError(f"{here}: must be >= 0, got {values[key]}")
    ff = data["feedforward"]
    check_mapping(ff, _FEEDFORWARD_KEYS, f"{source}: feedforward")
    flags = {}
    for key in ("velocity", "acceleration", "attitude_lag"):
        if not isinstance(ff[key], bool):
            raise ConfigError(f"{source}: feedforward.{key}: expected true or false, got {excerpt(ff[key])}")
        flags[key] = ff[key]
    observer = data["disturbance_observer"]
    check_mapping(observer, _OBSERVER_KEYS, f"{source}: disturbance_observer")
    if not isinstance(observer["enabled"], bool):
        raise ConfigError(
            f"{source}: disturbance_observer.enabled: expected true or false, got {excerpt(observer['enabled'])}"
        )
    tau = unit_value(observer["time_constant"], {"s": 1.0, "ms": 1e-3}, f"{source}: disturbance_observer.time_constant")
    wn = unit_value(ff["natural_frequency"], {"rad/s": 1.0}, f"{source}: feedforward.natural_frequency")
    damping = unit_value(ff["damping"], {"1": 1.0}, f"{source}: feedforward.damping")
    try:
        return PositionGains(
            **values,  # type: ignore[arg-type]
            velocity_feedforward=flags["velocity"],
            acceleration_feedforward=flags["acceleration"],
            attitude_lag_feedforward=flags["attitude_lag"],
            lag_natural_frequency=wn,
            lag_damping=damping,
            disturbance_observer=observer["enabled"],
            observer_time_constant=tau,
            source=source,
        )
    except ConfigError as exc:
        raise ConfigError(str(exc) if str(exc).startswith(source) else f"{source}: {exc}") from None
