"""The vehicle as one frozen, validated record, shared by simulator and controller.

Loaded once from a unit-annotated YAML file (``config/vehicles/*.yaml``); every
field is SI afterwards. Derived quantities (rotor positions, speed limits, hover
speed) are computed here so that no two packages derive them differently.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ConfigError, excerpt
from .units import quantity, read_yaml


class Spin(enum.Enum):
    """Rotor spin direction seen from above (looking down the body -z axis)."""

    CW = "cw"
    CCW = "ccw"

    @property
    def reaction_sign(self) -> float:
        """Sign of the reaction yaw torque on the body about +z (FLU).

        A rotor spinning clockwise seen from above has angular momentum along
        -z; the drag torque on the body is opposite to the rotor's spin, so +z.
        """
        return 1.0 if self is Spin.CW else -1.0


@dataclass(frozen=True)
class Rotor:
    name: str
    position: tuple[float, float, float]  # m, body FLU, relative to the centre of mass
    spin: Spin


@dataclass(frozen=True)
class VehicleParams:
    """Physical parameters in SI units (kg, m, s, N, rad/s)."""

    name: str
    mass: float  # kg
    inertia: tuple[float, float, float]  # kg m^2, principal moments xx, yy, zz
    arm_length: float  # m
    thrust_coefficient: float  # N/(rad/s)^2: T = cT w^2
    torque_coefficient: float  # N m/(rad/s)^2: Q = cQ w^2
    min_thrust: float  # N per motor
    max_thrust: float  # N per motor
    motor_time_constant_up: float  # s
    motor_time_constant_down: float  # s
    gravity: float  # m/s^2
    rotors: tuple[Rotor, ...]
    body_size: tuple[float, float, float]  # m
    rotor_radius: float  # m
    source: str = field(default="<memory>", compare=False)

    @property
    def weight(self) -> float:
        return self.mass * self.gravity

    @property
    def min_speed(self) -> float:
        """rad/s at the minimum thrust."""
        return math.sqrt(self.min_thrust / self.thrust_coefficient)

    @property
    def max_speed(self) -> float:
        """rad/s at the maximum thrust."""
        return math.sqrt(self.max_thrust / self.thrust_coefficient)

    @property
    def hover_speed(self) -> float:
        """rad/s per rotor that carries the weight equally."""
        return math.sqrt(self.weight / (len(self.rotors) * self.thrust_coefficient))

    @property
    def rotor_names(self) -> tuple[str, ...]:
        return tuple(r.name for r in self.rotors)

    @property
    def rotor_positions(self) -> np.ndarray:
        """(n, 3) rotor positions in the body frame, m."""
        return np.array([r.position for r in self.rotors], dtype=float)

    @property
    def reaction_signs(self) -> np.ndarray:
        """(n,) sign of each rotor's reaction yaw torque on the body."""
        return np.array([r.spin.reaction_sign for r in self.rotors], dtype=float)

    @property
    def inertia_matrix(self) -> np.ndarray:
        return np.diag(self.inertia)


_TOP_KEYS = {
    "name",
    "mass",
    "inertia",
    "arm_length",
    "thrust_coefficient",
    "torque_coefficient",
    "thrust_limits",
    "motor_time_constant",
    "gravity",
    "rotors",
    "body_size",
    "rotor_radius",
}


def load_vehicle(path: str | Path) -> VehicleParams:
    """Read, convert and validate a vehicle file; raise ConfigError naming file and key."""
    data = read_yaml(path, "vehicle")
    return vehicle_from_mapping(data, source=str(path))


