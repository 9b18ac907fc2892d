"""Motor dynamics (first-order lag, separate up/down time constants) and the rotor loads."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .errors import SimConfigError, SimError

if TYPE_CHECKING:
    from quad_msgs_bridge.vehicle import VehicleParams


class MotorModel:
    """Rotor speeds w (rad/s) following clamped commands with a first-order lag.

    Exact discretisation of dw/dt = (cmd - w) / tau over a step held constant:
    w += (cmd - w) (1 - exp(-dt / tau)), tau = up if cmd > w else down (per rotor).
    """

    def __init__(self, params: VehicleParams, *, dt: float, initial_speed: float | np.ndarray) -> None:
        if not (dt > 0.0 and math.isfinite(dt)):
            raise SimConfigError(f"dt must be a finite number > 0 s, got {dt}")
        self._n = len(params.rotors)
        self._min = params.min_speed
        self._max = params.max_speed
        self._cT = params.thrust_coefficient
        self._cQ_signed = params.torque_coefficient * params.reaction_signs
        # Precomputed once: the step-response fractions do not depend on the state.
        self._alpha_up = 1.0 - math.exp(-dt / params.motor_time_constant_up)
        self._alpha_down = 1.0 - math.exp(-dt / params.motor_time_constant_down)
        self.reset(initial_speed)

    def reset(self, speed: float | np.ndarray) -> None:
        """Set every rotor (or each, given an (n,) array) to `speed` rad/s within [min_speed, max_speed]."""
        w = np.broadcast_to(np.asarray(speed, dtype=float), (self._n,)).copy()
        if not np.all(np.isfinite(w)) or np.any(w < self._min - 1e-9) or np.any(w > self._max + 1e-9):
            raise SimConfigError(
                f"initial rotor speed must be within [{self._min:.3f}, {self._max:.3f}] rad/s, got {speed}"
            )
        self._w = np.clip(w, self._min, self._max)

    @property
    def speeds(self) -> np.ndarray:
        """(n,) current rotor speeds, rad/s (a copy)."""
        return self._w.copy()

    def step(self, command: np.ndarray) -> np.ndarray:
        """Advance one dt towards `command` ((n,) rad/s, clamped to the limits); return the new speeds."""
        cmd = np.asarray(command, dtype=float)
        if cmd.shape != (self._n,):
            raise SimError(f"motor command: expected {self._n} rotor speeds (rad/s), got shape {cmd.shape}")
        if not np.all(np.isfinite(cmd)):
            raise SimError(f"motor command: rotor speeds must be finite, got {cmd.tolist()}")
        cmd = np.clip(cmd, self._min, self._max)
        alpha = np.where(cmd > self._w, self._alpha_up, self._alpha_down)
        self._w = self._w + (cmd - self._w) * alpha
        return self._w.copy()

    def thrusts(self) -> np.ndarray:
        """(n,) thrust of each rotor along body +z, N: cT w^2."""
        return self._cT * self._w**2

    def reaction_torques(self) -> np.ndarray:
        """(n,) reaction torque of each rotor about body +z, N m: sign_i cQ w^2 (+ for CW rotors)."""
        return self._cQ_signed * self._w**2


def rotor_loads(params: VehicleParams, speeds: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(forces (n,3) N, points (n,3) m, torque (3,) N m), all body frame, for rotor speeds in rad/s.

    Thrust acts along body +z at each rotor's position, so roll and pitch torques come from
    the engine's r x F; only the reaction (drag) torques are summed into `torque`.
    """
    w2 = np.asarray(speeds, dtype=float) ** 2
    forces = np.zeros((w2.size, 3))
    forces[:, 2] = params.thrust_coefficient * w2
    torque = np.array([0.0, 0.0, float(np.dot(params.reaction_signs, params.torque_coefficient * w2))])
    return forces, params.rotor_positions, torque
