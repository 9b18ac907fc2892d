"""A linear model of one horizontal axis of the position loop on the paper's attitude loop; no physics engine.

Small angles, so the horizontal acceleration is g times the tilt. The tilt answers its command
as the paper's roll loop does (Table II: phi'' = u, u = kp (phi_ref - phi) - kd phi'), the
angular acceleration u reaching the body through the rotors' first-order lag; the position loop
is position_node's cascade (quad_controller/position.py):

    a_cmd = vel_kp (kp (r - x) + r' - x') + vel_ki int(...) + r'' + (2 damping / wn) r''' + r'''' / wn^2

It gives what docs/position-control.md quotes: the closed loop's poles and least damping, its
bandwidth (where |x / r| falls to -3 dB without the feed-forward), and the error the model
predicts on a circle. The disturbance observer does not appear: in this model the thrust
explains every acceleration, so the observer's estimate stays 0 while a reference is tracked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from quad_controller.gains import ControllerGains
from quad_controller.position_gains import PositionGains
from quad_msgs_bridge.vehicle import VehicleParams


@dataclass(frozen=True)
class AxisModel:
    kp: float  # 1/s
    vel_kp: float  # 1/s
    vel_ki: float  # 1/s^2
    attitude_kp: float  # 1/s^2, the roll loop's
    attitude_kd: float  # 1/s
    motor_lag: float  # s
    feedforward: int = 4  # how many reference derivatives are fed forward (0: none, 4: up to snap)
    lag_natural_frequency: float = 5.0  # rad/s: the inverse the feed-forward assumes
    lag_damping: float = 0.6

    @classmethod
    def of(cls, gains: PositionGains, attitude: ControllerGains, vehicle: VehicleParams) -> AxisModel:
        """The bench's own loops: position gains, the roll PID, the mean of the motors' up and down lags."""
        lag = 0.5 * (vehicle.motor_time_constant_up + vehicle.motor_time_constant_down)
        ff = 0
        if gains.velocity_feedforward:
            ff = 1
            if gains.acceleration_feedforward:
                ff = 4 if gains.attitude_lag_feedforward else 2
        return cls(
            gains.kp,
            gains.vel_kp,
            gains.vel_ki,
            attitude.roll.kp,
            attitude.roll.kd,
            lag,
            ff,
            gains.lag_natural_frequency,
            gains.lag_damping,
        )

    def matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """A (6 x 6) and B (6 x 5): states x, v, the tilt as an acceleration a (= g phi), its rate, the
        angular acceleration the rotors deliver (in the same units), the integral; inputs the
        reference and its first four derivatives."""
        wn2, c, lag = self.attitude_kp, self.attitude_kd, self.motor_lag
        A = np.zeros((6, 6))
        B = np.zeros((6, 5))
        A[0, 1] = 1.0
        A[1, 2] = 1.0  # v' = a
        A[2, 3] = 1.0
        A[3, 4] = 1.0  # a'' = what the rotors deliver
        # The rotors deliver kp (a_cmd - a) - kd a' after their lag, a_cmd the cascade's:
        # a_cmd = vel_kp (kp (r - x) + r' - v) + vel_ki I + feed-forward.
        A[4, 0], A[4, 1], A[4, 5] = -wn2 * self.vel_kp * self.kp, -wn2 * self.vel_kp, wn2 * self.vel_ki
        A[4, 2], A[4, 3] = -wn2, -c
        A[4, :] /= lag
        A[4, 4] = -1.0 / lag
        A[5, 0], A[5, 1] = -self.kp, -1.0
        B[4, 0] = wn2 * self.vel_kp * self.kp / lag
        B[5, 0] = self.kp
        ff = [0.0] * 5
        if self.feedforward >= 1:
            ff[1] = self.vel_kp
            B[5, 1] = 1.0
        if self.feedforward >= 2:
            ff[2] = 1.0
        if self.feedforward >= 4:
            ff[3] = 2.0 * self.lag_damping / self.lag_natural_frequency
            ff[4] = 1.0 / self.lag_natural_frequency**2
        B[4, :] += wn2 * np.array(ff) / lag
        return A, B

    def poles(self) -> np.ndarray:
        return np.linalg.eigvals(self.matrices()[0])

    def least_damping(self) -> float:
        """The smallest damping ratio of the closed loop's poles (negative: unstable)."""
        return float(min(-p.real / abs(p) for p in self.poles() if abs(p) > 1e-9))

    def response(self, omega: float) -> complex:
        """x / r for r = e^(j omega t) (the reference's derivatives fed forward as the model says)."""
        A, B = self.matrices()
        s = 1j * omega
        u = np.array([s**k for k in range(5)])
        x = np.linalg.solve(s * np.eye(6) - A, B @ u)
        return complex(x[0])

    def bandwidth(self) -> float:
        """rad/s where |x / r| of the feedback alone (no feed-forward) first falls below 1/sqrt(2)."""
        feedback = AxisModel(**{**self.__dict__, "feedforward": 0})
        for omega in np.geomspace(1e-3, 100.0, 4000):
            if abs(feedback.response(float(omega))) < 1.0 / math.sqrt(2.0):
                return float(omega)
        return math.inf

    def circle_error(self, *, speed: float, radius: float) -> float:
        """m: the steady error on a circle (both axes at omega = speed / radius, a quarter turn apart)."""
        return abs(1.0 - self.response(speed / radius)) * radius
