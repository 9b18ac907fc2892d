"""The bundled position references: waypoint steps, a circle, a figure eight, minimum-snap paths.

Each implements quad_controller.reference.Reference, and ``derivatives(t, order)`` gives
position and its derivatives up to snap (order 4), which the tests and the docs' linear model
use; the reference message itself carries position, velocity and acceleration.

The periodic curves start at rest: their phase speeds up from 0 to its final rate over a ramp
of ``ramp`` s along a degree-7 smoothstep, so velocity, acceleration, jerk and snap are all
continuous. Because the smoothstep is symmetric, the phase after the ramp is exactly
omega (t - ramp / 2): the curve's own equation with a delay of half the ramp.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from quad_msgs_bridge.rotations import wrap_angle

from .errors import ControllerError
from .min_snap import PolynomialPath, minimum_snap, segment_times
from .reference import ReferencePoint, Vec3

Derivatives = list[Vec3]  # position, velocity, acceleration, jerk, snap (as many as asked)
_ZERO: Vec3 = (0.0, 0.0, 0.0)


def _point(d: Derivatives, yaw: float, yaw_rate: float = 0.0) -> ReferencePoint:
    return ReferencePoint(d[0], d[1], d[2], yaw, yaw_rate)


# -- the phase of a periodic curve --------------------------------------------------------------


def _smoothstep_derivatives(u: float) -> tuple[float, float, float, float, float]:
    """S(u) = integral of the degree-7 smoothstep s(u), then s, s', s'', s''' (u in [0, 1])."""
    u2 = u * u
    u3 = u2 * u
    u4 = u3 * u
    S = u4 * u * (7.0 - 14.0 * u + 10.0 * u2 - 2.5 * u3)
    s = u4 * (35.0 - 84.0 * u + 70.0 * u2 - 20.0 * u3)
    s1 = u3 * (140.0 - 420.0 * u + 420.0 * u2 - 140.0 * u3)
    s2 = u2 * (420.0 - 1680.0 * u + 2100.0 * u2 - 840.0 * u3)
    s3 = u * (840.0 - 5040.0 * u + 8400.0 * u2 - 4200.0 * u3)
    return S, s, s1, s2, s3


def phase(t: float, rate: float, ramp: float) -> tuple[float, float, float, float, float]:
    """theta and its first four time derivatives: rate (rad/s) reached over ``ramp`` s from rest."""
    if t <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0
    if t >= ramp:
        return rate * (t - 0.5 * ramp), rate, 0.0, 0.0, 0.0
    S, s, s1, s2, s3 = _smoothstep_derivatives(t / ramp)
    return rate * ramp * S, rate * s, rate * s1 / ramp, rate * s2 / ramp**2, rate * s3 / ramp**3


def _chain(f: Callable[[float, int], Vec3], th: tuple[float, float, float, float, float], order: int) -> Derivatives:
    """Faa di Bruno up to the 4th derivative of t -> f(theta(t)); f(theta, k) is the k-th derivative in theta."""
    theta, d1, d2, d3, d4 = th
    fk = [f(theta, k) for k in range(order + 1)]

    def comb(*terms: tuple[float, int]) -> Vec3:
        x = y = z = 0.0
        for weight, k in terms:
            if weight:
                x += weight * fk[k][0]
                y += weight * fk[k][1]
                z += weight * fk[k][2]
        return (x, y, z)

    out = [fk[0]]
    if order >= 1:
        out.append(comb((d1, 1)))
    if order >= 2:
        out.append(comb((d1 * d1, 2), (d2, 1)))
    if order >= 3:
        out.append(comb((d1**3, 3), (3.0 * d1 * d2, 2), (d3, 1)))
    if order >= 4:
        out.append(comb((d1**4, 4), (6.0 * d1 * d1 * d2, 3), (3.0 * d2 * d2 + 4.0 * d1 * d3, 2), (d4, 1)))
    return out


@dataclass(frozen=True)
class PeriodicCurve:
    """A closed curve flown at a constant phase rate after a smooth start from rest."""

    shape: Callable[[float, int], Vec3]  # theta, k -> the k-th derivative of the point at theta (m)
    rate: float  # rad/s of the phase after the ramp (negative: the other way round)
    ramp: float  # s, from rest to the full rate
    duration: float  # s
    yaw: float = 0.0  # rad, held

    @property
    def period(self) -> float:
        """s per lap once at full rate."""
        return 2.0 * math.pi / abs(self.rate)

    @property
    def first_lap_end(self) -> float:
        """s: the end of the first whole lap (the phase reaches 2 pi)."""
        return self.period + 0.5 * self.ramp

    def derivatives(self, t: float, order: int = 2) -> Derivatives:
        if t >= self.duration:  # held where it stopped, as ``at`` holds it
            return [_chain(self.shape, phase(self.duration, self.rate, self.ramp), 0)[0]] + [_ZERO] * order
        return _chain(self.shape, phase(t, self.rate, self.ramp), order)

    def at(self, t: float) -> ReferencePoint:
        if t >= self.duration:  # the reference stops where it is and holds
            return ReferencePoint(self.derivatives(self.duration, 0)[0], _ZERO, _ZERO, self.yaw)
        # derivatives(t, 2) written out: the trajectory node asks for it on every step.
        theta, d1, d2, _, _ = phase(t, self.rate, self.ramp)
        shape = self.shape
        f1, f2 = shape(theta, 1), shape(theta, 2)
        d11 = d1 * d1
        return ReferencePoint(
            shape(theta, 0),
            (d1 * f1[0], d1 * f1[1], d1 * f1[2]),
            (d11 * f2[0] + d2 * f1[0], d11 * f2[1] + d2 * f1[1], d11 * f2[2] + d2 * f1[2]),
            self.yaw,
        )

    def held_over(self, t: float) -> tuple[float, float]:
        return (self.duration, math.inf) if t >= self.duration else (t, t)


def _cos_sin(angle: float, k: int) -> tuple[float, float]:
    """The k-th derivative of (cos, sin) at angle: a quarter turn per derivative."""
    a = angle + 0.5 * math.pi * k
    return math.cos(a), math.sin(a)


def circle(
    *,
    center: tuple[float, float],
    radius: float,
    altitude: float,
    speed: float,
    clockwise: bool,
    ramp: float,
    duration: float,
    yaw: float = 0.0,
) -> PeriodicCurve:
    """Radius m around center at altitude, speed m/s along the circle, starting at (cx + r, cy)."""
    cx, cy = center
    sign = -1.0 if clockwise else 1.0

    def shape(theta: float, k: int) -> Vec3:
        c, s = _cos_sin(theta, k)
        if k == 0:
            return (cx + radius * c, cy + radius * s, altitude)
        return (radius * c, radius * s, 0.0)

    return PeriodicCurve(shape, sign * speed / radius, ramp, duration, yaw)


def figure_eight(
    *,
    center: tuple[float, float],
    width: float,
    altitude: float,
    speed: float,
    ramp: float,
    duration: float,
    yaw: float = 0.0,
) -> PeriodicCurve:
    """A lemniscate of Gerono: x = cx + (w/2) sin theta, y = cy + (w/4) sin 2 theta, at ``speed`` m/s on average.

    It starts at its crossing point, the centre, heading towards +x and +y.
    """
    cx, cy = center
    a = 0.5 * width

    def shape(theta: float, k: int) -> Vec3:
        _, s1 = _cos_sin(theta, k)
        _, s2 = _cos_sin(2.0 * theta, k)
        if k == 0:
            return (cx + a * s1, cy + 0.5 * a * s2, altitude)
        return (a * s1, 0.5 * a * (2.0**k) * s2, 0.0)

    # The lap's length by the midpoint rule (the curve is smooth: 2000 pieces give 1e-7 relative).
    n = 2000
    h = 2.0 * math.pi / n
    length = sum(math.hypot(*shape((i + 0.5) * h, 1)[:2]) * h for i in range(n))
    return PeriodicCurve(shape, 2.0 * math.pi * speed / length, ramp, duration, yaw)


# -- waypoints ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Waypoint:
    """RotorS's waypoint: held for ``wait`` s (waypoint_publisher_file's wait_time)."""

    wait: float  # s
    position: Vec3  # m, world
    yaw: float  # rad


@dataclass(frozen=True)
class WaypointSteps:
    """Waypoint i is the reference from the sum of the earlier waits for its own wait (RotorS's way)."""

    waypoints: tuple[Waypoint, ...]

    def __post_init__(self) -> None:
        if not self.waypoints:
            raise ControllerError("a waypoint list needs at least one waypoint")
        starts = [0.0]
        for w in self.waypoints[:-1]:
            starts.append(starts[-1] + w.wait)
        object.__setattr__(self, "starts", tuple(starts))

    @property
    def duration(self) -> float:
        return sum(w.wait for w in self.waypoints)

    def index(self, t: float) -> int:
        """The waypoint in force at t (the last one holds after the end)."""
        return max(bisect.bisect_right(self.starts, t) - 1, 0)  # type: ignore[attr-defined]

    def at(self, t: float) -> ReferencePoint:
        w = self.waypoints[self.index(t)]
        return ReferencePoint(w.position, _ZERO, _ZERO, w.yaw)

    def held_over(self, t: float) -> tuple[float, float]:
        i = self.index(t)
        starts: tuple[float, ...] = self.starts  # type: ignore[attr-defined]
        return starts[i], (starts[i + 1] if i + 1 < len(starts) else math.inf)

    def derivatives(self, t: float, order: int = 2) -> Derivatives:
        return [self.waypoints[self.index(t)].position] + [_ZERO] * order


@dataclass(frozen=True)
class SmoothedWaypoints:
    """Hover at the first waypoint for its wait, fly a minimum-snap path through the rest, hold the last.

    The pieces' durations come from an average speed; the inner waypoints are flown through,
    so their wait times do not count (the last one's does: the hold at the end).
    """

    first: Waypoint
    path: PolynomialPath
    yaws: tuple[float, ...]  # rad at each waypoint of the path
    last_wait: float  # s

    @property
    def start(self) -> float:
        return self.first.wait

    @property
    def duration(self) -> float:
        return self.first.wait + self.path.duration + self.last_wait

    def derivatives(self, t: float, order: int = 2) -> Derivatives:
        return self.path.derivatives(t - self.start, order)

    def _yaw(self, tau: float) -> tuple[float, float]:
        times = self.path.times
        if tau <= 0.0 or tau >= times[-1]:
            return (self.yaws[0] if tau <= 0.0 else self.yaws[-1]), 0.0
        i = min(bisect.bisect_right(times, tau) - 1, len(times) - 2)
        T = times[i + 1] - times[i]
        _, s, s1, _, _ = _smoothstep_derivatives((tau - times[i]) / T)
        change = wrap_angle(self.yaws[i + 1] - self.yaws[i])
        # s goes 0 -> 1 over the piece: yaw moves with it, its rate s' / T.
        return wrap_angle(self.yaws[i] + change * s), change * s1 / T

    def at(self, t: float) -> ReferencePoint:
        tau = t - self.start
        yaw, rate = self._yaw(tau)
        if tau <= 0.0:
            return ReferencePoint(self.first.position, _ZERO, _ZERO, self.first.yaw)
        return _point(self.path.derivatives(tau), yaw, rate)

    def held_over(self, t: float) -> tuple[float, float]:
        if t < self.start:
            return 0.0, self.start
        end = self.start + self.path.duration
        return (end, math.inf) if t >= end else (t, t)


def smoothed(waypoints: Sequence[Waypoint], speed: float) -> SmoothedWaypoints:
    """The minimum-snap version of ``waypoints`` at an average ``speed`` (m/s)."""
    if len(waypoints) < 2:
        raise ControllerError("smoothing needs at least two waypoints")
    points = [w.position for w in waypoints]
    path = minimum_snap(points, segment_times(points, speed))
    return SmoothedWaypoints(waypoints[0], path, tuple(w.yaw for w in waypoints), waypoints[-1].wait)


@dataclass(frozen=True)
class MinimumSnap:
    """A minimum-snap path through waypoints from rest to rest, then held (a scenario's ``min_snap``)."""

    path: PolynomialPath
    yaw: float
    duration: float  # s, the path's own time and any hold after it

    def derivatives(self, t: float, order: int = 2) -> Derivatives:
        return self.path.derivatives(t, order)

    def at(self, t: float) -> ReferencePoint:
        return _point(self.path.derivatives(t), self.yaw)

    def held_over(self, t: float) -> tuple[float, float]:
        return (self.path.duration, math.inf) if t >= self.path.duration else (t, t)
