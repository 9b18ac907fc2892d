"""Position and velocity from the IMU and a slow, late position estimate: a linear Kalman filter.

The position loop needs the vehicle's position and velocity at every control step (500 Hz);
a vision estimator gives a position at the camera's 30 Hz, and may give it a few steps after
the moment it describes. This filter fills the gap:

- predict at every IMU sample with the world acceleration a = R f + g, f the specific force
  in the body, R the attitude estimate (the complementary filter's), g = (0, 0, -gravity):
  p += v dt + a dt^2 / 2, v += a dt, the covariance grown by white acceleration noise;
- update with a position measurement and its covariance (the estimate's own), unless its
  innovation is implausible: a squared Mahalanobis distance above ``gate`` (16.27, chi-square
  of 3 degrees of freedom at 99.9 %) is an outlier, such as a fiducial pose from the wrong one
  of IPPE's two solutions, and is counted in ``rejected`` instead;
- a measurement stamped in the past (a late frame) rolls the filter back to its stamp,
  updates there and predicts forward again through the IMU samples since, from a history
  kept for ``history`` samples: the result is what it would have been had the measurement
  come on time, so a run does not depend on when the estimate arrived.

No ROS: fusion_node wires it to topics.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from .errors import ControllerError

GATE = 16.27  # chi-square, 3 degrees of freedom, 99.9 %


@dataclass(frozen=True)
class FusedState:
    stamp_ns: int
    position: np.ndarray  # (3,) m, world
    velocity: np.ndarray  # (3,) m/s, world
    covariance: np.ndarray  # (6, 6): position then velocity


@dataclass(frozen=True)
class _Sample:
    stamp_ns: int
    acceleration: np.ndarray  # world, m/s^2: drives the step from this sample to the next
    x: np.ndarray  # after this sample's prediction and every measurement of its stamp
    p: np.ndarray
    measurements: tuple[tuple[np.ndarray, np.ndarray], ...] = ()  # (z, R) of its stamp, kept to replay


class PositionFusion:
    """``accel_noise``: m/s^2/sqrt(Hz), the white acceleration the prediction allows for."""

    def __init__(
        self,
        *,
        initial_position: np.ndarray,
        initial_sigma: float,
        accel_noise: float,
        gravity: float,
        history: int = 500,
        gate: float = GATE,
    ) -> None:
        if not initial_sigma > 0.0:
            raise ControllerError(f"initial_sigma must be > 0 m, got {initial_sigma}")
        if not accel_noise > 0.0:
            raise ControllerError(f"accel_noise must be > 0 m/s^2/sqrt(Hz), got {accel_noise}")
        if history < 1:
            raise ControllerError(f"history must be >= 1 sample, got {history}")
        if not gate >= 0.0:
            raise ControllerError(f"gate must be >= 0 (0: no gate), got {gate}")
        self.gate = gate
        self.rejected = 0  # measurements the gate kept out
        self.accel_noise = accel_noise
        self.gravity = np.array([0.0, 0.0, -gravity])
        x0 = np.concatenate([np.asarray(initial_position, dtype=float).reshape(3), np.zeros(3)])
        p0 = np.diag([initial_sigma**2] * 3 + [0.1**2] * 3)
        self._initial = (x0, p0)
        self._history: deque[_Sample] = deque(maxlen=history)
        self.late_dropped = 0  # measurements older than the history

    @staticmethod
    def _predict(x: np.ndarray, p: np.ndarray, a: np.ndarray, dt: float, q: float) -> tuple[np.ndarray, np.ndarray]:
        f = np.eye(6)
        f[:3, 3:] = np.eye(3) * dt
        x = f @ x
        x[:3] += 0.5 * a * dt * dt
        x[3:] += a * dt
        # White acceleration of density q over dt: the discrete noise of a double integrator.
        g = np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]]) * q * q
        noise = np.kron(g, np.eye(3))
        return x, f @ p @ f.T + noise

    @staticmethod
    def _update(x: np.ndarray, p: np.ndarray, z: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        h = np.zeros((3, 6))
        h[:, :3] = np.eye(3)
        s = h @ p @ h.T + r
        k = np.linalg.solve(s, h @ p).T
        x = x + k @ (z - h @ x)
        i_kh = np.eye(6) - k @ h
        return x, i_kh @ p @ i_kh.T + k @ r @ k.T  # Joseph form: stays symmetric and positive

    def predict(self, stamp_ns: int, rotation: np.ndarray, specific_force: np.ndarray) -> FusedState:
        """The IMU sample at ``stamp_ns``: attitude (3x3, body to world) and specific force (m/s^2, body)."""
        a = np.asarray(rotation, dtype=float) @ np.asarray(specific_force, dtype=float) + self.gravity
        if not np.all(np.isfinite(a)):
            raise ControllerError(f"the IMU sample at {stamp_ns} ns gives a NaN or infinite acceleration")
        if self._history:
            last = self._history[-1]
            if stamp_ns <= last.stamp_ns:
                raise ControllerError(f"IMU samples must come in time order: {stamp_ns} ns after {last.stamp_ns} ns")
            x, p = self._predict(last.x, last.p, last.acceleration, (stamp_ns - last.stamp_ns) * 1e-9, self.accel_noise)
        else:
            x, p = self._initial
        # The acceleration of this sample drives the step to the next one (held over the interval).
        self._history.append(_Sample(stamp_ns, a, x, p))
        return self.state()

    def measure(self, stamp_ns: int, position: np.ndarray, covariance: np.ndarray) -> bool:
        """A position measurement of the moment ``stamp_ns`` (an IMU sample's stamp, now or earlier).

        False if it is older than the history or stamped between samples (counted in
        ``late_dropped``) or fails the gate (counted in ``rejected``); a measurement of a sample
        not yet predicted is an error.
        """
        z = np.asarray(position, dtype=float).reshape(3)
        r = np.asarray(covariance, dtype=float).reshape(3, 3)
        if not (np.all(np.isfinite(z)) and np.all(np.isfinite(r))):
            raise ControllerError(f"the position measurement at {stamp_ns} ns has a NaN or infinite value")
        if np.any(np.linalg.eigvalsh(0.5 * (r + r.T)) <= 0.0):
            raise ControllerError(f"the position covariance at {stamp_ns} ns is not positive definite")
        if not self._history or stamp_ns > self._history[-1].stamp_ns:
            raise ControllerError(f"a measurement at {stamp_ns} ns comes before the IMU sample of its stamp")
        stamps = [s.stamp_ns for s in self._history]
        index = int(np.searchsorted(stamps, stamp_ns))
        if stamps[index] != stamp_ns:
            self.late_dropped += 1
            return False
        samples = list(self._history)
        at = samples[index]
        innovation = z - at.x[:3]
        if self.gate > 0.0 and float(innovation @ np.linalg.solve(at.p[:3, :3] + r, innovation)) > self.gate:
            self.rejected += 1
            return False
        x, p = self._update(at.x, at.p, z, r)
        samples[index] = _Sample(at.stamp_ns, at.acceleration, x, p, (*at.measurements, (z, r)))
        # Predict forward again; each later sample's own measurements are applied again in turn.
        for i in range(index + 1, len(samples)):
            prev, cur = samples[i - 1], samples[i]
            dt = (cur.stamp_ns - prev.stamp_ns) * 1e-9
            x, p = self._predict(prev.x, prev.p, prev.acceleration, dt, self.accel_noise)
            for mz, mr in cur.measurements:
                x, p = self._update(x, p, mz, mr)
            samples[i] = _Sample(cur.stamp_ns, cur.acceleration, x, p, cur.measurements)
        self._history = deque(samples, maxlen=self._history.maxlen)
        return True

    def state(self) -> FusedState:
        if not self._history:
            raise ControllerError("no IMU sample yet: the fused state begins with the first")
        last = self._history[-1]
        return FusedState(last.stamp_ns, last.x[:3].copy(), last.x[3:].copy(), last.p.copy())
