"""Errors quote a short excerpt of bad input, never a whole file (``--scenario /etc/passwd`` once printed it all)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from quad_msgs_bridge.errors import EXCERPT_LIMIT, BridgeError, excerpt

# A text file that YAML reads as one long string, like /etc/passwd.
PASSWD = "\n".join(f"user{i}:x:{i}:{i}:User {i}:/home/user{i}:/bin/sh" for i in range(40)) + "\n"


def test_excerpt_keeps_short_values_and_cuts_long_ones() -> None:
    assert excerpt("short") == "'short'"
    assert excerpt(3.5) == "3.5"
    long = excerpt("x" * 500)
    assert long.startswith("'" + "x" * (EXCERPT_LIMIT - 1)) and long.endswith("... (422 more characters)")
    assert len(long) < EXCERPT_LIMIT + 30


def _loaders() -> dict[str, Callable[[Path], Any]]:
    from quad_controller.gains import load_gains
    from quad_controller.position_gains import load_position_gains
    from quad_controller.scenario import load_scenario
    from quad_msgs_bridge.vehicle import load_vehicle
    from quad_sim.physics.aero_config import load_aero
    from quad_sim.physics.scenery import load_scenery
    from quad_sim.sensors.sensor_config import load_sensors

    return {
        "scenario": load_scenario,
        "sensors": load_sensors,
        "aero": load_aero,
        "world": load_scenery,
        "gains": load_gains,
        "position gains": load_position_gains,
        "vehicle": load_vehicle,
    }


@pytest.mark.parametrize("kind", list(_loaders()))
def test_a_file_that_is_no_mapping_is_named_with_an_excerpt(tmp_path: Path, kind: str) -> None:
    path = tmp_path / "passwd"
    path.write_text(PASSWD)
    with pytest.raises(BridgeError) as info:
        _loaders()[kind](path)
    message = str(info.value)
    assert str(path) in message and "\n" not in message
    # At most about 100 characters of the file (1.9 kB here), whatever the message says around them.
    assert len(message) < len(str(path)) + 250, message
