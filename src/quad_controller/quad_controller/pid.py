"""A PID with derivative-on-measurement option and two anti-windup measures."""

from __future__ import annotations

import math

from .errors import ControllerError


def _gain(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ControllerError(f"{name} must be a finite number, got {value!r}")
    if value < 0.0:
        raise ControllerError(f"{name} must be >= 0, got {value!r}")
    return float(value)


def _limit(name: str, value: float | None) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ControllerError(f"{name} must be a finite number or None, got {value!r}")
    if not value > 0.0:
        raise ControllerError(f"{name} must be > 0 (or None for no limit), got {value!r}")
    return float(value)


_isfinite = math.isfinite


def _check_inputs(error: float, dt: float) -> None:
    if isinstance(error, bool) or not isinstance(error, (int, float)) or not math.isfinite(error):
        raise ControllerError(f"PID error must be a finite number, got {error!r}")
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not math.isfinite(dt) or dt < 0.0:
        raise ControllerError(f"PID dt must be a finite number >= 0 s, got {dt!r}")


class PID:
    """u = kp e + ki integral(e) + kd de/dt, clamped to +-output_limit.

    ``integral_limit`` bounds the integral state itself (units of error x s), not ki times it.
    Anti-windup: the integral is clamped to +-integral_limit, and it is not advanced while the
    output is saturated in the same direction as the error (conditional integration), so it
    cannot build up a reserve that has to unwind after the saturation ends.
    """

    def __init__(
        self,
        *,
        kp: float,
        ki: float,
        kd: float,
        integral_limit: float | None,
        output_limit: float | None,
    ) -> None:
        self.kp = _gain("kp", kp)
        self.ki = _gain("ki", ki)
        self.kd = _gain("kd", kd)
        self.integral_limit = _limit("integral_limit", integral_limit)
        self.output_limit = _limit("output_limit", output_limit)
        self.reset()

    def set_gains(self, *, kp: float | None = None, ki: float | None = None, kd: float | None = None) -> None:
        """Change gains in flight, keeping the integral state; all are checked before any is set."""
        new = {
            name: _gain(name, value) if value is not None else getattr(self, name)
            for name, value in (("kp", kp), ("ki", ki), ("kd", kd))
        }
        self.kp, self.ki, self.kd = new["kp"], new["ki"], new["kd"]

    def reset(self) -> None:
        self.integral = 0.0
        self._previous_error: float | None = None
        self._previous_rate = 0.0
        # Last terms, for logging.
        self.p_term = 0.0
        self.i_term = 0.0
        self.d_term = 0.0
        self.output = 0.0

    def update(self, error: float, dt: float, *, derivative: float | None = None) -> float:
        """One step. ``derivative`` given: used as de/dt (pass -measured_rate for
        derivative-on-measurement); otherwise the finite difference of the error, which is 0
        on the first call (no kick from the initial error) and held when dt == 0."""
        if not (type(error) is float and type(dt) is float and _isfinite(error) and _isfinite(dt) and dt >= 0.0):
            _check_inputs(error, dt)
        if derivative is not None and not _isfinite(derivative):
            raise ControllerError(f"PID derivative must be finite, got {derivative!r}")
        return self.step_checked(error, dt, derivative)

    def step_checked(self, error: float, dt: float, derivative: float | None) -> float:
        """update() for a caller that checked its inputs already (finite numbers, dt >= 0).

        The controller does, once per step for all four PIDs; the arithmetic is update()'s.
        """
        if derivative is not None:
            rate = float(derivative)
        elif self._previous_error is None:
            rate = 0.0
        elif dt > 0.0:
            rate = (error - self._previous_error) / dt
        else:
            rate = self._previous_rate
        self._previous_error = float(error)
        self._previous_rate = rate

        p = self.kp * error
        d = self.kd * rate
        unsaturated = p + self.ki * self.integral + d
        saturated_same_way = (
            self.output_limit is not None and abs(unsaturated) >= self.output_limit and unsaturated * error > 0.0
        )
        if self.ki > 0.0 and dt > 0.0 and not saturated_same_way:
            self.integral += error * dt
            if self.integral_limit is not None:
                self.integral = max(-self.integral_limit, min(self.integral_limit, self.integral))

        u = p + self.ki * self.integral + d
        if self.output_limit is not None:
            u = max(-self.output_limit, min(self.output_limit, u))
        self.p_term, self.i_term, self.d_term, self.output = p, self.ki * self.integral, d, u
        return u
