"""The position gains file (position_gains.py, config/controller/position.yaml): its values, each key's
errors naming the file and key, the live names, and that its attitude-lag model is pid.yaml's roll loop."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from quad_controller.gains import default_gains_path, load_gains
from quad_controller.position_gains import (
    LIVE,
    PARAMETER_NAMES,
    PositionGains,
    default_position_gains_path,
    load_position_gains,
)
from quad_msgs_bridge.errors import ConfigError


@pytest.fixture()
def good() -> dict:
    return yaml.safe_load(default_position_gains_path().read_text())


def write(tmp_path: Path, data: object) -> Path:
    path = tmp_path / "pos.yaml"
    path.write_text(yaml.safe_dump(data) if not isinstance(data, str) else data)
    return path


def test_the_bundled_file_has_its_documented_values() -> None:
    g = load_position_gains(default_position_gains_path())
    assert (g.kp, g.vel_kp, g.vel_ki, g.vel_kd) == (0.95, 1.8, 0.4, 0.0)  # PX4's defaults (D off)
    assert g.vel_integral_limit == 2.0
    assert g.max_speed == 3.0
    assert g.max_tilt == pytest.approx(math.radians(25.0))
    assert (g.velocity_feedforward, g.acceleration_feedforward, g.attitude_lag_feedforward) == (True, True, True)
    assert (g.lag_natural_frequency, g.lag_damping) == (5.0, 0.6)
    assert (g.disturbance_observer, g.observer_time_constant) == (True, 0.2)
    assert g.source == str(default_position_gains_path())
    # The comment's arithmetic: the integral bound times vel_ki is 0.8 m/s^2, about 4.7 deg of tilt.
    assert math.degrees(math.atan(g.vel_integral_limit * g.vel_ki / 9.81)) == pytest.approx(4.7, abs=0.05)


def test_the_attitude_lag_model_is_pid_yaml_s_roll_and_pitch_loops() -> None:
    """phi'' + kd phi' + kp phi = kp phi_ref: wn = sqrt(kp), damping = kd / (2 sqrt(kp)). The two files must agree."""
    position = load_position_gains(default_position_gains_path())
    pid = load_gains(default_gains_path())
    for loop in (pid.roll, pid.pitch):
        assert position.lag_natural_frequency == pytest.approx(math.sqrt(loop.kp), rel=1e-12)
        assert position.lag_damping == pytest.approx(loop.kd / (2.0 * math.sqrt(loop.kp)), rel=1e-12)
    # The position loop saturates before the attitude loops' own clamp.
    assert position.max_tilt < pid.max_tilt


def test_other_units_convert(tmp_path: Path, good: dict) -> None:
    good["position"]["max_tilt"] = {"value": 0.4, "unit": "rad"}
    good["disturbance_observer"]["time_constant"] = {"value": 150.0, "unit": "ms"}
    good["position"]["vel_integral_limit"] = None
    good["feedforward"]["attitude_lag"] = False
    g = load_position_gains(write(tmp_path, good))
    assert g.max_tilt == 0.4
    assert g.observer_time_constant == pytest.approx(0.15)
    assert g.vel_integral_limit is None
    assert g.attitude_lag_feedforward is False


UNITS = {
    "kp": "1/s",
    "vel_kp": "1/s",
    "vel_ki": "1/s^2",
    "vel_kd": "1",
    "vel_integral_limit": "m",
    "max_speed": "m/s",
    "max_tilt": "deg",
}


