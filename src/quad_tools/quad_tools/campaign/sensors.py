"""Sensor suites for campaign flights: the sweep's suite with the point's camera (width, image noise).

The result is an ordinary sensors file (config/sensors' form, units written out), so
``quadsim fly --sensors`` flies any flight of a campaign again, and it is checked with the
simulator's own loader before it is used. The width keeps the suite's aspect ratio and its
horizontal field of view, so the focal length in pixels scales with it.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from quad_msgs_bridge.errors import ConfigError
from quad_msgs_bridge.paths import resolve
from quad_msgs_bridge.units import read_yaml
from quad_sim.errors import SimError
from quad_sim.sensors.sensor_config import SensorConfig, load_sensors
from quad_tools.errors import CliError

SENSORS = "sensors.yaml"  # a flight's suite, in its directory


def write_camera_suite(path: Path, base: str, camera: Mapping[str, float]) -> SensorConfig:
    """Write suite ``base`` (a name or a path) with ``camera.width`` ... of ``camera`` set to ``path``; read back."""
    try:
        suite = load_sensors(base)
        data: Any = copy.deepcopy(read_yaml(resolve("sensors", base), "sensor"))
    except (ConfigError, SimError) as exc:
        raise CliError(str(exc)) from None
    own = suite.camera
    if not own.enabled:
        raise CliError(f"{suite.source}: the grid sets {', '.join(camera)}, and this suite has no camera")
    section = data["camera"]
    if "camera.width" in camera:
        width = round(camera["camera.width"])
        height = own.height * width / own.width
        if not height.is_integer():
            raise CliError(
                f"camera.width {width}: the suite's {own.width}x{own.height} image at that width is "
                f"{height:g} pixels high; choose a width that keeps the height whole"
            )
        section["width"] = {"value": width, "unit": "pixels"}
        section["height"] = {"value": int(height), "unit": "pixels"}
    if "camera.colour_noise" in camera:
        section["colour_noise"] = {"value": float(camera["camera.colour_noise"]), "unit": "levels"}
    if "camera.depth_noise" in camera:
        section["depth_noise"] = {"value": float(camera["camera.depth_noise"]), "unit": "m"}
    path.write_text(
        f"# {suite.name} ({suite.source}) with this flight's camera: {_shown(camera)}\n"
        + yaml.safe_dump(data, sort_keys=False),
        encoding="utf-8",
    )
    try:
        return load_sensors(path)
    except (ConfigError, SimError) as exc:
        raise CliError(str(exc)) from None


def _shown(camera: Mapping[str, float]) -> str:
    return ", ".join(f"{k} {v:g}" for k, v in camera.items())
