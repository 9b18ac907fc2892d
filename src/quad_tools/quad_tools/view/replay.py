"""A recorded run's bag into a recording: every message, on the sim-time timeline of its header stamps.

The bag's log times are when the recorder wrote, not what the messages describe; the header stamps
are the sim time, as the live view draws them. The same FlightLog draws both, so a replay looks
like the live view did, with every camera frame the decimation keeps (a replay waits, never drops).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from quad_msgs_bridge import contract
from quad_tools.bag.typed_reader import decode, open_bag, stamp_ns

from .log import FlightLog

RGB8, DEPTH32 = "rgb8", "32FC1"


def bag_namespaces(bag: Path) -> list[str]:
    """The vehicle namespaces of a bag, from its odom topics ('' for a lone vehicle), sorted."""
    reader = open_bag(bag)
    try:
        found = {c.topic.strip("/").rpartition("/")[0] for c in reader.connections if c.topic.endswith("/odom")}
    finally:
        reader.close()
    return sorted(found, key=lambda ns: (len(ns), ns)) or [""]


def _handlers(log: FlightLog, ns: str) -> dict[str, Callable[[Any], None]]:
    def odom(m: Any) -> None:
        p, q = m.pose.pose.position, m.pose.pose.orientation
        log.on_odom(ns, stamp_ns(m.header.stamp), (p.x, p.y, p.z), (q.x, q.y, q.z, q.w))

    def estimate(m: Any) -> None:
        q = m.orientation
        log.on_estimate(ns, stamp_ns(m.header.stamp), (q.x, q.y, q.z, q.w))

    def setpoint(m: Any) -> None:
        q = m.pose.orientation
        log.on_setpoint(ns, stamp_ns(m.header.stamp), m.pose.position.z, (q.x, q.y, q.z, q.w))

    def motors(m: Any) -> None:
        log.on_motors(ns, stamp_ns(m.header.stamp), [float(v) for v in m.velocity])

    def reference(m: Any) -> None:
        if m.points and m.points[0].transforms:
            p = m.points[0].transforms[0].translation
            log.on_reference(ns, stamp_ns(m.header.stamp), (p.x, p.y, p.z))

    def image(depth: bool, encoding: str) -> Callable[[Any], None]:
        def take(m: Any) -> None:
            stamp = stamp_ns(m.header.stamp)
            if m.encoding == encoding and log.wants_frame(ns, stamp, depth=depth):
                log.on_frame(ns, stamp, int(m.width), int(m.height), depth=depth, data=bytes(m.data))

        return take

    return {
        contract.ODOM.name: odom,
        contract.IMU.name: estimate,
        contract.SETPOINT.name: setpoint,
        contract.MOTOR_SPEEDS.name: motors,
        contract.TRAJECTORY.name: reference,
        contract.CAMERA_IMAGE.name: image(False, RGB8),
        contract.CAMERA_DEPTH_IMAGE.name: image(True, DEPTH32),
    }


def replay(bag: Path, log: FlightLog) -> int:
    """Feed every message of ``bag`` that the view draws into ``log``, in the bag's order; the count fed."""
    handlers: dict[str, Callable[[Any], None]] = {}
    for ns in log.vehicles:
        for relative, handler in _handlers(log, ns).items():
            handlers["/" + (f"{ns}/{relative}" if ns else relative)] = handler
    reader = open_bag(bag)
    fed = 0
    try:
        connections = [c for c in reader.connections if c.topic in handlers or c.topic == contract.CLOCK.name]
        for conn, _, raw in reader.messages(connections=connections):
            if conn.topic == contract.CLOCK.name:
                log.step()
                continue
            handlers[conn.topic](decode(raw, conn))
            fed += 1
    finally:
        reader.close()
    return fed
