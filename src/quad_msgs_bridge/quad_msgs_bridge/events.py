"""Run events (a crash, a flip, a controller that stopped answering) as diagnostic_msgs.

An event is a DiagnosticArray with one DiagnosticStatus: the header carries the
sim time, ``name`` the kind (contract.EVENT_*), ``message`` one human line and
``values`` the numbers behind it. A standard type, so ``ros2 topic echo`` and
any diagnostics tool read it without our code.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from .conversions import ns_to_stamp, stamp_to_ns
from .errors import MessageError


class EventLevel(enum.IntEnum):
    OK = 0
    WARN = 1
    ERROR = 2


@dataclass(frozen=True)
class EventReading:
    stamp_ns: int
    name: str
    level: EventLevel
    message: str
    values: Mapping[str, str]


def event_msg(
    *,
    stamp_ns: int,
    name: str,
    level: EventLevel,
    message: str,
    values: Mapping[str, object] | None = None,
    source: str = "sim_node",
) -> DiagnosticArray:
    status = DiagnosticStatus(level=bytes([int(level)]), name=name, message=message, hardware_id=source)
    status.values = [KeyValue(key=str(k), value=_text(v)) for k, v in (values or {}).items()]
    msg = DiagnosticArray()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.status = [status]
    return msg


def _text(value: object) -> str:
    return f"{value:.6g}" if isinstance(value, float) else str(value)


def read_event(msg: DiagnosticArray) -> EventReading:
    if len(msg.status) != 1:
        raise MessageError(f"an event holds exactly one DiagnosticStatus, got {len(msg.status)}")
    status = msg.status[0]
    level_byte = status.level[0] if isinstance(status.level, bytes) else int(status.level)
    try:
        level = EventLevel(level_byte)
    except ValueError:
        raise MessageError(f"event {status.name!r}: unknown level {level_byte}") from None
    if not status.name:
        raise MessageError("an event needs a name (its kind)")
    values = {kv.key: kv.value for kv in status.values}
    return EventReading(stamp_to_ns(msg.header.stamp), status.name, level, status.message, values)
