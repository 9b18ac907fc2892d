"""The camera section of a sensor file: camera.yaml loads, older suites have it off, every bad value names itself."""

from __future__ import annotations

import copy
import dataclasses
import math
from pathlib import Path
from typing import Any

import pytest
import yaml

from quad_msgs_bridge.errors import ConfigError
from quad_msgs_bridge.paths import resolve
from quad_sim.errors import SimConfigError
from quad_sim.sensors.camera_config import CameraParams, check_camera_rate
from quad_sim.sensors.sensor_config import SensorConfig, load_sensors

CAMERA = yaml.safe_load(resolve("sensors", "camera").read_text(encoding="utf-8"))


def write(tmp_path: Path, data: Any) -> Path:
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def variant(key: str, value: Any, unit: str) -> dict[str, Any]:
    data = copy.deepcopy(CAMERA)
    data["camera"][key] = {"value": value, "unit": unit}
    return data


def test_the_camera_suite_loads() -> None:
    cfg = load_sensors("camera")
    cam = cfg.camera
    assert cfg.name == "camera" and cam.enabled
    assert cam.rate == 30.0 and (cam.width, cam.height) == (320, 240)
    assert isinstance(cam.width, int) and isinstance(cam.height, int)
    assert cam.horizontal_fov == pytest.approx(math.radians(60.0))
    assert cam.vertical_fov == pytest.approx(2 * math.atan(math.tan(math.radians(30.0)) * 0.75))
    assert (cam.near, cam.far) == (0.05, 50.0)
    assert cam.mount_position == (0.1, 0.0, -0.02)
    assert cam.mount_rpy == pytest.approx((0.0, math.radians(20.0), 0.0))
    assert (cam.colour_noise, cam.depth_noise) == (0.0, 0.0)  # the bundled camera draws no noise
    # The rest is the ideal suite.
    ideal = load_sensors("ideal")
    assert (cfg.imu, cfg.gps, cfg.baro) == (ideal.imu, ideal.gps, ideal.baro)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cam.width = 640  # type: ignore[misc]


@pytest.mark.parametrize("suite", ["ideal", "adis16448"])
def test_suites_without_a_camera_section_have_it_off(suite: str) -> None:
    assert "camera" not in yaml.safe_load(resolve("sensors", suite).read_text(encoding="utf-8"))
    cam = load_sensors(suite).camera
    assert not cam.enabled and cam == CameraParams()


def test_records_built_in_code_keep_building() -> None:
    ideal = load_sensors("ideal")
    assert SensorConfig(ideal.name, ideal.imu, ideal.gps, ideal.baro) == ideal


def test_default_mount_looks_forward_and_down() -> None:
    roll, pitch, yaw = CameraParams().mount_rpy
    assert roll == 0.0 and yaw == 0.0 and pitch == pytest.approx(math.radians(20.0))


BAD_CASES = [
    pytest.param(
        variant("colour_noise", -2.0, "levels"),
        r"camera\.colour_noise = -2 levels is out of range",
        id="colour-noise-neg",
    ),
    pytest.param(
        variant("colour_noise", 2.0, "percent"),
        r"camera\.colour_noise: unit .percent. is not a grey_levels unit \(allowed: DN, levels\)",
        id="colour-noise-unit",
    ),
    pytest.param(
        variant("depth_noise", -1.0, "mm"), r"camera\.depth_noise = -0\.001 m is out of range", id="depth-neg"
    ),
    pytest.param(
        variant("width", 0, "pixels"), r"camera\.width = 0 pixels is out of range \(allowed: an integer", id="w0"
    ),
    pytest.param(variant("width", -320, "px"), r"camera\.width = -320 pixels is out of range", id="w-neg"),
    pytest.param(variant("width", 320.5, "pixels"), r"camera\.width = 320\.5 pixels is out of range", id="w-frac"),
    pytest.param(variant("width", 100000, "pixels"), r"camera\.width = 100000 pixels .*\[1, 8192\]", id="w-huge"),
    pytest.param(variant("height", 0, "pixels"), r"camera\.height = 0 pixels is out of range", id="h0"),
    pytest.param(variant("height", -1, "pixels"), r"camera\.height = -1 pixels is out of range", id="h-neg"),
    pytest.param(
        variant("horizontal_fov", 0.0, "deg"),
        r"camera\.horizontal_fov = 0 deg is out of range \(allowed: \(0, 180\) deg\)",
        id="fov0",
    ),
    pytest.param(
        variant("horizontal_fov", 180.0, "deg"),
        r"camera\.horizontal_fov = 180 deg is out of range \(allowed: \(0, 180\) deg\)",
        id="fov180",
    ),
    pytest.param(variant("horizontal_fov", 4.0, "rad"), r"camera\.horizontal_fov = 229\.18\d* deg", id="fov-rad"),
    pytest.param(variant("horizontal_fov", -30.0, "deg"), r"camera\.horizontal_fov = -30 deg", id="fov-neg"),
    pytest.param(
        variant("near", 0.0, "m"), r"camera\.near = 0 m is out of range \(allowed: finite, > 0 m\)", id="near0"
    ),
    pytest.param(variant("near", -0.1, "m"), r"camera\.near = -0\.1 m is out of range", id="near-neg"),
    pytest.param(
        variant("near", 50.0, "m"),
        r"camera\.far = 50 m is out of range \(allowed: finite, > near = 50 m\)",
        id="near=far",
    ),
    pytest.param(
        variant("far", 1.0, "cm"),
        r"camera\.far = 0\.01 m is out of range \(allowed: finite, > near = 0\.05 m\)",
        id="far<near",
    ),
    pytest.param(variant("rate", 0.0, "Hz"), r"camera\.rate = 0 Hz is out of range \(allowed: > 0 Hz", id="rate0"),
    pytest.param(
        variant("width", 320, "m"),
        r"camera\.width: unit 'm' is not a pixel_count unit \(allowed: pixels, px\)",
        id="unit",
    ),
    pytest.param(
        variant("mount_rpy", [0.0, 20.0], "deg"), r"camera\.mount_rpy: expected a list of 3 numbers", id="rpy-short"
    ),
    pytest.param(
        {**CAMERA, "camera": {k: v for k, v in CAMERA["camera"].items() if k != "far"}},
        r"bad\.yaml: camera: missing key 'far'",
        id="missing-key",
    ),
    pytest.param(
        {**CAMERA, "camera": {**CAMERA["camera"], "fov": 1.0}},
        r"bad\.yaml: camera: unknown key 'fov'",
        id="unknown-key",
    ),
    pytest.param(
        {**CAMERA, "kamera": {}},
        r"bad\.yaml: unknown key 'kamera' \(allowed: baro, gps, imu, name\) \(optional: camera\)",
        id="unknown-section",
    ),
    pytest.param({**CAMERA, "camera": None}, r"bad\.yaml: camera: expected a mapping", id="section-null"),
]


