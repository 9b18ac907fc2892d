import math
from pathlib import Path

import pytest
import yaml

from quad_controller.gains import default_gains_path, load_gains
from quad_msgs_bridge.errors import ConfigError


@pytest.fixture()
def good() -> dict:
    return yaml.safe_load(default_gains_path().read_text())


def write(tmp_path: Path, data: object) -> Path:
    path = tmp_path / "gains.yaml"
    path.write_text(yaml.safe_dump(data) if not isinstance(data, str) else data)
    return path


def test_default_file_values() -> None:
    g = load_gains(default_gains_path())
    assert (g.altitude.kp, g.altitude.ki, g.altitude.kd) == (16.0, 1.0, 10.0)
    assert (g.roll.kp, g.roll.ki, g.roll.kd) == (25.0, 0.0, 6.0)
    assert (g.pitch.kp, g.pitch.ki, g.pitch.kd) == (25.0, 0.0, 6.0)
    assert g.max_tilt == pytest.approx(math.radians(30.0))
    assert g.filter_time_constant == 5.0
    assert g.source.endswith("pid.yaml")


def test_degree_units_and_null_limits(tmp_path: Path, good: dict) -> None:
    good["roll"]["integral_limit"] = {"value": 10.0, "unit": "deg s"}
    good["yaw"]["output_limit"] = None
    g = load_gains(write(tmp_path, good))
    assert g.roll.integral_limit == pytest.approx(math.radians(10.0))
    assert g.yaw.output_limit is None


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda d: d.update(gain=1), r"gains\.yaml: unknown key 'gain' \(allowed: altitude"),
        (lambda d: d["roll"].update(kx=1), r"gains\.yaml: roll: unknown key 'kx'"),
        (lambda d: d.pop("yaw"), r"gains\.yaml: missing key 'yaw'"),
        (lambda d: d["pitch"].pop("kd"), r"gains\.yaml: pitch: missing key 'kd'"),
        (
            lambda d: d["roll"].update(kp={"value": -1.0, "unit": "1/s^2"}),
            r"gains\.yaml: roll\.kp: must be >= 0 \(allowed range \[0, inf\)\)",
        ),
        (lambda d: d["roll"].update(kp={"value": "25", "unit": "1/s^2"}), r"roll\.kp: expected a finite number"),
        (lambda d: d["roll"].update(kp=25.0), r"roll\.kp: expected a mapping \{value: \.\.\., unit: \.\.\.\}"),
        (
            lambda d: d["altitude"].update(kd={"value": 10.0, "unit": "1/s^2"}),
            r"altitude\.kd: unit '1/s\^2' not allowed here \(allowed: 1/s\)",
        ),
        (
            lambda d: d["altitude"].update(integral_limit={"value": 0.0, "unit": "m s"}),
            r"altitude\.integral_limit: must be > 0 or null",
        ),
        (lambda d: d.update(max_tilt={"value": 95.0, "unit": "deg"}), r"max_tilt: must be a single angle in \(0, 90\)"),
        (lambda d: d.update(max_tilt={"value": 30.0, "unit": "m"}), r"max_tilt: unit 'm' is not a angle unit"),
        (
            lambda d: d["filter"].update(time_constant={"value": 0.0, "unit": "s"}),
            r"filter\.time_constant: must be a single time > 0 s",
        ),
        (lambda d: d["filter"].update(alpha=0.98), r"filter: unknown key 'alpha' \(allowed: time_constant\)"),
        (lambda d: d.update(roll=[1, 2]), r"gains\.yaml: roll: expected a mapping"),
    ],
)
def test_bad_files(tmp_path: Path, good: dict, mutate, message: str) -> None:
    mutate(good)
    with pytest.raises(ConfigError, match=message):
        load_gains(write(tmp_path, good))


def test_invalid_yaml_and_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"gains\.yaml: invalid YAML"):
        load_gains(write(tmp_path, "roll: [1, 2\n"))
    with pytest.raises(ConfigError, match=r"gains\.yaml: expected a mapping"):
        load_gains(write(tmp_path, ""))
    with pytest.raises(ConfigError, match=r"nope\.yaml: cannot read gains file"):
        load_gains(tmp_path / "nope.yaml")
