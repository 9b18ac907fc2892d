"""A listener node that keeps every message of a run, for progress, summaries and tests.

It subscribes like any other client of the contract, so what it holds is what
went over the wire. Re-sent lockstep steps arrive twice; ``Record`` keeps the
first of each stamp and counts the rest. With several vehicles it keeps one
Record per vehicle namespace; /clock and sim/events are global, so every Record
shares the same clock and events.
"""

from __future__ import annotations

import math
import struct
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from rclpy.context import Context
from rclpy.serialization import deserialize_message

from quad_msgs_bridge import contract, conversions
from quad_msgs_bridge.errors import MessageError
from quad_msgs_bridge.events import EventReading, read_event
from quad_msgs_bridge.intra import ComposableNode


@dataclass
class Series:
    """One topic: stamps (ns) and one row of values per message, first of each stamp."""

    stamps: list[int] = field(default_factory=list)
    rows: list[list[float]] = field(default_factory=list)
    duplicates: int = 0  # the same stamp again: a lockstep re-send
    regressions: int = 0  # a stamp older than the newest: time went backwards
    received: int = 0

    def add(self, stamp_ns: int, row: list[float]) -> None:
        self.received += 1
        if self.stamps and stamp_ns <= self.stamps[-1]:
            if stamp_ns == self.stamps[-1]:
                self.duplicates += 1
            else:
                self.regressions += 1
            return
        self.stamps.append(stamp_ns)
        self.rows.append(row)

    @property
    def t(self) -> np.ndarray:
        return np.array(self.stamps, dtype=np.int64) * 1e-9

    @property
    def values(self) -> np.ndarray:
        return np.array(self.rows, dtype=float)


@dataclass
class Record:
    clock: Series = field(default_factory=Series)
    odom: Series = field(default_factory=Series)  # x y z, qx qy qz qw, u v w, p q r
    estimate: Series = field(default_factory=Series)  # qx qy qz qw of imu/data
    motor_speeds: Series = field(default_factory=Series)  # rad/s
    command: Series = field(default_factory=Series)  # rad/s
    setpoint: Series = field(default_factory=Series)  # z, qx qy qz qw
    reference: Series = field(default_factory=Series)  # command/trajectory: x y z, yaw, vx vy vz, ax ay az
    clock_raw: list[int] = field(default_factory=list)  # every /clock message, re-sends included
    events: list[EventReading] = field(default_factory=list)  # sim/events, in arrival order
    # Per command (the first of each stamp), as it arrived here: its stamp (ns), how many steps the
    # newest /clock was past it, and the wall ms since that step's /clock arrived (None if unseen).
    latency: list[tuple[int, float, float | None]] = field(default_factory=list)


_STAMP = struct.Struct("<iI")
# Steps whose /clock arrival is remembered: a command later than this is counted, without its ms.
CLOCK_MEMORY = 5000


