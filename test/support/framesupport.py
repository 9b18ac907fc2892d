"""Comparing SensorFrames bit for bit, for the tests that claim two paths give the same bits."""

from __future__ import annotations

import numpy as np

from quad_sim.state import SensorFrame


def frame_arrays(f: SensorFrame) -> list[np.ndarray]:
    """Every array a frame carries, in a fixed order."""
    return [
        f.imu.linear_acceleration,
        f.imu.angular_velocity,
        f.odometry.position,
        f.odometry.orientation,
        f.odometry.linear_velocity,
        f.odometry.angular_velocity,
        f.motor_speeds,
    ]
