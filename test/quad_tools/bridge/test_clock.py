"""The bridge's time comes from the /clock bytes themselves (quad_msgs_bridge.cdr.clock_ns), as rclpy writes them."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock

from quad_msgs_bridge.cdr import clock_ns


def clock(sec: int, nanosec: int) -> bytes:
    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = sec, nanosec
    return bytes(serialize_message(msg))


def test_the_header_then_sec_then_nanosec() -> None:
    data = clock(6, 2_000_000)
    assert data[:4] == b"\x00\x01\x00\x00"  # CDR little endian
    assert clock_ns(data) == 6_002_000_000


@given(st.integers(0, 2**31 - 1), st.integers(0, 999_999_999))
def test_any_sim_time(sec: int, nanosec: int) -> None:
    assert clock_ns(clock(sec, nanosec)) == sec * 1_000_000_000 + nanosec


def test_bytes_after_the_payload_are_ignored() -> None:
    # DDS may pad a sample to a multiple of 4; the time is the first 8 bytes after the header.
    assert clock_ns(clock(1, 5) + bytes(4)) == 1_000_000_005


@pytest.mark.parametrize(
    "data",
    [b"", clock(1, 0)[:11], b"\x00\x00\x00\x00" + bytes(8)],
    ids=["empty", "cut-short", "big-endian"],
)
def test_what_is_not_a_clock_is_refused(data: bytes) -> None:
    with pytest.raises(ValueError, match="not a little-endian CDR Clock"):
        clock_ns(data)
