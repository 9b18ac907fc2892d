"""Run events as diagnostic_msgs: write-then-read round trips and the malformed ones refused."""

from __future__ import annotations

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

from quad_msgs_bridge import contract
from quad_msgs_bridge.errors import MessageError
from quad_msgs_bridge.events import EventLevel, event_msg, read_event


def test_round_trip() -> None:
    msg = event_msg(
        stamp_ns=3_188_000_000,
        name=contract.EVENT_CRASH,
        level=EventLevel.ERROR,
        message="crash at 3.188 s",
        values={"speed": 5.2712345678, "limit": 2.0, "policy": "stop"},
    )
    assert isinstance(msg, DiagnosticArray)
    event = read_event(msg)
    assert event.stamp_ns == 3_188_000_000
    assert (event.name, event.level, event.message) == ("crash", EventLevel.ERROR, "crash at 3.188 s")
    assert event.values == {"speed": "5.27123", "limit": "2", "policy": "stop"}
    assert msg.status[0].hardware_id == "sim_node"


def test_an_event_holds_exactly_one_status() -> None:
    msg = DiagnosticArray()
    with pytest.raises(MessageError, match="exactly one DiagnosticStatus, got 0"):
        read_event(msg)
    msg.status = [DiagnosticStatus(name="a"), DiagnosticStatus(name="b")]
    with pytest.raises(MessageError, match="got 2"):
        read_event(msg)


def test_unknown_level_and_missing_name_are_refused() -> None:
    msg = DiagnosticArray(status=[DiagnosticStatus(name="crash", level=bytes([7]))])
    with pytest.raises(MessageError, match="event 'crash': unknown level 7"):
        read_event(msg)
    msg = DiagnosticArray(status=[DiagnosticStatus(name="", level=bytes([2]))])
    with pytest.raises(MessageError, match="needs a name"):
        read_event(msg)
