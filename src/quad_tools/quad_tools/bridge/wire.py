"""The binary frames of the Foxglove WebSocket protocol the bridge sends, decoded (for clients and tests).

Only the two opcodes the bridge produces: message data (0x01: u32 subscription id, u64 log time,
the payload) and time (0x02: u64 ns), little endian. The bridge itself never decodes a frame;
foxglove-sdk writes them.
"""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass
from typing import Any

MESSAGE_DATA = 0x01
TIME = 0x02
SUBPROTOCOL = "foxglove.sdk.v1"

_MESSAGE_HEADER = struct.Struct("<BIQ")
_TIME = struct.Struct("<BQ")


@dataclass(frozen=True)
class MessageFrame:
    subscription: int
    log_time: int  # ns
    data: bytes  # the message as the channel's encoding has it: CDR here


@dataclass(frozen=True)
class TimeFrame:
    time: int  # ns


def decode_frame(frame: bytes) -> MessageFrame | TimeFrame:
    """One binary frame; ValueError for an opcode the bridge does not send or a frame cut short."""
    if not frame:
        raise ValueError("empty binary frame")
    op = frame[0]
    if op == MESSAGE_DATA:
        if len(frame) < _MESSAGE_HEADER.size:
            raise ValueError(
                f"message data frame of {len(frame)} bytes, shorter than its {_MESSAGE_HEADER.size}-byte header"
            )
        _, subscription, log_time = _MESSAGE_HEADER.unpack_from(frame)
        return MessageFrame(subscription, log_time, bytes(frame[_MESSAGE_HEADER.size :]))
    if op == TIME:
        if len(frame) != _TIME.size:
            raise ValueError(f"time frame of {len(frame)} bytes, not {_TIME.size}")
        return TimeFrame(_TIME.unpack(frame)[1])
    raise ValueError(f"unknown binary opcode 0x{op:02x}")


def subscribe(subscriptions: dict[int, int]) -> str:
    """The text message that subscribes: subscription id -> channel id."""
    return json.dumps(
        {"op": "subscribe", "subscriptions": [{"id": s, "channelId": c} for s, c in subscriptions.items()]}
    )


def advertised(text: str) -> dict[str, dict[str, Any]]:
    """Topic -> channel record of an ``advertise`` text message; {} for any other op."""
    message = json.loads(text)
    if message.get("op") != "advertise":
        return {}
    return {channel["topic"]: channel for channel in message["channels"]}
