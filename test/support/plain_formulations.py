"""The numpy formulations the controller side's per-step code replaced, kept to pin the new code to them."""

from __future__ import annotations

import math

import numpy as np

from quad_controller.mixer import Mixer


def numpy_quaternion_to_euler(q: np.ndarray) -> tuple[float, float, float]:
    """The formulation before: numpy normalisation, then the same scalar formulas."""
    x, y, z, w = (float(v) for v in np.asarray(q, dtype=float) / np.linalg.norm(q))
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def numpy_speeds(mixer: Mixer, thrust: float, torque: np.ndarray) -> np.ndarray:
    """Mixer.speeds before: A^-1 [T, tau] as a matrix product."""
    tau = np.asarray(torque, dtype=float)
    w2 = mixer.inverse @ np.concatenate(([thrust], tau))
    if np.any(w2 < mixer.min_speed**2) or np.any(w2 > mixer.max_speed**2):
        w2 = mixer._saturate(float(thrust), tau)
    return np.sqrt(np.clip(w2, mixer.min_speed**2, mixer.max_speed**2))


class NumpyMixer(Mixer):
    def speeds(self, thrust: float, torque: object) -> np.ndarray:  # type: ignore[override]
        return numpy_speeds(self, thrust, np.asarray(torque, dtype=float))
