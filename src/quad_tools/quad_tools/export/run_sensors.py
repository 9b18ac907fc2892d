"""What the simulator ran with, from a run directory's params.yaml: the sensor suite and the sensor rate.

The bag holds what was published, not the noise model behind it; EuRoC's sensor.yaml needs
the IMU's noise densities and random walks, so they come from the suite the run names.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import yaml

from quad_sim.errors import SimError
from quad_sim.sensors.sensor_config import SensorConfig, load_sensors
from quad_tools.errors import CliError


@dataclass(frozen=True)
class ImuNoise:
    """EuRoC's four figures: densities per sqrt(Hz), random walks per s per sqrt(Hz)."""

    gyroscope_noise_density: float  # rad/s/sqrt(Hz)
    gyroscope_random_walk: float  # rad/s^2/sqrt(Hz)
    accelerometer_noise_density: float  # m/s^2/sqrt(Hz)
    accelerometer_random_walk: float  # m/s^3/sqrt(Hz)
    biased: bool  # the IMU has a bias the bag does not record


@dataclass(frozen=True)
class RunSensors:
    suite: SensorConfig
    sensor_rate: float  # Hz
    imu: ImuNoise


def run_sensors(bag: Path, *, sensors: str | None = None, namespace: str = "") -> RunSensors:
    """The suite of the run whose bag is ``bag`` (its directory's params.yaml), or the suite ``sensors`` names."""
    params_file = bag.resolve().parent / "params.yaml"
    params: dict[str, object] = {}
    if params_file.is_file():
        try:
            data = yaml.safe_load(params_file.read_text()) or {}
        except (OSError, yaml.YAMLError) as exc:
            raise CliError(f"cannot read {params_file}: {exc}") from None
        node = f"/{namespace.strip('/')}/sim_node" if namespace.strip("/") else "/sim_node"
        for key in (node, "/sim_node"):
            entry = data.get(key) if isinstance(data, dict) else None
            if isinstance(entry, dict) and isinstance(entry.get("ros__parameters"), dict):
                params = entry["ros__parameters"]
                break
    name = sensors or params.get("sensors")
    if not isinstance(name, str):
        raise CliError(
            f"the sensor suite of {bag} is unknown: no params.yaml with sim_node's 'sensors' beside the bag; "
            "name it with --sensors NAME|PATH"
        )
    try:
        suite = load_sensors(name)
    except (OSError, ValueError, SimError) as exc:
        raise CliError(f"cannot load the sensor suite {name!r}: {exc}") from None
    rate = float(params.get("sensor_rate", 500.0))  # type: ignore[arg-type]
    return RunSensors(suite, rate, _imu_noise(suite, params, rate))


def _imu_noise(suite: SensorConfig, params: dict[str, object], rate: float) -> ImuNoise:
    imu = suite.imu
    # --gyro-noise / --accel-noise are white noise per sample: std = density * sqrt(rate).
    gyro_white = float(params.get("gyro_noise_std", 0.0)) / math.sqrt(rate)  # type: ignore[arg-type]
    accel_white = float(params.get("accel_noise_std", 0.0)) / math.sqrt(rate)  # type: ignore[arg-type]
    if not imu.enabled:
        return ImuNoise(gyro_white, 0.0, accel_white, 0.0, biased=False)

    biased = any(
        v > 0.0
        for v in (
            imu.gyro_random_walk,
            imu.gyro_turn_on_bias_sigma,
            imu.accel_random_walk,
            imu.accel_turn_on_bias_sigma,
        )
    )
    # The simulator refuses white noise parameters beside a suite's IMU noise (world/factory.py).
    return ImuNoise(
        imu.gyro_noise_density, imu.gyro_random_walk, imu.accel_noise_density, imu.accel_random_walk, biased=biased
    )
