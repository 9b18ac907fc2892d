"""Aerodynamic effects as one frozen, validated record from a YAML file, and the effects it builds.

Files live in ``config/aero/`` (``none`` turns everything off, the default) and carry units like
the vehicle files. units.py has velocities and times but no drag coefficients; those are
converted here (``_EXTRA_UNITS``). Dimensionless keys (ground_effect.max_ratio) are plain numbers.
Every field is SI afterwards.

The records validate themselves (SimConfigError) so that effects can be configured without a
file; the loader turns those errors into ConfigError naming the file and the key.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from quad_msgs_bridge.errors import ConfigError
from quad_msgs_bridge.paths import resolve
from quad_msgs_bridge.units import DIMENSIONS, quantity, read_yaml

from .aero import BodyDrag, Effect, GroundEffect, GustyWind, RotorDrag, RotorInertia, StillAir, WindField
from .errors import SimConfigError

if TYPE_CHECKING:
    from quad_msgs_bridge.vehicle import VehicleParams

_RPM = 2.0 * math.pi / 60.0  # rad/s per RPM

# Dimensions units.py does not have (yet), with factors to SI.
_EXTRA_UNITS: dict[str, dict[str, float]] = {
    "rotor_drag_coefficient": {"N/(m/s)/(rad/s)": 1.0, "kg/rad": 1.0, "N/(m/s)/RPM": 1.0 / _RPM},
    "rolling_moment_coefficient": {"N m/(m/s)/(rad/s)": 1.0, "kg m/rad": 1.0},
    "linear_drag": {"N/(m/s)": 1.0, "kg/s": 1.0},
    "quadratic_drag": {"N/(m/s)^2": 1.0, "kg/m": 1.0},
}
_DIMENSIONLESS = "dimensionless"

Vec3 = tuple[float, float, float]


def _check(key: str, value: object, ok: bool, allowed: str) -> None:
    if not ok:
        raise SimConfigError(f"{key} = {value!r} is out of range (allowed: {allowed})")


def _non_negative(key: str, value: float, unit: str) -> None:
    _check(key, value, math.isfinite(value) and value >= 0.0, f"finite, >= 0 {unit}")


def _vec(key: str, value: Vec3, unit: str, *, positive: bool = False, signed: bool = False) -> None:
    ok = len(value) == 3 and all(math.isfinite(v) for v in value)
    if positive:
        ok = ok and all(v > 0.0 for v in value)
        allowed = f"three finite numbers > 0 {unit}"
    elif signed:
        allowed = f"three finite numbers, {unit}"
    else:
        ok = ok and all(v >= 0.0 for v in value)
        allowed = f"three finite numbers >= 0 {unit}"
    _check(key, list(value), ok, allowed)


@dataclass(frozen=True)
class RotorDragParams:
    """RotorS rotor drag; see aero.RotorDrag."""

    enabled: bool
    coefficient: float  # N/((m/s)(rad/s))
    rolling_moment_coefficient: float  # N m/((m/s)(rad/s))

    def __post_init__(self) -> None:
        _non_negative("coefficient", self.coefficient, "N/(m/s)/(rad/s)")
        _non_negative("rolling_moment_coefficient", self.rolling_moment_coefficient, "N m/(m/s)/(rad/s)")


@dataclass(frozen=True)
class BodyDragParams:
    """Parasitic drag per body axis (x, y, z); see aero.BodyDrag."""

    enabled: bool
    linear: Vec3  # N/(m/s)
    quadratic: Vec3  # N/(m/s)^2

    def __post_init__(self) -> None:
        _vec("linear", self.linear, "N/(m/s)")
        _vec("quadratic", self.quadratic, "N/(m/s)^2")


@dataclass(frozen=True)
class GroundEffectParams:
    """Cheeseman-Bennett ground effect; see aero.GroundEffect."""

    enabled: bool
    max_ratio: float  # T_IGE / T_OGE at and below the clip height

    def __post_init__(self) -> None:
        _check("max_ratio", self.max_ratio, math.isfinite(self.max_ratio) and 1.0 <= self.max_ratio <= 10.0, "[1, 10]")


# RotorS rotors_description/urdf/hummingbird.xacro: one rotor is a box of mass_rotor 0.009 kg,
# radius_rotor 0.1 m long, 0.015 m wide, so J_r = m (0.1^2 + 0.015^2) / 12. RotorS multiplies the
# mass by rotor_velocity_slowdown_sim = 10 because its Gazebo joints spin 10x slower; here the
# rotors spin at their real speed, so the factor is left out.
ROTORS_HUMMINGBIRD_ROTOR_INERTIA = 0.009 * (0.1**2 + 0.015**2) / 12.0  # kg m^2, 7.67e-6


@dataclass(frozen=True)
class RotorInertiaParams:
    """Gyroscopic and spin-up torques of the rotors; see aero.RotorInertia."""

    enabled: bool
    inertia: float  # kg m^2, one rotor about its axis

    def __post_init__(self) -> None:
        _non_negative("inertia", self.inertia, "kg m^2")


@dataclass(frozen=True)
class WindParams:
    """World-frame (ENU) wind: mean plus a Gauss-Markov gust per axis; see aero.GustyWind."""

    enabled: bool
    mean: Vec3  # m/s
    gust_std: Vec3  # m/s, steady-state standard deviation per axis
    gust_correlation_time: Vec3  # s

    def __post_init__(self) -> None:
        _vec("mean", self.mean, "m/s", signed=True)
        _vec("gust_std", self.gust_std, "m/s")
        _vec("gust_correlation_time", self.gust_correlation_time, "s", positive=True)


@dataclass(frozen=True)
class AeroConfig:
    name: str
    rotor_drag: RotorDragParams
    body_drag: BodyDragParams
    ground_effect: GroundEffectParams
    wind: WindParams
    # A default, so that records built in code before this effect existed still build (off).
    rotor_inertia: RotorInertiaParams = RotorInertiaParams(False, ROTORS_HUMMINGBIRD_ROTOR_INERTIA)
    source: str = field(default="<memory>", compare=False)

    def __post_init__(self) -> None:
        # Wind acts only through the drag models: on its own it would silently do nothing.
        if self.wind.enabled and not (self.rotor_drag.enabled or self.body_drag.enabled):
            raise SimConfigError(
                "wind.enabled = true has no effect unless rotor_drag or body_drag is enabled "
                "(allowed: wind.enabled false, or enable a drag model)"
            )

    @property
    def any_enabled(self) -> bool:
        return (
            self.rotor_drag.enabled
            or self.body_drag.enabled
            or self.ground_effect.enabled
            or self.rotor_inertia.enabled
        )


# Per section: key -> (dimension, length); dimension None is a bool, length 3 a vector.
_SECTIONS: dict[str, dict[str, tuple[str | None, int]]] = {
    "rotor_drag": {
        "enabled": (None, 1),
        "coefficient": ("rotor_drag_coefficient", 1),
        "rolling_moment_coefficient": ("rolling_moment_coefficient", 1),
    },
    "body_drag": {"enabled": (None, 1), "linear": ("linear_drag", 3), "quadratic": ("quadratic_drag", 3)},
    "ground_effect": {"enabled": (None, 1), "max_ratio": (_DIMENSIONLESS, 1)},
    "wind": {
        "enabled": (None, 1),
        "mean": ("velocity", 3),
        "gust_std": ("velocity", 3),
        "gust_correlation_time": ("time", 3),
    },
    "rotor_inertia": {"enabled": (None, 1), "inertia": ("inertia", 1)},
}
_Record = TypeVar("_Record", RotorDragParams, BodyDragParams, GroundEffectParams, WindParams, RotorInertiaParams)
_TOP_KEYS = {"name", *_SECTIONS}


def load_aero(name_or_path: str | Path) -> AeroConfig:
    """An aero file by name (``outdoor`` -> config/aero/outdoor.yaml) or path."""
    path = resolve("aero", str(name_or_path))
    return aero_from_mapping(read_yaml(path, "aero"), source=str(path))


def aero_from_mapping(data: Any, *, source: str = "<memory>") -> AeroConfig:
    _keys(data, _TOP_KEYS, f"{source}:")
    name = data["name"]
    if not isinstance(name, str) or not name:
        raise ConfigError(f"{source}: name: expected a non-empty string, got {name!r}")
    try:
        return AeroConfig(
            name=name,
            rotor_drag=_section(data["rotor_drag"], "rotor_drag", RotorDragParams, source),
            body_drag=_section(data["body_drag"], "body_drag", BodyDragParams, source),
            ground_effect=_section(data["ground_effect"], "ground_effect", GroundEffectParams, source),
            wind=_section(data["wind"], "wind", WindParams, source),
            rotor_inertia=_section(data["rotor_inertia"], "rotor_inertia", RotorInertiaParams, source),
            source=source,
        )
    except SimConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from None


def make_effects(config: AeroConfig, params: VehicleParams, rng: np.random.Generator) -> tuple[Effect, ...]:
    """The enabled effects in a fixed order (rotor drag, body drag, ground effect, rotor inertia); () when all
    are off. Rotor inertia keeps state (the previous rotor speeds): build new effects for each simulator.

    Draws from `rng` only when the wind is on (its gusts); give it a generator of its own (e.g. a
    spawned child of the run's SeedSequence) so that switching wind on or off does not shift other
    random streams.
    """
    wind: WindField = StillAir()
    if config.wind.enabled:
        w = config.wind
        wind = GustyWind(w.mean, w.gust_std, w.gust_correlation_time, rng)
    effects: list[Effect] = []
    if config.rotor_drag.enabled:
        rd = config.rotor_drag
        effects.append(RotorDrag(params, rd.coefficient, rd.rolling_moment_coefficient, wind))
    if config.body_drag.enabled:
        effects.append(BodyDrag(config.body_drag.linear, config.body_drag.quadratic, wind))
    if config.ground_effect.enabled:
        effects.append(GroundEffect(params, config.ground_effect.max_ratio))
    if config.rotor_inertia.enabled:
        effects.append(RotorInertia(params, config.rotor_inertia.inertia))
    return tuple(effects)


def load_effects(name_or_path: str | Path, params: VehicleParams, rng: np.random.Generator) -> tuple[Effect, ...]:
    """make_effects(load_aero(name_or_path), params, rng)."""
    return make_effects(load_aero(name_or_path), params, rng)


def _keys(node: Any, allowed: set[str], where: str) -> None:
    if not isinstance(node, Mapping):
        raise ConfigError(f"{where} expected a mapping with the keys {', '.join(sorted(allowed))}, got {node!r}")
    unknown = sorted(str(k) for k in set(node) - allowed)
    if unknown:
        raise ConfigError(f"{where} unknown key {unknown[0]!r} (allowed: {', '.join(sorted(allowed))})")
    missing = sorted(allowed - set(node))
    if missing:
        raise ConfigError(f"{where} missing key {missing[0]!r}")


def _section(node: Any, section: str, record: type[_Record], source: str) -> _Record:
    table = _SECTIONS[section]
    _keys(node, set(table), f"{source}: {section}:")
    values: dict[str, Any] = {}
    for key, (dim, length) in table.items():
        where = f"{source}: {section}.{key}"
        if dim is None:
            if not isinstance(node[key], bool):
                raise ConfigError(f"{where}: expected true or false, got {node[key]!r}")
            values[key] = node[key]
        else:
            values[key] = _value(node[key], dim, length, where=where)
    try:
        return record(**values)
    except SimConfigError as exc:
        raise ConfigError(f"{source}: {section}.{exc}") from None


def _value(node: Any, dim: str, length: int, *, where: str) -> float | tuple[float, ...]:
    if dim == _DIMENSIONLESS:
        value: float | list[float] = _number(node, where=where)
    elif dim in DIMENSIONS:
        value = quantity(node, dim, where=where)
    else:
        value = _extra_quantity(node, dim, where=where)
    if length == 1:
        if isinstance(value, list):
            raise ConfigError(f"{where}: expected a single number, got a list")
        return value
    if not isinstance(value, list) or len(value) != length:
        raise ConfigError(f"{where}: expected a list of {length} numbers [x, y, z], got {node!r}")
    return tuple(value)


def _number(value: Any, *, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{where}: expected a plain number (dimensionless), got {value!r}")
    try:
        result = float(value)
    except OverflowError:  # an int beyond the float range
        result = math.inf
    if not math.isfinite(result):
        raise ConfigError(f"{where}: expected a finite number, got {value!r}")
    return result


def _extra_quantity(node: Any, dim: str, *, where: str) -> float | list[float]:
    """units.quantity for the dimensions units.py lacks; the same checks and messages."""
    if not isinstance(node, Mapping) or set(node) != {"value", "unit"}:
        raise ConfigError(f"{where}: expected a mapping {{value: ..., unit: ...}}, got {node!r}")
    units = _EXTRA_UNITS[dim]
    unit = node["unit"]
    if not isinstance(unit, str) or unit not in units:
        raise ConfigError(f"{where}: unit {unit!r} is not a {dim} unit (allowed: {', '.join(sorted(units))})")
    factor = units[unit]
    value = node["value"]
    if isinstance(value, list):
        return [_number(v, where=where) * factor for v in value]
    return _number(value, where=where) * factor
