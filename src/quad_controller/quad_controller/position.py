"""The outer loop: a position reference in, the paper's altitude and attitude setpoint out.

A cascade in the manner of PX4's multicopter position control (docs/position-control.md has
the derivation), horizontal only; z goes to the paper's altitude loop as it is:

    v_sp  = kp (p_ref - p) + v_ref                     m/s, horizontal norm <= max_speed
    a_ff  = a_ref + (2 damping / wn) j_ref + s_ref / wn^2   the attitude lag's inverse
    d     = lowpass(dv/dt - (g + dv_z/dt) b3_xy / b3_z)       what pushes the vehicle besides its thrust
    a_sp  = vel_kp (v_sp - v) + vel_ki int(v_sp - v) + vel_kd (a_ref - dv/dt) + a_ff - d
            horizontal norm <= (g + a_ref_z) tan(max_tilt); no integration while saturated outwards
    (X, Y, Z) = Rz(-yaw) (a_sp_x, a_sp_y, g + a_ref_z)    the thrust direction in the heading frame
    pitch = atan2(X, Z), roll = atan2(-Y, hypot(X, Z))     ZYX Euler angles of that direction
    z_sp  = z_ref, yaw_sp = yaw_ref

j_ref and s_ref, the reference's jerk and snap, are the backward differences of its
acceleration from step to step: the reference message carries position, velocity and
acceleration only (trajectory_msgs), and a smooth reference sampled at 500 Hz differences
to well under a percent.

d is a disturbance observer (the idea of incremental nonlinear dynamic inversion, Smeur et
al. 2018): the measured acceleration minus what the thrust along the measured body z axis b3
explains, low-passed with ``observer_time_constant``. Wind and drag show up in it within that
time constant, while the velocity integral alone takes seconds. ROS-free; position_node wires
it to topics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .controller import Setpoint
from .errors import ControllerError
from .position_gains import PositionGains
from .reference import PointLike, ReferencePoint, Vec3

_isfinite = math.isfinite


@dataclass(frozen=True, slots=True)
class PositionState:
    """What the outer loop needs of the vehicle: world position and velocity, and heading."""

    position: Vec3  # m, world (odom)
    velocity: Vec3  # m/s, world
    yaw: float  # rad
    thrust_axis: Vec3 = (0.0, 0.0, 1.0)  # the body z axis in the world (R e3): where the thrust points

    def __post_init__(self) -> None:
        values = (*self.position, *self.velocity, self.yaw, *self.thrust_axis)
        if not all(map(_isfinite, values)):
            raise ControllerError(f"PositionState must hold finite numbers, got {values}")


class PositionController:
    """One instance per vehicle; ``update`` once per control step, in stamp order."""

    def __init__(self, gains: PositionGains, *, gravity: float) -> None:
        if not (math.isfinite(gravity) and gravity > 0.0):
            raise ControllerError(f"gravity must be a finite number > 0 m/s^2, got {gravity!r}")
        self.gravity = gravity
        self.set_gains(gains)
        self.reset()

    def set_gains(self, gains: PositionGains) -> None:
        """Change gains in flight, keeping the integral state."""
        self.gains = gains
        wn, damping = gains.lag_natural_frequency, gains.lag_damping
        lag = gains.acceleration_feedforward and gains.attitude_lag_feedforward
        self._c_jerk = 2.0 * damping / wn if lag else 0.0
        self._c_snap = 1.0 / (wn * wn) if lag else 0.0
        self._tan_tilt = math.tan(gains.max_tilt)

    def reset(self) -> None:
        self.integral = [0.0, 0.0]  # m, the velocity error's integral
        self._previous_velocity: tuple[float, float, float] | None = None
        self._previous_acceleration: tuple[float, float] | None = None
        self._previous_jerk: tuple[float, float] | None = None
        self.disturbance = (0.0, 0.0)  # m/s^2, the observer's estimate
        # The last step's terms, for logs and tests.
        self.velocity_setpoint = (0.0, 0.0)  # m/s
        self.acceleration_setpoint = (0.0, 0.0)  # m/s^2, after the tilt limit
        self.feedforward = (0.0, 0.0)  # m/s^2, a_ff
        self.saturated = False

    def update(self, reference: ReferencePoint | PointLike, state: PositionState, dt: float) -> Setpoint:
        """The attitude and altitude setpoint for this step; dt (s) since the previous one, 0 for the first."""
        if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not _isfinite(dt) or dt < 0.0:
            raise ControllerError(f"dt must be a finite number >= 0 s, got {dt!r}")
        g = self.gains
        (px, py, _), (vx, vy, _) = state.position, state.velocity
        (rx, ry, rz), (rvx, rvy, _), (rax, ray, raz) = reference.position, reference.velocity, reference.acceleration
        if not all(map(_isfinite, (rx, ry, rz, rvx, rvy, rax, ray, raz, reference.yaw))):
            raise ControllerError("the reference holds NaN or Inf")

        # Position -> velocity setpoint, its norm limited.
        svx, svy = g.kp * (rx - px), g.kp * (ry - py)
        if g.velocity_feedforward:
            svx, svy = svx + rvx, svy + rvy
        speed = math.hypot(svx, svy)
        if speed > g.max_speed:
            svx, svy = svx * g.max_speed / speed, svy * g.max_speed / speed

        # The acceleration feed-forward, through the attitude lag's inverse.
        ffx = ffy = 0.0
        if g.acceleration_feedforward:
            ffx, ffy = rax, ray
            previous, previous_jerk = self._previous_acceleration, self._previous_jerk
            if previous is not None and dt > 0.0:
                jx, jy = (rax - previous[0]) / dt, (ray - previous[1]) / dt
                ffx += self._c_jerk * jx
                ffy += self._c_jerk * jy
                if previous_jerk is not None:  # a snap needs two differences
                    ffx += self._c_snap * (jx - previous_jerk[0]) / dt
                    ffy += self._c_snap * (jy - previous_jerk[1]) / dt
                self._previous_jerk = (jx, jy)
            self._previous_acceleration = (rax, ray)

        # Velocity -> acceleration setpoint (PID; D on the acceleration error, no kick from a waypoint step).
        evx, evy = svx - vx, svy - vy
        dx = dy = 0.0
        previous_v = self._previous_velocity
        vz = state.velocity[2]
        if previous_v is not None and dt > 0.0:
            mx, my, mz = (vx - previous_v[0]) / dt, (vy - previous_v[1]) / dt, (vz - previous_v[2]) / dt
            dx, dy = rax - mx, ray - my
            bx, by, bz = state.thrust_axis
            if g.disturbance_observer and bz > 0.1:  # tipped over: no estimate (the last one holds)
                lift = (self.gravity + mz) / bz
                k = dt / (g.observer_time_constant + dt)
                ox, oy = self.disturbance
                self.disturbance = (ox + k * (mx - lift * bx - ox), oy + k * (my - lift * by - oy))
        self._previous_velocity = (vx, vy, vz)
        ix, iy = self.integral
        ox, oy = self.disturbance
        ax = g.vel_kp * evx + g.vel_ki * ix + g.vel_kd * dx + ffx - ox
        ay = g.vel_kp * evy + g.vel_ki * iy + g.vel_kd * dy + ffy - oy
        vertical = self.gravity + raz if g.acceleration_feedforward else self.gravity
        vertical = max(vertical, 0.1 * self.gravity)  # a thrust that points up, whatever the reference says
        limit = vertical * self._tan_tilt
        norm = math.hypot(ax, ay)
        self.saturated = norm > limit
        if self.saturated:
            ax, ay = ax * limit / norm, ay * limit / norm
        # Anti-windup: integrate unless the output is saturated and the error pushes it further out.
        if g.vel_ki > 0.0 and dt > 0.0 and not (self.saturated and evx * ax + evy * ay > 0.0):
            ix, iy = ix + evx * dt, iy + evy * dt
            bound = g.vel_integral_limit
            if bound is not None:
                ix, iy = min(max(ix, -bound), bound), min(max(iy, -bound), bound)
            self.integral = [ix, iy]

        # Acceleration -> the thrust direction's roll and pitch in the vehicle's heading frame.
        c, s = math.cos(state.yaw), math.sin(state.yaw)
        hx, hy = c * ax + s * ay, -s * ax + c * ay
        pitch = math.atan2(hx, vertical)
        roll = math.atan2(-hy, math.hypot(hx, vertical))

        self.velocity_setpoint = (svx, svy)
        self.acceleration_setpoint = (ax, ay)
        self.feedforward = (ffx, ffy)
        return Setpoint(z=rz, roll=roll, pitch=pitch, yaw=reference.yaw)
