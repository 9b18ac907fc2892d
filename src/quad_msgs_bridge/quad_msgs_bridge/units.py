"""Parameter files: unit-annotated quantities: ``{value: 7.6e-8, unit: N/RPM^2}`` -> SI float, once.

Parameter files carry units so that a reader can check them against the paper;
only this module knows the conversion factors.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from .errors import ConfigError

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
}


def quantity(node: Any, dimension: str, *, where: str) -> float | list[float]:
    """Convert one ``{value, unit}`` mapping to SI.

    ``where`` names the file and key for the error message.
    """
    if not isinstance(node, Mapping) or set(node) != {"value", "unit"}:
        raise ConfigError(f"{where}: expected a mapping {{value: ..., unit: ...}}, got {node!r}")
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
        raise ConfigError(f"{where}: expected a number, got {value!r}")
    if not abs(value) <= sys.float_info.max:  # NaN, +-inf, or an int beyond the float range
        raise ConfigError(f"{where}: expected a finite number, got {value!r}")
    return float(value)


def _si(value: Any, factor: float, unit: str, *, where: str) -> float:
    si = _number(value, where=where) * factor
    if not math.isfinite(si):  # e.g. 1e307 N/RPM^2
        raise ConfigError(f"{where}: {value!r} {unit} is out of range (not a finite number in SI units)")
    return si


def read_yaml(path: str | Path, kind: str) -> Any:
    """Parse a parameter file; every failure becomes one ConfigError line naming the file.

    ``kind`` ("vehicle", "gains", "scenario") only words the message.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read {kind} file ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: invalid YAML ({exc})") from None
    except RecursionError:
        raise ConfigError(f"{path}: invalid YAML (nested too deeply)") from None
    except (ValueError, LookupError, AttributeError) as exc:
        # PyYAML's constructors let these through for scalars they cannot build:
        # 2020-13-01, !!float abc, !!int '', !!bool abc, !!timestamp abc, an int of 5000 digits.
        raise ConfigError(f"{path}: invalid YAML (cannot construct a value: {type(exc).__name__}: {exc})") from None