class Monitor(ComposableNode):
    """Keeps what it is shown of a run: per vehicle a Record, and each command's lateness.

    Over DDS (its own process) it keeps the serialized messages and decodes them when
    asked: the observer shares two cores with the lockstep chain and should slow it as
    little as it can. On the intra-process path it takes the message objects and keeps
    their rows at once, cheaper than serialising for it. /clock, small and needed for the
    progress line, is decoded at once either way.
    """

    def __init__(
        self,
        name: str = "quadsim_monitor",
        *,
        context: Context | None = None,
        namespaces: Sequence[str] = ("",),
        raw: bool = True,
    ) -> None:
        """``raw``: keep serialized messages and decode them when asked (a monitor in its own
        process, over DDS); False: take message objects and keep their rows at once (a monitor
        on the intra-process path, where serialising for it would be the dearer way)."""
        super().__init__(name, context=context)
        if not namespaces:
            raise ValueError("a monitor needs at least one vehicle namespace ('' for the lone vehicle)")
        first = Record()
        # When each step's /clock arrived (monotonic s), for the lateness of its command.
        self._clock_wall: dict[int, float] = {}
        self._clock_order: deque[int] = deque()
        self._newest_clock = -1
        self.period_ns = 2_000_000  # the step, from consecutive /clock stamps
        self._lateness_seen: dict[str, int] = {}
        self._records = {
            ns: first if i == 0 else Record(clock=first.clock, clock_raw=first.clock_raw, events=first.events)
            for i, ns in enumerate(namespaces)
        }
        self._record = first
        # Wall clock of the first and the latest /clock message: the run's pace.
        self.first_wall: float | None = None
        self.last_wall: float | None = None
        self._pending: list[tuple[Record, Callable[[Record, Any], None], Any, bytes]] = []
        self.events_received = 0  # sim/events messages, a malformed one included
        self.create_subscription(contract.CLOCK.msg_type, contract.CLOCK.name, self._on_clock, contract.OBSERVER)
        # Few and wanted at once (fly reports them as they come): decoded on arrival.
        self.create_subscription(contract.EVENTS.msg_type, contract.EVENTS.name, self._on_event, contract.OBSERVER)
        for ns, record in self._records.items():
            for topic, handler in (
                (contract.ODOM, _on_odom),
                (contract.IMU, _on_estimate),
                (contract.MOTOR_SPEEDS, _on_speeds),
                (contract.MOTOR_COMMAND, _on_command),
                (contract.SETPOINT, _on_setpoint),
                (contract.TRAJECTORY, _on_reference),
            ):
                name = f"{ns}/{topic.name}" if ns else topic.name
                timed = topic is contract.MOTOR_COMMAND  # its lateness is taken as it arrives
                if raw:
                    keep = self._keep(record, handler, topic.msg_type, timed=timed)
                    self.create_subscription(topic.msg_type, name, keep, contract.OBSERVER, raw=True)
                else:
                    take = self._timed(record, handler) if timed else _at_once(record, handler)
                    self.create_subscription(topic.msg_type, name, take, contract.OBSERVER)

    def _keep(
        self, record: Record, handler: Callable[[Record, Any], None], msg_type: Any, *, timed: bool = False
    ) -> Callable[[bytes], None]:
        pending = self._pending
        arrived = self._arrived

        def keep(data: bytes) -> None:
            pending.append((record, handler, msg_type, data))

        def keep_timed(data: bytes) -> None:
            # The header's stamp is the first field of the CDR payload: read without decoding.
            sec, nanosec = _STAMP.unpack_from(data, 4)
            arrived(record, sec * 1_000_000_000 + nanosec)
            pending.append((record, handler, msg_type, data))

        return keep_timed if timed else keep

    def _timed(self, record: Record, handler: Callable[[Record, Any], None]) -> Callable[[Any], None]:
        arrived = self._arrived

        def take(msg: Any) -> None:
            stamp = msg._header._stamp  # the slots behind the properties (see the handlers)
            arrived(record, stamp._sec * 1_000_000_000 + stamp._nanosec)
            handler(record, msg)

        return take

    def _arrived(self, record: Record, stamp_ns: int) -> None:
        """A command for the step stamp_ns arrived now: how far behind the newest step it is."""
        latency = record.latency
        if latency and stamp_ns <= latency[-1][0]:
            return  # an answer to a re-sent step, or out of order: the first one counts
        clock_wall = self._clock_wall.get(stamp_ns)
        ms = None if clock_wall is None else (time.monotonic() - clock_wall) * 1e3
        steps = max(self._newest_clock - stamp_ns, 0) / self.period_ns
        latency.append((stamp_ns, steps, ms))

    def recent_lateness(self) -> list[tuple[int, float, float | None]]:
        """Every vehicle's command lateness entries since the previous call (for warnings while flying)."""
        entries = []
        for ns, record in self._records.items():
            seen = self._lateness_seen.get(ns, 0)
            entries += record.latency[seen:]
            self._lateness_seen[ns] = len(record.latency)
        return entries

    def _decode(self) -> None:
        # Take a prefix, not the whole list: an executor thread may append meanwhile.
        n = len(self._pending)
        batch = self._pending[:n]
        del self._pending[:n]
        for record, handler, msg_type, data in batch:
            handler(record, deserialize_message(data, msg_type))

    @property
    def record(self) -> Record:
        """Everything received so far, decoded: the first (or only) vehicle's."""
        self._decode()
        return self._record

    @property
    def records(self) -> dict[str, Record]:
        """Everything received so far, decoded, by vehicle namespace ('' for a lone vehicle)."""
        self._decode()
        return dict(self._records)

    @property
    def received(self) -> int:
        """Messages received so far, re-sends included (cheap: decodes nothing)."""
        per_vehicle = sum(
            x.received
            for r in self._records.values()
            for x in (r.odom, r.estimate, r.motor_speeds, r.command, r.setpoint, r.reference)
        )
        return len(self._pending) + self._record.clock.received + per_vehicle

    def topic_counts(self) -> dict[str, int]:
        """Every topic this listener subscribes, by its absolute name: the messages it received,
        re-sends and repeated stamps included (what to compare with what the publisher sent)."""
        self._decode()
        counts = {"/" + contract.CLOCK.name.lstrip("/"): self._record.clock.received}
        counts["/" + contract.EVENTS.name.lstrip("/")] = self.events_received
        for ns, record in self._records.items():
            for topic, series in (
                (contract.ODOM, record.odom),
                (contract.IMU, record.estimate),
                (contract.MOTOR_SPEEDS, record.motor_speeds),
                (contract.MOTOR_COMMAND, record.command),
                (contract.SETPOINT, record.setpoint),
                (contract.TRAJECTORY, record.reference),
            ):
                counts[f"/{ns}/{topic.name}" if ns else f"/{topic.name}"] = series.received
        return counts

    @property
    def sim_time(self) -> float:
        stamps = self._record.clock.stamps
        return stamps[-1] * 1e-9 if stamps else 0.0

    def _on_clock(self, msg: object) -> None:
        ns = conversions.stamp_to_ns(msg.clock)  # type: ignore[attr-defined]
        self.last_wall = now = time.monotonic()
        if self.first_wall is None:
            self.first_wall = now
        self._record.clock_raw.append(ns)
        self._record.clock.add(ns, [])
        if ns > self._newest_clock:
            if self._newest_clock >= 0:
                self.period_ns = ns - self._newest_clock
            self._newest_clock = ns
            self._clock_wall[ns] = now
            order = self._clock_order
            order.append(ns)
            if len(order) > CLOCK_MEMORY:
                del self._clock_wall[order.popleft()]

    @property
    def events(self) -> list[EventReading]:
        return self._record.events

    def _on_event(self, msg: object) -> None:
        self.events_received += 1
        try:
            self._record.events.append(read_event(msg))
        except MessageError as exc:
            self.get_logger().warning(f"{contract.EVENTS.name}: {exc}")


