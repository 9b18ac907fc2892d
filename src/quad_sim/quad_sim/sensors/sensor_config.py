"""Sensor parameters (IMU noise, GPS, barometer, camera) as one frozen, validated record from a YAML file.

Files live in ``config/sensors/`` and carry units like the vehicle files: ``{value: 4e-3,
unit: m/s^2/sqrt(Hz)}``, read by units.read_section, so that one module keeps every
conversion factor. Every field is SI afterwards (angles in rad, rates in Hz).

The records validate themselves (SimConfigError) so that the models can be built without a
file; the loader turns those errors into ConfigError naming the file and the key.

The ``camera:`` section is optional (camera_config.py): without it the camera is off, so the
suites written before it existed keep their meaning and load unchanged.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from quad_msgs_bridge.errors import ConfigError
from quad_msgs_bridge.paths import resolve
from quad_msgs_bridge.units import BOOL, file_name, read_yaml
from quad_sim.errors import SimConfigError
from quad_sim.param_files import read_record

from .camera_config import CAMERA_OFF, CameraParams

NS_PER_S = 1_000_000_000
_ISA_TROPOPAUSE = 11_000.0  # m: the single-lapse-rate ISA formula holds below this


def _check(key: str, value: float, ok: bool, allowed: str, unit: str) -> None:
    if not ok:
        raise SimConfigError(f"{key} = {value!r} {unit} is out of range (allowed: {allowed})")


def _non_negative(key: str, value: float, unit: str) -> None:
    _check(key, value, math.isfinite(value) and value >= 0.0, "finite, >= 0", unit)


def _positive_time(key: str, value: float, *, infinite_ok: bool) -> None:
    ok = value > 0.0 and (math.isfinite(value) or (infinite_ok and value == math.inf))
    _check(key, value, ok, "> 0 s" + (" (inf: pure random walk)" if infinite_ok else ", finite"), "s")


def _rate(key: str, value: float) -> None:
    _check(key, value, math.isfinite(value) and value > 0.0, "> 0 Hz, finite", "Hz")


@dataclass(frozen=True)
class ImuNoiseParams:
    """RotorS gazebo_imu_plugin parameters, per axis; see imu_noise.py for the model.

    enabled = False means an ideal IMU (the IMU itself is always there; the filter needs it).
    A correlation time of math.inf (programmatic only) makes the bias a pure random walk.
    """

    enabled: bool
    gyro_noise_density: float  # rad/s/sqrt(Hz)
    gyro_random_walk: float  # rad/s^2/sqrt(Hz)
    gyro_bias_correlation_time: float  # s
    gyro_turn_on_bias_sigma: float  # rad/s
    accel_noise_density: float  # m/s^2/sqrt(Hz)
    accel_random_walk: float  # m/s^3/sqrt(Hz)
    accel_bias_correlation_time: float  # s
    accel_turn_on_bias_sigma: float  # m/s^2

    def __post_init__(self) -> None:
        _non_negative("gyro_noise_density", self.gyro_noise_density, "rad/s/sqrt(Hz)")
        _non_negative("gyro_random_walk", self.gyro_random_walk, "rad/s^2/sqrt(Hz)")
        _positive_time("gyro_bias_correlation_time", self.gyro_bias_correlation_time, infinite_ok=True)
        _non_negative("gyro_turn_on_bias_sigma", self.gyro_turn_on_bias_sigma, "rad/s")
        _non_negative("accel_noise_density", self.accel_noise_density, "m/s^2/sqrt(Hz)")
        _non_negative("accel_random_walk", self.accel_random_walk, "m/s^3/sqrt(Hz)")
        _positive_time("accel_bias_correlation_time", self.accel_bias_correlation_time, infinite_ok=True)
        _non_negative("accel_turn_on_bias_sigma", self.accel_turn_on_bias_sigma, "m/s^2")

    @classmethod
    def ideal(cls) -> ImuNoiseParams:
        return cls(False, 0.0, 0.0, math.inf, 0.0, 0.0, 0.0, math.inf, 0.0)


@dataclass(frozen=True)
class GpsParams:
    """GPS fix: white noise per axis plus a first-order Gauss-Markov drift, at `rate`.

    The origin is where ENU (0, 0, 0) sits: latitude/longitude in rad, altitude in m above the
    WGS-84 ellipsoid (what NavSatFix.altitude means). Drift sigmas are steady-state standard
    deviations (m); 0 turns the drift off.
    """

    enabled: bool
    rate: float  # Hz
    origin_latitude: float  # rad
    origin_longitude: float  # rad
    origin_altitude: float  # m
    horizontal_noise: float  # m, per axis (east and north)
    vertical_noise: float  # m
    horizontal_velocity_noise: float  # m/s, per axis
    vertical_velocity_noise: float  # m/s
    horizontal_drift_sigma: float  # m
    vertical_drift_sigma: float  # m
    drift_correlation_time: float  # s

    def __post_init__(self) -> None:
        _rate("rate", self.rate)
        lat, lon = self.origin_latitude, self.origin_longitude
        _check("origin_latitude", math.degrees(lat), abs(lat) <= math.pi / 2, "[-90, 90] deg", "deg")
        _check("origin_longitude", math.degrees(lon), abs(lon) <= math.pi, "[-180, 180] deg", "deg")
        _check("origin_altitude", self.origin_altitude, math.isfinite(self.origin_altitude), "finite", "m")
        for key in ("horizontal_noise", "vertical_noise", "horizontal_drift_sigma", "vertical_drift_sigma"):
            _non_negative(key, getattr(self, key), "m")
        for key in ("horizontal_velocity_noise", "vertical_velocity_noise"):
            _non_negative(key, getattr(self, key), "m/s")
        _positive_time("drift_correlation_time", self.drift_correlation_time, infinite_ok=False)


@dataclass(frozen=True)
class BaroParams:
    """Barometer: ISA pressure at ground_altitude + z, white noise and a Gauss-Markov bias (Pa).

    sea_level_pressure is the ISA reference (QNH); 101325 Pa is the standard day.
    """

    enabled: bool
    rate: float  # Hz
    ground_altitude: float  # m above mean sea level at ENU z = 0
    sea_level_pressure: float  # Pa
    pressure_noise: float  # Pa, per sample
    drift_sigma: float  # Pa, steady state; 0 = no drift
    drift_correlation_time: float  # s

    def __post_init__(self) -> None:
        _rate("rate", self.rate)
        alt = self.ground_altitude
        _check("ground_altitude", alt, -500.0 <= alt < _ISA_TROPOPAUSE, "[-500, 11000) m (ISA troposphere)", "m")
        p0 = self.sea_level_pressure
        _check("sea_level_pressure", p0, 80_000.0 <= p0 <= 120_000.0, "[80000, 120000] Pa", "Pa")
        _non_negative("pressure_noise", self.pressure_noise, "Pa")
        _non_negative("drift_sigma", self.drift_sigma, "Pa")
        _positive_time("drift_correlation_time", self.drift_correlation_time, infinite_ok=False)


@dataclass(frozen=True)
class SensorConfig:
    name: str
    imu: ImuNoiseParams
    gps: GpsParams
    baro: BaroParams
    # A default, so that records built in code before the camera existed still build (camera off).
    camera: CameraParams = CAMERA_OFF
    source: str = field(default="<memory>", compare=False)


def sample_period_ns(rate: float, sensor_period_ns: int, what: str) -> int:
    """The period of a sensor running at `rate` Hz on the simulator's tick of sensor_period_ns.

    A slow sensor samples only on simulator ticks, so its period must be a whole number of
    ticks; otherwise its samples would jitter by up to one tick. We refuse such rates rather
    than round them, and name the ones that work.
    """
    if sensor_period_ns <= 0:
        raise SimConfigError(f"sensor_period_ns must be > 0, got {sensor_period_ns}")
    sensor_rate = NS_PER_S / sensor_period_ns
    ticks = sensor_rate / rate
    k = round(ticks)
    if k < 1 or abs(ticks - k) > 1e-9 * ticks:
        raise SimConfigError(
            f"{what} = {rate!r} Hz does not divide the sensor rate {sensor_rate:g} Hz "
            f"(allowed: {sensor_rate:g} / k Hz for an integer k >= 1, e.g. "
            f"{', '.join(f'{sensor_rate / d:g}' for d in (1, 2, 5, 10, 50, 100))})"
        )
    return k * sensor_period_ns


# Per section: key -> (dimension, length), as units.read_section takes them.
_SECTIONS: dict[str, dict[str, tuple[str, int]]] = {
    "imu": {
        "enabled": (BOOL, 1),
        "gyro_noise_density": ("gyro_noise_density", 1),
        "gyro_random_walk": ("gyro_random_walk", 1),
        "gyro_bias_correlation_time": ("time", 1),
        "gyro_turn_on_bias_sigma": ("angular_rate", 1),
        "accel_noise_density": ("accel_noise_density", 1),
        "accel_random_walk": ("accel_random_walk", 1),
        "accel_bias_correlation_time": ("time", 1),
        "accel_turn_on_bias_sigma": ("acceleration", 1),
    },
    "gps": {
        "enabled": (BOOL, 1),
        "rate": ("frequency", 1),
        "origin_latitude": ("angle", 1),
        "origin_longitude": ("angle", 1),
        "origin_altitude": ("length", 1),
        "horizontal_noise": ("length", 1),
        "vertical_noise": ("length", 1),
        "horizontal_velocity_noise": ("velocity", 1),
        "vertical_velocity_noise": ("velocity", 1),
        "horizontal_drift_sigma": ("length", 1),
        "vertical_drift_sigma": ("length", 1),
        "drift_correlation_time": ("time", 1),
    },
    "baro": {
        "enabled": (BOOL, 1),
        "rate": ("frequency", 1),
        "ground_altitude": ("length", 1),
        "sea_level_pressure": ("pressure", 1),
        "pressure_noise": ("pressure", 1),
        "drift_sigma": ("pressure", 1),
        "drift_correlation_time": ("time", 1),
    },
}
# Sections a file may leave out; each then takes its record's defaults (the camera is off).
_OPTIONAL_SECTIONS: dict[str, dict[str, tuple[str, int]]] = {
    "camera": {
        "enabled": (BOOL, 1),
        "rate": ("frequency", 1),
        "width": ("pixel_count", 1),
        "height": ("pixel_count", 1),
        "horizontal_fov": ("angle", 1),
        "near": ("length", 1),
        "far": ("length", 1),
        "mount_position": ("length", 3),
        "mount_rpy": ("angle", 3),
        "colour_noise": ("grey_levels", 1),
        "depth_noise": ("length", 1),
    },
}
_Record = TypeVar("_Record", ImuNoiseParams, GpsParams, BaroParams, CameraParams)
_TOP_KEYS = {"name", *_SECTIONS}


def load_sensors(name_or_path: str | Path) -> SensorConfig:
    """A sensor file by name (``adis16448`` -> config/sensors/adis16448.yaml) or path."""
    path = resolve("sensors", str(name_or_path))
    return sensors_from_mapping(read_yaml(path, "sensor"), source=str(path))


def sensors_from_mapping(data: Any, *, source: str = "<memory>") -> SensorConfig:
    name = file_name(_required_part(data, source), _TOP_KEYS, source)
    camera = _section(data["camera"], "camera", CameraParams, source) if "camera" in data else CAMERA_OFF
    return SensorConfig(
        name=name,
        imu=_section(data["imu"], "imu", ImuNoiseParams, source),
        gps=_section(data["gps"], "gps", GpsParams, source),
        baro=_section(data["baro"], "baro", BaroParams, source),
        camera=camera,
        source=source,
    )


def _required_part(data: Any, source: str) -> Any:
    """The file without its optional sections, after refusing a key that is neither required nor optional.

    file_name checks the rest; a non-mapping goes to it unchanged, so that it words that error.
    """
    if not isinstance(data, Mapping):
        return data
    unknown = sorted(str(k) for k in set(data) - _TOP_KEYS - set(_OPTIONAL_SECTIONS))
    if unknown:
        raise ConfigError(
            f"{source}: unknown key {unknown[0]!r} (allowed: {', '.join(sorted(_TOP_KEYS))}) "
            f"(optional: {', '.join(sorted(_OPTIONAL_SECTIONS))})"
        )
    return {k: v for k, v in data.items() if k not in _OPTIONAL_SECTIONS}


def _section(node: Any, section: str, record: type[_Record], source: str) -> _Record:
    table = _SECTIONS[section] if section in _SECTIONS else _OPTIONAL_SECTIONS[section]
    return read_record(node, table, record, section=section, source=source)
