"""Crash and flip detection on the ground-truth state, one update per sensor frame.

Pure (no rclpy): the simulator node feeds it `Simulator.state` with the frame's stamp,
publishes what `update` returns and may end the run on it.

Ground contact means the lowest corner of the body box (params.body_size, centred on the
centre of mass and rotated with the body, as the URDF's collision box) is at most
CONTACT_TOLERANCE above z = 0. A CRASH is a new contact whose speed just before the
contact exceeds EventLimits.crash_speed; a FLIP is a tilt (angle between body z and world
z) beyond EventLimits.flip_tilt. Each kind is reported once until reset().

A COLLISION is the first contact of two vehicles' bodies (CollisionDetector, fed the
touching pairs the physics engine reports); each pair is reported once until reset().
"""

from __future__ import annotations

import enum
import math
import numbers
import types
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from quad_sim.errors import SimConfigError
from quad_sim.state import RigidBodyState, rotation_entries

if TYPE_CHECKING:
    from quad_msgs_bridge.vehicle import VehicleParams

NS_PER_S = 1_000_000_000

# Measured on the bundled Hummingbird (physics 500, 1000 and 2000 Hz): at rest PyBullet
# lets the box sink 0.010 mm and it never rises above z = 0, but the penetration of an
# impact (up to ~4 mm from 2 m at 1 kHz) is pushed back out and throws the box up to
# 3.3 mm above the ground (drops of up to 2 m; harder impacts make real hops of cm).
# 5 mm keeps one touchdown one contact through that recovery, and is still small: 1/12 of
# the body height, and at the 2 m/s crash speed the vehicle covers it in 2.5 ms, gaining
# about 1 % of speed, so the speed read at contact is the impact speed.
CONTACT_TOLERANCE = 5e-3  # m


class EventKind(enum.Enum):
    CRASH = "crash"  # ground contact at a speed above the crash speed
    FLIP = "flip"  # tilt (angle between body z and world z) beyond the flip tilt
    COLLISION = "collision"  # two vehicles' bodies touch (worlds of several vehicles)


def _check_limits(limits: EventLimits) -> None:
    """Raise SimConfigError naming the first bad field, its value and the allowed range."""
    crash_speed, flip_tilt = limits.crash_speed, limits.flip_tilt
    if not (_is_real(crash_speed) and math.isfinite(crash_speed) and crash_speed > 0.0):
        raise SimConfigError(f"crash_speed must be a finite speed > 0 m/s, got {crash_speed!r}")
    if not (_is_real(flip_tilt) and math.isfinite(flip_tilt) and 0.0 < flip_tilt <= math.pi):
        raise SimConfigError(f"flip_tilt must be a finite angle in (0, pi] rad, got {flip_tilt!r}")


def _is_real(value: object) -> bool:
    # numbers.Real takes numpy scalars too; bool is an int, but True m/s is a typo, not a speed.
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


@dataclass(frozen=True)
class EventLimits:
    """Thresholds of the events. flip_tilt = pi never fires (no tilt exceeds pi)."""

    crash_speed: float = 2.0  # m/s, speed just before ground contact that counts as a crash
    flip_tilt: float = math.pi / 2  # rad

    def __post_init__(self) -> None:
        _check_limits(self)


@dataclass(frozen=True)
class VehicleEvent:
    """One event. values are SI (m/s, m, rad) and read-only."""

    kind: EventKind
    stamp_ns: int
    message: str  # one human line
    values: Mapping[str, float]

    def __post_init__(self) -> None:
        # A copy behind a read-only view, so the record stays frozen all the way down.
        frozen = types.MappingProxyType({str(k): float(v) for k, v in self.values.items()})
        object.__setattr__(self, "values", frozen)


def tilt_angle(state: RigidBodyState) -> float:
    """Angle between body z and world z, rad in [0, pi]."""
    return _tilt(_rotation(state))


def lowest_point_height(state: RigidBodyState, body_size: tuple[float, float, float]) -> float:
    """World z of the lowest corner of the body box (m): z - sum_j |R[2, j]| * half_size_j."""
    return _lowest(state, _rotation(state), body_size)


# Both in plain floats from rotation_entries, the numbers state.rotation is built from: they
# run on every step of every vehicle, where a 3x3 array per call costs more than the arithmetic.


def _rotation(state: RigidBodyState) -> list[float]:
    return rotation_entries(*state.orientation.tolist())


def _tilt(r: list[float]) -> float:
    # atan2 of the body z axis's horizontal and vertical parts: accurate at every angle,
    # where acos(r[2, 2]) loses precision near 0 and pi.
    return math.atan2(math.hypot(r[2], r[5]), r[8])


def _lowest(state: RigidBodyState, r: list[float], body_size: tuple[float, float, float]) -> float:
    sx, sy, sz = body_size
    return float(state.position[2]) - (abs(r[6]) * 0.5 * sx + abs(r[7]) * 0.5 * sy + abs(r[8]) * 0.5 * sz)


