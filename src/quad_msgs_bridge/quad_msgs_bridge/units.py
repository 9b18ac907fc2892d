"""Parameter files: unit-annotated quantities: ``{value: 7.6e-8, unit: N/RPM^2}`` -> SI float, once.

Parameter files carry units so that a reader can check them against the paper;
only this module knows the conversion factors.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import yaml

from .errors import ConfigError, excerpt, one_line

_RPM = 2.0 * math.pi / 60.0  # rad/s per RPM

# Every accepted unit string, per physical dimension, with its factor to SI.
DIMENSIONS: dict[str, dict[str, float]] = {
    "mass": {"kg": 1.0, "g": 1e-3},
    "length": {"m": 1.0, "cm": 1e-2, "mm": 1e-3},
    "inertia": {"kg m^2": 1.0, "kg*m^2": 1.0, "g cm^2": 1e-7},
    "thrust_coefficient": {"N/(rad/s)^2": 1.0, "N/RPM^2": 1.0 / _RPM**2},
    "torque_coefficient": {"N m/(rad/s)^2": 1.0, "N m/RPM^2": 1.0 / _RPM**2},
    "force": {"N": 1.0},
    "time": {"s": 1.0, "ms": 1e-3},
    "acceleration": {"m/s^2": 1.0},
    "angle": {"rad": 1.0, "deg": math.pi / 180.0},
    "angular_rate": {"rad/s": 1.0, "deg/s": math.pi / 180.0, "RPM": _RPM},
    "velocity": {"m/s": 1.0},
    "frequency": {"Hz": 1.0, "kHz": 1e3},
    "pressure": {"Pa": 1.0, "hPa": 100.0, "mbar": 100.0, "kPa": 1e3},
    # Image sizes (config/sensors camera): a count, not SI, but annotated so a file says what it means.
    "pixel_count": {"pixels": 1.0, "px": 1.0},
    # Image noise (config/sensors camera): a standard deviation in 8-bit grey levels (digital numbers).
    "grey_levels": {"levels": 1.0, "DN": 1.0},
    # Sensor noise (config/sensors): densities and random walks per sqrt(Hz).
    "gyro_noise_density": {
        "rad/s/sqrt(Hz)": 1.0,
        "deg/s/sqrt(Hz)": math.pi / 180.0,
        "deg/h/sqrt(Hz)": math.pi / 180.0 / 3600.0,
    },
    "gyro_random_walk": {"rad/s^2/sqrt(Hz)": 1.0, "deg/s^2/sqrt(Hz)": math.pi / 180.0},
    "accel_noise_density": {"m/s^2/sqrt(Hz)": 1.0, "mg/sqrt(Hz)": 9.80665e-3},
    "accel_random_walk": {"m/s^3/sqrt(Hz)": 1.0},
    # Aerodynamics (config/aero): drag coefficients.
    "rotor_drag_coefficient": {"N/(m/s)/(rad/s)": 1.0, "kg/rad": 1.0, "N/(m/s)/RPM": 1.0 / _RPM},
    "rolling_moment_coefficient": {"N m/(m/s)/(rad/s)": 1.0, "kg m/rad": 1.0},
    "linear_drag": {"N/(m/s)": 1.0, "kg/s": 1.0},
    "quadratic_drag": {"N/(m/s)^2": 1.0, "kg/m": 1.0},
}
# A key of a section table (read_section) that is a bool rather than a quantity.
BOOL = "bool"
# A key that is a plain number without a unit (a ratio).
DIMENSIONLESS = "dimensionless"


def quantity(node: Any, dimension: str, *, where: str) -> float | list[float]:
    """Convert one ``{value, unit}`` mapping to SI.

    ``where`` names the file and key for the error message.
    """
    if not isinstance(node, Mapping) or set(node) != {"value", "unit"}:
        raise ConfigError(f"{where}: expected a mapping {{value: ..., unit: ...}}, got {excerpt(node)}")
    units = DIMENSIONS[dimension]
    unit = node["unit"]
    if not isinstance(unit, str) or unit not in units:
        allowed = ", ".join(sorted(units))
        raise ConfigError(f"{where}: unit {unit!r} is not a {dimension} unit (allowed: {allowed})")
    factor = units[unit]
    value = node["value"]
    if isinstance(value, list):
        return [_si(v, factor, unit, where=where) for v in value]
    return _si(value, factor, unit, where=where)


def _number(value: Any, *, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{where}: expected a number, got {excerpt(value)}")
    if not abs(value) <= sys.float_info.max:  # NaN, +-inf, or an int beyond the float range
        raise ConfigError(f"{where}: expected a finite number, got {excerpt(value)}")
    return float(value)


def _si(value: Any, factor: float, unit: str, *, where: str) -> float:
    si = _number(value, where=where) * factor
    if not math.isfinite(si):  # e.g. 1e307 N/RPM^2
        raise ConfigError(f"{where}: {value!r} {unit} is out of range (not a finite number in SI units)")
    return si


def read_text(path: str | Path, kind: str) -> str:
    """A parameter file's text; a file that cannot be read, or is not UTF-8, is one ConfigError naming it."""
    path = Path(path)
    try:
        return path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read {kind} file ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text (byte {exc.start})") from None