@pytest.mark.parametrize("key", list(UNITS))
def test_each_position_key_names_itself_for_a_bad_unit_a_negative_value_and_a_missing_key(
    tmp_path: Path, good: dict, key: str
) -> None:
    bad = {**good, "position": {**good["position"], key: {"value": 1.0, "unit": "furlong"}}}
    with pytest.raises(
        ConfigError, match=rf"^\S*pos\.yaml: position\.{key}: unit 'furlong' not allowed here \(allowed: "
    ):
        load_position_gains(write(tmp_path, bad))
    bad = {**good, "position": {**good["position"], key: {"value": -0.5, "unit": UNITS[key]}}}
    with pytest.raises(ConfigError, match=rf"^\S*pos\.yaml: position\.{key}: must be >= 0, got -"):
        load_position_gains(write(tmp_path, bad))
    bad = {**good, "position": {k: v for k, v in good["position"].items() if k != key}}
    with pytest.raises(ConfigError, match=rf"^\S*pos\.yaml: position: missing key '{key}'"):
        load_position_gains(write(tmp_path, bad))
    bad = {**good, "position": {**good["position"], key: {"value": "fast", "unit": UNITS[key]}}}
    with pytest.raises(ConfigError, match=rf"^\S*pos\.yaml: position\.{key}: expected a finite number, got 'fast'"):
        load_position_gains(write(tmp_path, bad))
    bad = {**good, "position": {**good["position"], key: 2.0}}
    with pytest.raises(
        ConfigError, match=rf"^\S*pos\.yaml: position\.{key}: expected a mapping \{{value: \.\.\., unit"
    ):
        load_position_gains(write(tmp_path, bad))


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (
            lambda d: d.update(gains={}),
            r"pos\.yaml: unknown key 'gains' \(allowed: position, feedforward, disturbance_",
        ),
        (lambda d: d.pop("feedforward"), r"pos\.yaml: missing key 'feedforward'"),
        (lambda d: d["position"].update(kd=1), r"pos\.yaml: position: unknown key 'kd' \(allowed: kp, vel_kp"),
        (lambda d: d["feedforward"].update(jerk=True), r"pos\.yaml: feedforward: unknown key 'jerk'"),
        (lambda d: d["feedforward"].pop("damping"), r"pos\.yaml: feedforward: missing key 'damping'"),
        (lambda d: d["disturbance_observer"].update(gain=1), r"pos\.yaml: disturbance_observer: unknown key 'gain'"),
        (lambda d: d["disturbance_observer"].pop("enabled"), r"pos\.yaml: disturbance_observer: missing key 'enabled'"),
        (
            lambda d: d["feedforward"].update(velocity="yes"),
            r"pos\.yaml: feedforward\.velocity: expected true or false, got 'yes'",
        ),
        (
            lambda d: d["feedforward"].update(acceleration=1),
            r"pos\.yaml: feedforward\.acceleration: expected true or false, got 1",
        ),
        (
            lambda d: d["feedforward"].update(attitude_lag=None),
            r"pos\.yaml: feedforward\.attitude_lag: expected true or false, got None",
        ),
        (
            lambda d: d["disturbance_observer"].update(enabled="on"),
            r"pos\.yaml: disturbance_observer\.enabled: expected true or false, got 'on'",
        ),
        (
            lambda d: d["feedforward"].update(natural_frequency={"value": 5.0, "unit": "Hz"}),
            r"pos\.yaml: feedforward\.natural_frequency: unit 'Hz' not allowed here \(allowed: rad/s\)",
        ),
        (
            lambda d: d["feedforward"].update(natural_frequency={"value": 0.0, "unit": "rad/s"}),
            r"pos\.yaml: feedforward\.natural_frequency and damping must be > 0",
        ),
        (
            lambda d: d["feedforward"].update(damping={"value": -0.6, "unit": "1"}),
            r"pos\.yaml: feedforward\.natural_frequency and damping must be > 0",
        ),
        (
            lambda d: d["disturbance_observer"].update(time_constant={"value": 0.0, "unit": "s"}),
            r"pos\.yaml: disturbance_observer\.time_constant must be > 0 s",
        ),
        (
            lambda d: d["disturbance_observer"].update(time_constant={"value": 0.2, "unit": "min"}),
            r"pos\.yaml: disturbance_observer\.time_constant: unit 'min' not allowed here \(allowed: s, ms\)",
        ),
        (
            lambda d: d["position"].update(max_speed={"value": 0.0, "unit": "m/s"}),
            r"pos\.yaml: position\.max_speed must be > 0 m/s, got 0\.0",
        ),
        (
            lambda d: d["position"].update(max_tilt={"value": 90.0, "unit": "deg"}),
            r"pos\.yaml: position\.max_tilt must be in \(0, 90\) deg, got 90 deg",
        ),
        (
            lambda d: d["position"].update(max_tilt={"value": 0.0, "unit": "deg"}),
            r"pos\.yaml: position\.max_tilt must be in \(0, 90\) deg, got 0 deg",
        ),
        (
            lambda d: d["position"].update(vel_integral_limit={"value": 0.0, "unit": "m"}),
            r"pos\.yaml: position\.vel_integral_limit must be > 0 m or null",
        ),
        (lambda d: d.update(position=[1, 2]), r"pos\.yaml: position: expected a mapping with the keys kp, vel_kp"),
    ],
)
def test_each_mistake_is_one_line_naming_the_file_and_key(tmp_path: Path, good: dict, mutate, message: str) -> None:
    mutate(good)
    path = write(tmp_path, good)
    with pytest.raises(ConfigError, match=message) as info:
        load_position_gains(path)
    assert str(info.value).startswith(f"{path}: ")
    assert "\n" not in str(info.value)


