"""Every file reader, fed random YAML and random bytes: a valid object or a one-line error, never a traceback.

Issue 21 item 8. The readers are the ones behind fly's and the campaigns' options: scenario, sensors,
world, aero, gains, position gains, vehicle, waypoints and the sweep and tune SPECs. An error is
one of the project's own (ConfigError, SimConfigError, ControllerError, CliError), one line, and
quotes at most an excerpt of the input.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quad_controller.errors import ControllerError
from quad_msgs_bridge.errors import BridgeError
from quad_sim.errors import SimError
from quad_tools.errors import CliError

OURS = (BridgeError, SimError, ControllerError, CliError)
FUZZ = settings(
    max_examples=60, deadline=None, derandomize=True, database=None, suppress_health_check=[HealthCheck.too_slow]
)


def _readers() -> dict[str, Callable[[Path], Any]]:
    from quad_controller.gains import load_gains
    from quad_controller.position_gains import load_position_gains
    from quad_controller.scenario import load_scenario
    from quad_controller.waypoints import load_waypoints
    from quad_msgs_bridge.vehicle import load_vehicle
    from quad_sim.physics.aero_config import load_aero
    from quad_sim.physics.scenery import load_scenery
    from quad_sim.sensors.sensor_config import load_sensors
    from quad_tools.campaign.spec import load_sweep
    from quad_tools.campaign.tune_spec import load_tune

    fly_options = ["duration", "seed", "gyro_noise", "scenario"]
    return {
        "scenario": load_scenario,
        "sensors": load_sensors,
        "world": load_scenery,
        "aero": load_aero,
        "gains": load_gains,
        "position gains": load_position_gains,
        "vehicle": load_vehicle,
        "waypoints": load_waypoints,
        "sweep": lambda p: load_sweep(p, fly_options=fly_options),
        "tune": lambda p: load_tune(p, fly_options=fly_options),
    }


READERS = _readers()
KEYS = st.sampled_from(
    ["name", "value", "unit", "imu", "gps", "camera", "objects", "ground", "wind", "altitude", "roll", "kp",
     "duration", "setpoints", "initial_state", "trajectory", "grid", "search", "seeds", "mass", "rotors", "x"]
)  # fmt: skip
SCALARS = st.one_of(
    st.none(), st.booleans(), st.integers(-(10**30), 10**30), st.floats(), st.text(max_size=300),
    st.sampled_from(["m", "deg", "rad/s", "hover", "inf", ".nan", "1e400"]),
)  # fmt: skip
DOCS = st.recursive(
    SCALARS,
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(KEYS, inner, max_size=5)),
    max_leaves=20,
)


def _check(kind: str, text: bytes) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "input.yaml"
        path.write_bytes(text)
        try:
            READERS[kind](path)
        except OURS as exc:
            message = str(exc)
            assert message and "\n" not in message, (kind, message)
            assert len(message) < 600, (kind, message)
        # Anything else propagates: a traceback is the defect this test exists to find.


@pytest.mark.parametrize("kind", list(READERS))
@FUZZ
@given(doc=DOCS)
def test_random_yaml_is_an_object_or_one_line(kind: str, doc: Any) -> None:
    _check(kind, yaml.safe_dump(doc, allow_unicode=True).encode())


@pytest.mark.parametrize("kind", list(READERS))
@FUZZ
@given(data=st.binary(max_size=400))
def test_random_bytes_are_an_object_or_one_line(kind: str, data: bytes) -> None:
    _check(kind, data)


# The bundled files, one leaf changed or one key dropped: deep enough to reach each reader's checks.
BUNDLED = {
    "scenario": "scenarios/circle.yaml",
    "sensors": "sensors/camera.yaml",
    "world": "worlds/checkerboard.yaml",
    "aero": "aero/outdoor.yaml",
    "gains": "controller/pid.yaml",
    "position gains": "controller/position.yaml",
    "vehicle": "vehicles/hummingbird.yaml",
}
CONFIG = Path(__file__).resolve().parents[1] / "config"


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for key, value in node.items():
            out += _paths(value, (*prefix, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            out += _paths(value, (*prefix, i))
    return out


@st.composite
def mutated(draw: st.DrawFn, kind: str) -> Any:
    doc = yaml.safe_load((CONFIG / BUNDLED[kind]).read_text())
    where = draw(st.sampled_from(_paths(doc)))
    parent = doc
    for key in where[:-1]:
        parent = parent[key]
    if draw(st.booleans()) and isinstance(parent, dict):
        del parent[where[-1]]
    else:
        parent[where[-1]] = draw(DOCS)
    return doc


@pytest.mark.parametrize("kind", list(BUNDLED))
@FUZZ
@given(data=st.data())
def test_a_bundled_file_with_one_thing_wrong_is_an_object_or_one_line(kind: str, data: st.DataObject) -> None:
    _check(kind, yaml.safe_dump(data.draw(mutated(kind)), allow_unicode=True).encode())