def _at_once(record: Record, handler: Callable[[Record, Any], None]) -> Callable[[Any], None]:
    def keep(msg: Any) -> None:
        handler(record, msg)

    return keep


# The handlers read rosidl's slots (field x lives in _x) rather than its properties: they run for
# every message of a run, and a property call costs more than the number it returns.


def _on_odom(record: Record, msg: Any) -> None:
    # Raw fields, not odometry_values: a monitor must keep even a NaN it is shown.
    pose, twist = msg._pose._pose, msg._twist._twist
    p, q, v, w = pose._position, pose._orientation, twist._linear, twist._angular
    row = [p._x, p._y, p._z, q._x, q._y, q._z, q._w, v._x, v._y, v._z, w._x, w._y, w._z]
    record.odom.add(conversions.stamp_to_ns(msg._header._stamp), row)


def _on_estimate(record: Record, msg: Any) -> None:
    q = msg._orientation
    record.estimate.add(conversions.stamp_to_ns(msg._header._stamp), [q._x, q._y, q._z, q._w])


def _on_speeds(record: Record, msg: Any) -> None:
    record.motor_speeds.add(conversions.stamp_to_ns(msg._header._stamp), msg._velocity.tolist())


def _on_command(record: Record, msg: Any) -> None:
    record.command.add(conversions.stamp_to_ns(msg._header._stamp), msg._velocity.tolist())


def _on_setpoint(record: Record, msg: Any) -> None:
    pose = msg._pose
    q = pose._orientation
    record.setpoint.add(conversions.stamp_to_ns(msg._header._stamp), [pose._position._z, q._x, q._y, q._z, q._w])


def _on_reference(record: Record, msg: Any) -> None:
    # The first point of the first joint, as position_node reads it; velocity and acceleration may be absent.
    points = msg._points
    if not points or not points[0]._transforms:
        record.reference.received += 1  # no point to keep, but received all the same
        return
    point = points[0]
    tf = point._transforms[0]
    p, q = tf._translation, tf._rotation
    yaw = math.atan2(2.0 * (q._w * q._z + q._x * q._y), q._w * q._w + q._x * q._x - q._y * q._y - q._z * q._z)
    row = [p._x, p._y, p._z, yaw]
    for twists in (point._velocities, point._accelerations):
        v = twists[0]._linear if twists else None
        row += [v._x, v._y, v._z] if v is not None else [0.0, 0.0, 0.0]
    record.reference.add(conversions.stamp_to_ns(msg._header._stamp), row)
