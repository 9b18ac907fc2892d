"""One message into a rosbags MCAP bag, for the cost of one struct.pack.

rosbags' Writer.write looks the connection up in a list, then its McapWriter
builds each message record with a BytesIO and four int.to_bytes calls: about
6 us a message here, and the recorder of a 16-vehicle run writes 113 messages a
step. append() does the same bookkeeping (the writer's counts and time range,
the storage's statistics, the chunk's message index) and writes the same
record bytes (test_mcap_append.py compares whole bags). It works on the rosbags
version pinned in requirements.txt; for any other layout of its classes,
Appender falls back to Writer.write.
"""

from __future__ import annotations

import functools
import struct
from typing import Any

from rosbags.rosbag2 import Writer
from rosbags.rosbag2.enums import CompressionMode
from rosbags.rosbag2.storage_mcap import McapWriter

try:  # what rosbags compresses with: the standard library's zstd from Python 3.14, its backport before
    from compression import zstd
except ImportError:
    from backports import zstd

# MCAP Message record: opcode 0x05, record length, channel id, sequence, log time, publish time.
_MESSAGE = struct.Struct("<BQHIQQ")
_MESSAGE_FIELDS = 22  # bytes of the record after its length, before the data
_OPCODE_MESSAGE = 0x05
# rosbags closes a chunk once it holds more than this (McapWriter.write).
_CHUNK_LIMIT = 2**20
# A compressed bag's chunks: 8 MB at zstd level 9, where rosbags writes 1 MB at level 3. Measured on
# the camera test's bag (17.9 MB of 320x240 colour and 32FC1 depth): 2.74x at 1 MB and level 3,
# 3.35x at 8 MB and level 9 (0.33 s for it all, against 0.07 s); consecutive frames fall into one
# chunk and one zstd window then, and that is what repeats in them.
COMPRESSED_CHUNK_BYTES = 8 * 2**20
COMPRESSED_LEVEL = 9


class Appender:
    """Writes messages into ``writer`` (an open rosbags MCAP Writer, its chunks plain or zstd).

    Storage compression (MCAP's zstd chunks) leaves the message records as they are until a
    chunk closes, so the fast path holds for it too; per-message or per-file compression would
    not, and falls back to Writer.write.
    """

    def __init__(self, writer: Writer) -> None:
        self._writer = writer
        storage = writer.storage
        self._chunk_limit = _CHUNK_LIMIT
        self.fast = (
            isinstance(storage, McapWriter)
            and writer.compression_mode in (CompressionMode.NONE, CompressionMode.STORAGE)
            and all(hasattr(writer, a) for a in ("counts", "min_timestamp", "max_timestamp"))
            and all(hasattr(storage, a) for a in ("chunk", "channel_stats", "message_start_time", "message_end_time"))
        )
        self._storage: Any = storage
        mcap: Any = storage
        if self.fast and writer.compression_mode == CompressionMode.STORAGE and hasattr(mcap, "compressor"):
            mcap.compressor = functools.partial(zstd.compress, level=COMPRESSED_LEVEL)
            self._chunk_limit = COMPRESSED_CHUNK_BYTES

    def append(self, connection: Any, timestamp: int, data: bytes) -> None:
        if not self.fast:
            self._writer.write(connection, timestamp, data)
            return
        writer, storage, cid = self._writer, self._storage, connection.id
        # Writer.write's part.
        writer.counts[cid] += 1
        if timestamp < writer.min_timestamp:
            writer.min_timestamp = timestamp
        if timestamp > writer.max_timestamp:
            writer.max_timestamp = timestamp
        # McapWriter.write's part.
        if timestamp < storage.message_start_time:
            storage.message_start_time = timestamp
        if timestamp > storage.message_end_time:
            storage.message_end_time = timestamp
        storage.channel_stats[cid] += 1
        chunk = storage.chunk
        if timestamp < chunk.message_start_time:
            chunk.message_start_time = timestamp
        if timestamp > chunk.message_end_time:
            chunk.message_end_time = timestamp
        bio = chunk.bio
        chunk.msgs[cid].append((timestamp, bio.tell()))
        bio.write(_MESSAGE.pack(_OPCODE_MESSAGE, _MESSAGE_FIELDS + len(data), cid, 0, timestamp, timestamp))
        bio.write(data)
        if bio.tell() > self._chunk_limit:
            storage.close_chunk()