@pytest.mark.parametrize(("data", "message"), BAD_CASES)
def test_bad_camera_values_are_refused_with_file_and_key(tmp_path: Path, data: Any, message: str) -> None:
    with pytest.raises(ConfigError, match=r"bad\.yaml: " + message.removeprefix(r"bad\.yaml: ")):
        load_sensors(write(tmp_path, data))


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"width": 0}, r"^width = 0 pixels is out of range"),
        ({"height": -5}, r"^height = -5 pixels is out of range"),
        ({"horizontal_fov": 0.0}, r"^horizontal_fov = 0 deg"),
        ({"horizontal_fov": math.pi}, r"^horizontal_fov = 180 deg"),
        ({"horizontal_fov": math.nan}, r"^horizontal_fov = nan deg"),
        ({"near": 1.0, "far": 1.0}, r"^far = 1 m is out of range \(allowed: finite, > near = 1 m\)"),
        ({"near": 2.0, "far": 1.0}, r"^far = 1 m is out of range"),
        ({"far": math.inf}, r"^far = inf m is out of range"),
        ({"near": 0.0}, r"^near = 0 m is out of range"),
        ({"rate": -30.0}, r"^rate = -30 Hz is out of range"),
        ({"mount_position": (0.0, math.nan, 0.0)}, r"^mount_position = \[0\.0, nan, 0\.0\] m is out of range"),
        (
            {"colour_noise": -1.0},
            r"^colour_noise = -1 levels is out of range \(allowed: finite, in \[0, 255\] levels\)",
        ),
        ({"colour_noise": 256.0}, r"^colour_noise = 256 levels is out of range"),
        ({"colour_noise": math.nan}, r"^colour_noise = nan levels is out of range"),
        ({"depth_noise": -0.01}, r"^depth_noise = -0.01 m is out of range \(allowed: finite, >= 0 m\)"),
        ({"depth_noise": math.inf}, r"^depth_noise = inf m is out of range"),
        (
            {"mount_rpy": (0.0, 0.0)},
            r"^mount_rpy = \[0\.0, 0\.0\] rad is out of range \(allowed: three finite numbers\)",
        ),
    ],
)
def test_the_record_checks_itself(changes: dict[str, Any], message: str) -> None:
    with pytest.raises(SimConfigError, match=message):
        dataclasses.replace(CameraParams(), **changes)


def test_a_whole_float_size_becomes_an_int() -> None:
    cam = CameraParams(width=64.0, height=48.0)  # type: ignore[arg-type]
    assert (cam.width, cam.height) == (64, 48) and isinstance(cam.width, int)


def test_camera_rate_at_most_the_sensor_rate() -> None:
    check_camera_rate(30.0)  # 500 Hz by default: 30 Hz need not divide it
    check_camera_rate(500.0)
    check_camera_rate(100.0, sensor_rate=100.0)
    with pytest.raises(
        SimConfigError,
        match=r"^camera\.rate = 501 Hz is out of range \(allowed: > 0 Hz and <= the sensor rate 500 Hz\)",
    ):
        check_camera_rate(501.0)
    with pytest.raises(SimConfigError, match=r"^camera\.rate = 60 Hz .*<= the sensor rate 50 Hz"):
        check_camera_rate(60.0, sensor_rate=50.0)
    with pytest.raises(SimConfigError, match=r"^camera\.rate = 0 Hz is out of range"):
        check_camera_rate(0.0)
    with pytest.raises(SimConfigError, match=r"^sensor_rate = 0\.0 Hz is out of range"):
        check_camera_rate(30.0, sensor_rate=0.0)