def read_yaml(path: str | Path, kind: str) -> Any:
    """Parse a parameter file; every failure becomes one ConfigError line naming the file.

    ``kind`` ("vehicle", "gains", "scenario") only words the message.
    """
    path = Path(path)
    text = read_text(path, kind)
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: invalid YAML ({one_line(exc)})") from None
    except RecursionError:
        raise ConfigError(f"{path}: invalid YAML (nested too deeply)") from None
    except (ValueError, LookupError, AttributeError) as exc:
        # PyYAML's constructors let these through for scalars they cannot build:
        # 2020-13-01, !!float abc, !!int '', !!bool abc, !!timestamp abc, an int of 5000 digits.
        raise ConfigError(
            f"{path}: invalid YAML (cannot construct a value: {type(exc).__name__}: {excerpt(one_line(exc))})"
        ) from None


def check_keys(node: Any, allowed: Iterable[str], where: str) -> None:
    """``node`` is a mapping with exactly the ``allowed`` keys; ConfigError naming the first offender."""
    allowed = set(allowed)
    if not isinstance(node, Mapping):
        raise ConfigError(f"{where} expected a mapping with the keys {', '.join(sorted(allowed))}, got {excerpt(node)}")
    unknown = sorted(str(k) for k in set(node) - allowed)
    if unknown:
        raise ConfigError(f"{where} unknown key {unknown[0]!r} (allowed: {', '.join(sorted(allowed))})")
    missing = sorted(allowed - set(node))
    if missing:
        raise ConfigError(f"{where} missing key {missing[0]!r}")


def file_name(data: Any, allowed: Iterable[str], source: str) -> str:
    """The ``name`` of a parameter file whose top level has exactly the ``allowed`` keys (name among them)."""
    check_keys(data, allowed, f"{source}:")
    name = data["name"]
    if not isinstance(name, str) or not name:
        raise ConfigError(f"{source}: name: expected a non-empty string, got {excerpt(name)}")
    return name


def read_section(node: Any, table: Mapping[str, tuple[str, int]], where: str) -> dict[str, Any]:
    """One section of a parameter file, by a table of key -> (dimension, length), to SI values.

    The dimension is a key of DIMENSIONS, BOOL or DIMENSIONLESS; length 1 is a single number,
    3 a vector given as a list (returned as a tuple). ``where`` is "<file>: <section>".
    """
    check_keys(node, table, f"{where}:")
    values: dict[str, Any] = {}
    for key, (dimension, length) in table.items():
        here = f"{where}.{key}"
        raw = node[key]
        if dimension == BOOL:
            if not isinstance(raw, bool):
                raise ConfigError(f"{here}: expected true or false, got {excerpt(raw)}")
            values[key] = raw
            continue
        if dimension == DIMENSIONLESS:
            if isinstance(raw, bool) or not isinstance(raw, (int, float)):
                raise ConfigError(f"{here}: expected a plain number (dimensionless), got {excerpt(raw)}")
            value: float | list[float] = _number(raw, where=here)
        else:
            value = quantity(raw, dimension, where=here)
        if length == 1:
            if isinstance(value, list):
                raise ConfigError(f"{here}: expected a single number, got a list")
            values[key] = value
        elif not isinstance(value, list) or len(value) != length:
            raise ConfigError(f"{here}: expected a list of {length} numbers [x, y, z], got {excerpt(raw)}")
        else:
            values[key] = tuple(value)
    return values