def test_invalid_yaml_and_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"pos\.yaml: invalid YAML"):
        load_position_gains(write(tmp_path, "position: [1, 2\n"))
    with pytest.raises(ConfigError, match=r"pos\.yaml: expected a mapping"):
        load_position_gains(write(tmp_path, ""))
    with pytest.raises(ConfigError, match=r"nope\.yaml: cannot read position gains file"):
        load_position_gains(tmp_path / "nope.yaml")


def test_the_live_names_are_the_position_section_s_gains() -> None:
    assert LIVE == ("kp", "vel_kp", "vel_ki", "vel_kd", "max_speed", "max_tilt")
    assert PARAMETER_NAMES == tuple(f"position.{k}" for k in LIVE)


def test_with_values_changes_live_gains_and_checks_them_as_at_start_up() -> None:
    g = load_position_gains(default_position_gains_path())
    changed = g.with_values(kp=1.2, max_tilt=math.radians(20.0))
    assert (changed.kp, changed.max_tilt) == (1.2, math.radians(20.0))
    assert changed.vel_kp == g.vel_kp and changed.source == g.source
    assert g.kp == 0.95  # the record itself is frozen
    with pytest.raises(ConfigError, match=r"position\.kp must be a finite number >= 0, got -1\.0"):
        g.with_values(kp=-1.0)
    with pytest.raises(ConfigError, match=r"position\.vel_ki must be a finite number >= 0, got nan"):
        g.with_values(vel_ki=math.nan)
    with pytest.raises(ConfigError, match=r"position\.max_speed must be > 0 m/s, got 0\.0"):
        g.with_values(max_speed=0.0)
    with pytest.raises(ConfigError, match=r"position\.max_tilt must be in \(0, 90\) deg, got 95 deg"):
        g.with_values(max_tilt=math.radians(95.0))


@pytest.mark.parametrize("name", ["vel_integral_limit", "lag_damping", "disturbance_observer", "source", "nope"])
def test_with_values_refuses_what_is_not_live(name: str) -> None:
    g = load_position_gains(default_position_gains_path())
    with pytest.raises(
        ConfigError, match=rf"^position\.{name} is not a live gain \(live: kp, vel_kp, vel_ki, vel_kd, "
    ):
        g.with_values(**{name: 1.0})


def test_a_record_built_in_code_is_checked_too() -> None:
    with pytest.raises(ConfigError, match=r"^<memory>: position\.max_speed must be > 0 m/s"):
        PositionGains(kp=1.0, vel_kp=1.0, vel_ki=0.0, vel_kd=0.0, vel_integral_limit=None, max_speed=-1.0, max_tilt=0.3)
    with pytest.raises(ConfigError, match=r"^position\.vel_kp must be a finite number >= 0, got True"):
        PositionGains(kp=1.0, vel_kp=True, vel_ki=0.0, vel_kd=0.0, vel_integral_limit=None, max_speed=1.0, max_tilt=0.3)
