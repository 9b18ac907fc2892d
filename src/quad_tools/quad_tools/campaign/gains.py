"""Gains files for campaign flights: a base file (Table II's by default) with some gains replaced.

The result is an ordinary gains file (config/controller/pid.yaml's form, units kept), so
``quadsim fly --gains`` flies any flight of a campaign again, and it is checked with the
controller's own loader before it is used. The position loop's gains (``position.kp`` ...)
go the same way into a file of config/controller/position.yaml's form, for ``--position-gains``.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from quad_controller.gains import ControllerGains, default_gains_path, load_gains
from quad_controller.position_gains import PositionGains, default_position_gains_path, load_position_gains
from quad_msgs_bridge.errors import ConfigError
from quad_msgs_bridge.units import read_yaml
from quad_tools.errors import CliError


def write_gains(path: Path, overrides: Mapping[str, float], *, base: Path | None = None) -> ControllerGains:
    """Write ``base`` with each ``axis.term`` of ``overrides`` set (its unit kept) to ``path``; the gains read back."""
    source = base or default_gains_path()
    _write(path, source, overrides, "gains")
    try:
        return load_gains(path)
    except ConfigError as exc:
        raise CliError(str(exc)) from None


def write_position_gains(path: Path, overrides: Mapping[str, float], *, base: Path | None = None) -> PositionGains:
    """Write ``base`` (position.yaml) with each ``position.key`` of ``overrides`` set, in the file's unit; read back."""
    source = base or default_position_gains_path()
    _write(path, source, overrides, "position gains")
    try:
        return load_position_gains(path)
    except ConfigError as exc:
        raise CliError(str(exc)) from None


def file_values(names: list[str], *, base: Path) -> dict[str, float]:
    """Each ``section.key`` of ``names`` as ``base`` holds it (its value in the file's unit)."""
    data = read_yaml(base, "gains")
    out = {}
    for name in names:
        try:
            out[name] = float(_value(data, name))
        except (KeyError, TypeError, ValueError):
            raise CliError(f"{base}: has no gain {name!r}") from None
    return out


def _value(data: Any, name: str) -> Any:
    section, _, key = name.partition(".")
    entry = data[section][key]
    return entry["value"] if isinstance(entry, dict) else entry


def _write(path: Path, source: Path, overrides: Mapping[str, float], what: str) -> None:
    try:
        data = copy.deepcopy(read_yaml(source, what))
        for name, value in overrides.items():
            section, _, key = name.partition(".")
            entry = data[section][key]
            if isinstance(entry, dict):
                entry["value"] = float(value)
            else:
                data[section][key] = float(value)
    except (KeyError, TypeError):
        raise CliError(f"{source}: has no gain {name!r} to set") from None
    except ConfigError as exc:
        raise CliError(str(exc)) from None
    path.write_text(f"# {source} with {dict(overrides)}\n" + yaml.safe_dump(data, sort_keys=False))
