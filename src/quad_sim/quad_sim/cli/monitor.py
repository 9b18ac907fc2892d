"""A listener node that keeps every message of a run, for progress, summaries and tests.

It subscribes like any other client of the contract, so what it holds is what
went over the wire. Re-sent lockstep steps arrive twice; ``Record`` keeps the
first of each stamp and counts the rest.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from rclpy.context import Context
from rclpy.node import Node

from quad_msgs_bridge import contract, conversions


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
    clock_raw: list[int] = field(default_factory=list)  # every /clock message, re-sends included


class Monitor(Node):
    def __init__(self, name: str = "quadsim_monitor", *, context: Context | None = None) -> None:
        super().__init__(name, context=context)
        self.record = Record()
        # Wall clock of the first and the latest /clock message: the run's pace.
        self.first_wall: float | None = None
        self.last_wall: float | None = None
        sub = self.create_subscription
        sub(contract.CLOCK.msg_type, contract.CLOCK.name, self._on_clock, contract.OBSERVER)
        sub(contract.ODOM.msg_type, contract.ODOM.name, self._on_odom, contract.OBSERVER)
        sub(contract.IMU.msg_type, contract.IMU.name, self._on_estimate, contract.OBSERVER)
        sub(contract.MOTOR_SPEEDS.msg_type, contract.MOTOR_SPEEDS.name, self._on_speeds, contract.OBSERVER)
        sub(contract.MOTOR_COMMAND.msg_type, contract.MOTOR_COMMAND.name, self._on_command, contract.OBSERVER)
        sub(contract.SETPOINT.msg_type, contract.SETPOINT.name, self._on_setpoint, contract.OBSERVER)

    @property
    def sim_time(self) -> float:
        return self.record.clock.stamps[-1] * 1e-9 if self.record.clock.stamps else 0.0

    def _on_clock(self, msg: object) -> None:
        ns = conversions.stamp_to_ns(msg.clock)  # type: ignore[attr-defined]
        self.last_wall = time.monotonic()
        if self.first_wall is None:
            self.first_wall = self.last_wall
        self.record.clock_raw.append(ns)
        self.record.clock.add(ns, [])

    def _on_odom(self, msg: object) -> None:
        # Raw fields, not read_odometry: a monitor must keep even a NaN it is shown.
        p, q = msg.pose.pose.position, msg.pose.pose.orientation  # type: ignore[attr-defined]
        v, w = msg.twist.twist.linear, msg.twist.twist.angular  # type: ignore[attr-defined]
        row = [p.x, p.y, p.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z, w.x, w.y, w.z]
        self.record.odom.add(conversions.stamp_to_ns(msg.header.stamp), row)  # type: ignore[attr-defined]

    def _on_estimate(self, msg: object) -> None:
        q = msg.orientation  # type: ignore[attr-defined]
        self.record.estimate.add(conversions.stamp_to_ns(msg.header.stamp), [q.x, q.y, q.z, q.w])  # type: ignore[attr-defined]

    def _on_speeds(self, msg: object) -> None:
        self.record.motor_speeds.add(conversions.stamp_to_ns(msg.header.stamp), list(msg.velocity))  # type: ignore[attr-defined]

    def _on_command(self, msg: object) -> None:
        self.record.command.add(conversions.stamp_to_ns(msg.header.stamp), list(msg.velocity))  # type: ignore[attr-defined]

    def _on_setpoint(self, msg: object) -> None:
        q = msg.pose.orientation  # type: ignore[attr-defined]
        row = [msg.pose.position.z, q.x, q.y, q.z, q.w]  # type: ignore[attr-defined]
        self.record.setpoint.add(conversions.stamp_to_ns(msg.header.stamp), row)  # type: ignore[attr-defined]
