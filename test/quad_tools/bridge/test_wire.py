"""The protocol's binary frames as the bridge's clients read them: decoded, and refused when malformed."""

from __future__ import annotations

import json
import struct

import pytest

from quad_tools.bridge.wire import MessageFrame, TimeFrame, advertised, decode_frame, subscribe


def test_a_message_data_frame() -> None:
    frame = struct.pack("<BIQ", 0x01, 7, 6_002_000_000) + b"\x00\x01\x00\x00cdr"
    assert decode_frame(frame) == MessageFrame(7, 6_002_000_000, b"\x00\x01\x00\x00cdr")


def test_a_message_with_an_empty_payload() -> None:
    assert decode_frame(struct.pack("<BIQ", 0x01, 1, 0)) == MessageFrame(1, 0, b"")


def test_a_time_frame() -> None:
    assert decode_frame(struct.pack("<BQ", 0x02, 2**64 - 1)) == TimeFrame(2**64 - 1)


@pytest.mark.parametrize(
    ("frame", "match"),
    [
        (b"", "empty binary frame"),
        (b"\x01\x00\x00", "message data frame of 3 bytes, shorter than its 13-byte header"),
        (b"\x02" + bytes(4), "time frame of 5 bytes, not 9"),
        (b"\x02" + bytes(9), "time frame of 10 bytes, not 9"),
        (b"\x03" + bytes(8), "unknown binary opcode 0x03"),
    ],
    ids=["empty", "short-message", "short-time", "long-time", "opcode"],
)
def test_malformed_frames_are_refused(frame: bytes, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        decode_frame(frame)


def test_subscribe_message() -> None:
    assert json.loads(subscribe({1: 5, 2: 9})) == {
        "op": "subscribe",
        "subscriptions": [{"id": 1, "channelId": 5}, {"id": 2, "channelId": 9}],
    }


def test_advertised_channels_by_topic() -> None:
    text = json.dumps({"op": "advertise", "channels": [{"id": 3, "topic": "/odom", "encoding": "cdr"}]})
    assert advertised(text) == {"/odom": {"id": 3, "topic": "/odom", "encoding": "cdr"}}
    assert advertised(json.dumps({"op": "serverInfo", "name": "quadsim"})) == {}