def vehicle_from_mapping(data: Any, *, source: str = "<memory>") -> VehicleParams:
    if not isinstance(data, Mapping):
        raise ConfigError(f"{source}: expected a mapping at the top level")
    unknown = sorted(str(k) for k in set(data) - _TOP_KEYS)
    if unknown:
        raise ConfigError(f"{source}: unknown key {unknown[0]!r} (allowed: {', '.join(sorted(_TOP_KEYS))})")
    missing = sorted(_TOP_KEYS - set(data))
    if missing:
        raise ConfigError(f"{source}: missing key {missing[0]!r}")

    def single(key: str, dim: str, node: Any) -> float:
        value = quantity(node, dim, where=f"{source}: {key}")
        if isinstance(value, list):
            raise ConfigError(f"{source}: {key}: expected a single number")
        return value

    def q(key: str, dim: str) -> float:
        return single(key, dim, data[key])

    def q_sub(key: str, sub_key: str, node: Mapping[str, Any], dim: str) -> float:
        # The parts of inertia, thrust_limits and motor_time_constant are single numbers too.
        # The node is passed on as it is: ``xx: null`` is a bad inertia.xx, not a key to look up.
        return single(f"{key}.{sub_key}", dim, node[sub_key])

    def sub(key: str, names: tuple[str, ...]) -> Mapping[str, Any]:
        node = data[key]
        if not isinstance(node, Mapping) or set(node) != set(names):
            raise ConfigError(f"{source}: {key}: expected the keys {', '.join(names)}")
        return node

    inertia_node = sub("inertia", ("xx", "yy", "zz"))
    inertia = tuple(q_sub("inertia", a, inertia_node, "inertia") for a in ("xx", "yy", "zz"))
    limits = sub("thrust_limits", ("min", "max"))
    lag = sub("motor_time_constant", ("up", "down"))
    arm = q("arm_length", "length")
    rotors = _rotors(data["rotors"], arm, source)
    body_size = quantity(data["body_size"], "length", where=f"{source}: body_size")
    if not isinstance(body_size, list) or len(body_size) != 3:
        raise ConfigError(f"{source}: body_size: expected three lengths [x, y, z]")

    params = VehicleParams(
        name=str(data["name"]),
        mass=q("mass", "mass"),
        inertia=inertia,  # type: ignore[arg-type]
        arm_length=arm,
        thrust_coefficient=q("thrust_coefficient", "thrust_coefficient"),
        torque_coefficient=q("torque_coefficient", "torque_coefficient"),
        min_thrust=q_sub("thrust_limits", "min", limits, "force"),
        max_thrust=q_sub("thrust_limits", "max", limits, "force"),
        motor_time_constant_up=q_sub("motor_time_constant", "up", lag, "time"),
        motor_time_constant_down=q_sub("motor_time_constant", "down", lag, "time"),
        gravity=q("gravity", "acceleration"),
        rotors=rotors,
        body_size=tuple(body_size),  # type: ignore[arg-type]
        rotor_radius=q("rotor_radius", "length"),
        source=source,
    )
    validate(params)
    return params


def _rotors(node: Any, arm: float, source: str) -> tuple[Rotor, ...]:
    if not isinstance(node, list) or len(node) < 3:
        raise ConfigError(f"{source}: rotors: expected a list of at least three rotors")
    rotors = []
    for i, entry in enumerate(node):
        where = f"{source}: rotors[{i}]"
        if not isinstance(entry, Mapping) or set(entry) != {"name", "angle", "spin"}:
            raise ConfigError(f"{where}: expected the keys name, angle, spin")
        angle = quantity(entry["angle"], "angle", where=f"{where}.angle")
        if isinstance(angle, list):
            raise ConfigError(f"{where}.angle: expected a single number")
        try:
            spin = Spin(entry["spin"])
        except ValueError:
            raise ConfigError(f"{where}.spin: expected 'cw' or 'ccw', got {excerpt(entry['spin'])}") from None
        # Round away the 1e-17 residue of cos(90 deg) so lone-rotor torques are exactly zero.
        pos = (round(arm * math.cos(angle), 12), round(arm * math.sin(angle), 12), 0.0)
        rotors.append(Rotor(name=str(entry["name"]), position=pos, spin=spin))
    names = [r.name for r in rotors]
    if len(set(names)) != len(names):
        raise ConfigError(f"{source}: rotors: names must be unique, got {names}")
    return tuple(rotors)


def validate(p: VehicleParams) -> None:
    """Physical sanity; every message names the file, the key and the allowed range."""
    s = p.source

    def positive(key: str, value: float) -> None:
        if not value > 0.0:
            raise ConfigError(f"{s}: {key} must be > 0, got {value}")

    positive("mass", p.mass)
    for axis, value in zip(("xx", "yy", "zz"), p.inertia, strict=False):
        positive(f"inertia.{axis}", value)
    ixx, iyy, izz = p.inertia
    if ixx + iyy < izz or iyy + izz < ixx or izz + ixx < iyy:
        raise ConfigError(f"{s}: inertia violates the triangle inequality (Ixx + Iyy >= Izz etc.)")
    positive("arm_length", p.arm_length)
    positive("thrust_coefficient", p.thrust_coefficient)
    positive("torque_coefficient", p.torque_coefficient)
    positive("thrust_limits.min", p.min_thrust)
    if not p.max_thrust > p.min_thrust:
        raise ConfigError(f"{s}: thrust_limits.max must be > thrust_limits.min ({p.min_thrust} N), got {p.max_thrust}")
    if p.max_thrust * len(p.rotors) <= p.weight:
        raise ConfigError(
            f"{s}: thrust_limits.max: {len(p.rotors)} x {p.max_thrust} N cannot lift the weight {p.weight:.3f} N"
        )
    if not math.isfinite(p.max_speed):  # a subnormal cT: the speed limits would be inf
        raise ConfigError(
            f"{s}: thrust_coefficient {p.thrust_coefficient} N/(rad/s)^2 is too small for "
            f"thrust_limits.max {p.max_thrust} N: the rotor speed limit would be infinite"
        )
    positive("motor_time_constant.up", p.motor_time_constant_up)
    positive("motor_time_constant.down", p.motor_time_constant_down)
    positive("gravity", p.gravity)
    positive("rotor_radius", p.rotor_radius)
    for axis, value in zip("xyz", p.body_size, strict=False):
        positive(f"body_size.{axis}", value)
