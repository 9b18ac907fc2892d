"""Position references: what the outer loop follows, one point per sim time (docs/position-control.md).

A ``Reference`` gives, for any sim time t >= 0, the point the vehicle should be at: position,
velocity and acceleration in the world frame (odom, ENU) and a heading. It is what
``command/trajectory`` carries, one point per lockstep step. Every source (waypoint steps,
a circle, a figure eight, a minimum-snap path) implements the same two methods, so the
trajectory node, the feasibility check and the tests treat them alike.

ROS-free: the trajectory node turns a ReferencePoint into a MultiDOFJointTrajectory.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from quad_msgs_bridge.errors import ConfigError

Vec3 = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class ReferencePoint:
    """One point of a reference, SI, world frame (ENU)."""

    position: Vec3  # m
    velocity: Vec3  # m/s
    acceleration: Vec3  # m/s^2
    yaw: float  # rad
    yaw_rate: float = 0.0  # rad/s

    def shifted(self, offset: Vec3) -> ReferencePoint:
        """The same point moved by ``offset`` (m): a vehicle's place in a formation."""
        x, y, z = self.position
        return ReferencePoint(
            (x + offset[0], y + offset[1], z + offset[2]), self.velocity, self.acceleration, self.yaw, self.yaw_rate
        )


class PointLike(Protocol):
    """What the position loop reads of a reference point: a ReferencePoint, or a decoded message's values."""

    @property
    def position(self) -> Vec3: ...
    @property
    def velocity(self) -> Vec3: ...
    @property
    def acceleration(self) -> Vec3: ...
    @property
    def yaw(self) -> float: ...


class Reference(Protocol):
    """A position reference over sim time."""

    @property
    def duration(self) -> float:
        """s: how long the reference moves (inf: as long as the flight); after it, ``at`` holds its last point."""
        ...

    def at(self, t: float) -> ReferencePoint:
        """The point at sim time t (s, >= 0)."""
        ...

    def held_over(self, t: float) -> tuple[float, float]:
        """[start, end) in s around t over which ``at`` returns the same point; (t, t) if it moves."""
        ...


def samples(reference: Reference, *, period: float, until: float) -> list[tuple[float, ReferencePoint]]:
    """The reference every ``period`` s from 0 to ``until`` (both ends included): for checks and figures."""
    n = max(1, math.ceil(until / period))
    return [(min(i * period, until), reference.at(min(i * period, until))) for i in range(n + 1)]


def parse_offset(value: object) -> Vec3:
    """A node's ``offset`` parameter, [x, y, z] in m; ConfigError with the reason for anything else."""
    try:
        x, y, z = (float(v) for v in value)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        raise ConfigError(f"offset: expected [x, y, z] in m, got {value!r}") from None
    if not all(math.isfinite(v) for v in (x, y, z)):
        raise ConfigError(f"offset: expected finite numbers (m), got {[x, y, z]}")
    return x, y, z