class EventDetector:
    """Latched crash and flip detection over successive ground-truth states.

    The first update (after construction or reset) has no previous state: a body resting
    on the ground there is a new contact at its own, near-zero, speed, so a take-off
    scenario does not start with a crash.
    """

    def __init__(self, params: VehicleParams, *, limits: EventLimits = EventLimits()) -> None:
        self._body_size = params.body_size
        self.limits = limits
        self.reset()

    @property
    def limits(self) -> EventLimits:
        return self._limits

    @limits.setter
    def limits(self, value: EventLimits) -> None:
        if not isinstance(value, EventLimits):
            raise SimConfigError(f"limits must be an EventLimits, got {type(value).__name__}: {value!r}")
        # Again, because object.__setattr__ can change a frozen dataclass behind __post_init__.
        _check_limits(value)
        self._limits = value

    @property
    def in_contact(self) -> bool:
        """Whether the state of the last update touched the ground (False before any update)."""
        return bool(self._in_contact)

    def reset(self) -> None:
        """Forget the previous state and re-arm both kinds."""
        self._in_contact: bool | None = None  # None: no update yet
        self._speed: float | None = None
        self._reported: set[EventKind] = set()

    def update(self, stamp_ns: int, state: RigidBodyState) -> list[VehicleEvent]:
        """Events that start at this state (at most one of each kind per reset), CRASH first."""
        events: list[VehicleEvent] = []
        r = _rotation(state)  # once, for the height and the tilt
        height = _lowest(state, r, self._body_size)
        in_contact = height <= CONTACT_TOLERANCE  # False for NaN: a diverged state is no contact
        speed = math.hypot(*state.linear_velocity.tolist())  # hypot: no overflow at huge speeds
        limits = self._limits
        if in_contact and not self._in_contact and EventKind.CRASH not in self._reported:
            # "Just before" contact is the previous update: by the first frame in contact the
            # engine has usually stopped the body. The current speed counts too, so that a
            # frame that lands within the tolerance before the engine resolves the impact
            # (still at full speed) cannot hide behind a slower previous frame, and so that
            # a first update has a speed at all. max() is safe because an impact only takes
            # speed away (Bullet's restitution is 0; the reference backend zeroes it).
            impact_speed = speed if self._speed is None else max(self._speed, speed)
            if impact_speed > limits.crash_speed:
                events.append(self._crash(stamp_ns, impact_speed, height))
        tilt = _tilt(r)
        if tilt > limits.flip_tilt and EventKind.FLIP not in self._reported:
            events.append(self._flip(stamp_ns, tilt))
        self._in_contact = in_contact
        self._speed = speed
        self._reported.update(e.kind for e in events)
        return events

    def _crash(self, stamp_ns: int, speed: float, height: float) -> VehicleEvent:
        limit = self._limits.crash_speed
        message = f"crash at {_seconds(stamp_ns)}: hit the ground at {speed:.2f} m/s (limit {limit:.2f} m/s)"
        return VehicleEvent(EventKind.CRASH, stamp_ns, message, {"speed": speed, "limit": limit, "height": height})

    def _flip(self, stamp_ns: int, tilt: float) -> VehicleEvent:
        limit = self._limits.flip_tilt
        message = (
            f"flip at {_seconds(stamp_ns)}: tilted {math.degrees(tilt):.1f} deg (limit {math.degrees(limit):.1f} deg)"
        )
        return VehicleEvent(EventKind.FLIP, stamp_ns, message, {"tilt": tilt, "limit": limit})


class CollisionDetector:
    """Latched vehicle-vehicle collisions: the first contact of each pair, once per reset().

    names label the vehicles in messages (their namespaces); the relative speed is that of
    the two centres of mass at the frame of contact.
    """

    def __init__(self, names: Sequence[str]) -> None:
        self._names = tuple(names)
        self.reset()

    def reset(self) -> None:
        self._reported: set[tuple[int, int]] = set()

    def update(
        self, stamp_ns: int, pairs: Sequence[tuple[int, int]], states: Sequence[RigidBodyState]
    ) -> list[tuple[int, int, VehicleEvent]]:
        """(i, j, event) for each pair (i < j) that touches now for the first time."""
        events = []
        for i, j in sorted((min(a, b), max(a, b)) for a, b in pairs):
            if (i, j) in self._reported:
                continue
            self._reported.add((i, j))
            relative = states[i].linear_velocity - states[j].linear_velocity
            speed = math.hypot(*(float(v) for v in relative))
            a, b = self._names[i], self._names[j]
            message = f"collision at {_seconds(stamp_ns)}: {a} and {b} touched at {speed:.2f} m/s relative speed"
            values = {"relative_speed": speed, "vehicle_a": float(i), "vehicle_b": float(j)}
            events.append((i, j, VehicleEvent(EventKind.COLLISION, stamp_ns, message, values)))
        return events


class SceneryCollisionDetector:
    """Latched vehicle-scenery collisions: the first contact of each vehicle with each object, once
    per reset(). ``objects`` names the world file's objects (scenery.object_name); those named in
    ``surfaces`` (a landing pad: made to be landed on, like the ground) are not collisions."""

    def __init__(self, names: Sequence[str], objects: Sequence[str], surfaces: Sequence[str] = ()) -> None:
        self._names = tuple(names)
        self._objects = tuple(objects)
        self._surfaces = frozenset(surfaces)
        self.reset()

    def reset(self) -> None:
        self._reported: set[tuple[int, int]] = set()

    def update(
        self, stamp_ns: int, pairs: Sequence[tuple[int, int]], states: Sequence[RigidBodyState]
    ) -> list[tuple[int, VehicleEvent]]:
        """(vehicle i, event) for each (vehicle, object) pair that touches now for the first time."""
        events = []
        for i, k in sorted(pairs):
            obj = self._objects[k]
            if (i, k) in self._reported or obj in self._surfaces:
                continue
            self._reported.add((i, k))
            speed = math.hypot(*(float(v) for v in states[i].linear_velocity))
            who = self._names[i]
            message = f"collision at {_seconds(stamp_ns)}: {who} touched the world's {obj} at {speed:.2f} m/s"
            values = {"speed": speed, "vehicle": float(i), "object": float(k)}
            events.append((i, VehicleEvent(EventKind.COLLISION, stamp_ns, message, values)))
        return events


def _seconds(stamp_ns: int) -> str:
    return f"{stamp_ns / NS_PER_S:.3f} s"
