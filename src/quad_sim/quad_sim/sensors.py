"""IMU model: specific force and body rates from consecutive ground-truth states, plus noise."""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Protocol

import numpy as np

from .errors import SimConfigError
from .state import ImuSample, Odometry, RigidBodyState


class NoiseModel(Protocol):
    def apply(self, sample: ImuSample, dt: float) -> ImuSample:
        """Return the sample seen by a real sensor that averaged over dt seconds."""
        ...


class IdealNoise:
    """No noise: returns the sample unchanged."""

    def apply(self, sample: ImuSample, dt: float) -> ImuSample:
        return sample


class WhiteNoise:
    """Additive Gaussian white noise with fixed per-sample standard deviations.

    gyro_std in rad/s, accel_std in m/s^2, per sample (not densities: the sensor rate is
    fixed by the simulator). Draws only from `rng`, never from global random state, so the
    same seed gives the same samples bit for bit.
    """

    def __init__(self, gyro_std: float, accel_std: float, rng: np.random.Generator) -> None:
        for name, value in (("gyro_std", gyro_std), ("accel_std", accel_std)):
            if not (value >= 0.0 and np.isfinite(value)):
                raise SimConfigError(f"{name} must be a finite number >= 0, got {value}")
        self._gyro_std = float(gyro_std)
        self._accel_std = float(accel_std)
        self._rng = rng

    def apply(self, sample: ImuSample, dt: float) -> ImuSample:
        # Accel first, then gyro: a fixed draw order is part of the reproducibility contract.
        accel = sample.linear_acceleration + self._rng.normal(0.0, self._accel_std, 3)
        gyro = sample.angular_velocity + self._rng.normal(0.0, self._gyro_std, 3)
        return ImuSample(accel, gyro)


def ideal_imu(before: RigidBodyState, after: RigidBodyState, dt: float, gravity: float) -> ImuSample:
    """Noise-free IMU over one step of dt between two states.

    f = R^T ((v1 - v0) / dt - g_vec), g_vec = (0, 0, -g): reads +g on body z at rest, ~0 in
    free fall. Taken from the velocity change, never from the attitude alone (pitfall 5).
    gyro = R^T omega_world (pitfall 3). R and omega are those at the end of the step.
    """
    rt = after.rotation.T
    accel_world = (after.linear_velocity - before.linear_velocity) / dt
    accel_world[2] += gravity
    return ImuSample(rt @ accel_world, rt @ after.angular_velocity)


class Imu:
    """Ideal IMU at the centre of mass, body axes, followed by a noise model."""

    def __init__(self, gravity: float, noise: NoiseModel | None = None) -> None:
        self._gravity = float(gravity)
        self._noise: NoiseModel = IdealNoise() if noise is None else noise

    def measure(self, before: RigidBodyState, after: RigidBodyState, dt: float) -> ImuSample:
        """One sample from one step of dt."""
        return self._noise.apply(ideal_imu(before, after, dt, self._gravity), dt)

    def measure_steps(self, states: Sequence[RigidBodyState], dt: float) -> ImuSample:
        """One sample averaging the ideal readings over consecutive steps of dt, then noise once.

        Like a real IMU's internal integration over its output period: states holds the
        k + 1 states bounding k physics steps.
        """
        if len(states) < 2:
            raise ValueError("measure_steps needs at least two states")
        samples = [ideal_imu(a, b, dt, self._gravity) for a, b in itertools.pairwise(states)]
        accel = np.mean([s.linear_acceleration for s in samples], axis=0)
        gyro = np.mean([s.angular_velocity for s in samples], axis=0)
        return self._noise.apply(ImuSample(accel, gyro), dt * (len(states) - 1))

    def measure_static(self, state: RigidBodyState) -> ImuSample:
        """A sample assuming zero linear acceleration (used before the first step)."""
        rt = state.rotation.T
        return self._noise.apply(ImuSample(rt @ np.array([0.0, 0.0, self._gravity]), rt @ state.angular_velocity), 0.0)


def odometry(state: RigidBodyState) -> Odometry:
    """nav_msgs-style odometry: pose in the world, twist in the body frame."""
    return Odometry.from_state(state)
