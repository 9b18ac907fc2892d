"""Appender writes the bag rosbags' Writer.write writes, byte for byte, and falls back where it cannot."""

from __future__ import annotations

from pathlib import Path

import pytest
from bagsupport import KNOWN, TYPES, read_mcap
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode
from rosbags.typesys import Stores, get_typestore

from quad_msgs_bridge import cdr
from quad_tools.bag import mcap_append
from quad_tools.bag.mcap_append import Appender

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def write(path: Path, messages: int, *, fast: bool, compression: CompressionMode | None = None) -> Appender:
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    if compression is not None:
        writer.set_compression(compression, CompressionFormat.ZSTD)
    writer.open()
    connections = {topic: writer.add_connection(topic, TYPES[topic], typestore=TYPESTORE) for topic in KNOWN}
    appender = Appender(writer)
    for i in range(messages):
        for topic, make in KNOWN.items():
            data = cdr.serialize(make(i))
            stamp = 1_000_000_000 + 2_000_000 * i + (7 if topic == "/odom" else 0)
            if fast:
                appender.append(connections[topic], stamp, data)
            else:
                writer.write(connections[topic], stamp, data)
    writer.close()
    return appender


@pytest.mark.parametrize("compression", [None, CompressionMode.STORAGE], ids=["plain", "zstd-chunks"])
@pytest.mark.parametrize("messages", [0, 1, 50, 3000])  # 3000 x 4 messages: more than one chunk
def test_the_same_bag_as_writer_write(tmp_path: Path, messages: int, compression: CompressionMode | None) -> None:
    # The same directory name: rosbags writes it into the file.
    assert write(tmp_path / "fast" / "bag", messages, fast=True, compression=compression).fast
    write(tmp_path / "plain" / "bag", messages, fast=False, compression=compression)
    fast, plain = (next((tmp_path / d / "bag").glob("*.mcap")).read_bytes() for d in ("fast", "plain"))
    if compression is None:
        assert fast == plain
    else:
        # Compressed, the fast path writes larger chunks at a higher level (COMPRESSED_CHUNK_BYTES):
        # other bytes, the same records in them.
        assert records(tmp_path / "fast" / "bag") == records(tmp_path / "plain" / "bag")
        assert len(fast) <= len(plain)
    meta = (tmp_path / "fast" / "bag" / "metadata.yaml").read_text()
    assert meta == (tmp_path / "plain" / "bag" / "metadata.yaml").read_text()
    if messages:
        # The independent mcap reader decodes zstd chunks as well as plain ones.
        counts = read_mcap(next((tmp_path / "fast" / "bag").glob("*.mcap"))).counts
        assert counts == dict.fromkeys(KNOWN, messages)
    if compression is not None and messages >= 50:
        assert b"zstd" in fast  # the chunks say how they are compressed


def records(bag: Path) -> list[tuple[str, int, int, bytes]]:
    """Every message record of a bag, in file order: topic, log and publish time, data."""
    from mcap.reader import make_reader

    with next(bag.glob("*.mcap")).open("rb") as f:
        return [
            (channel.topic, message.log_time, message.publish_time, message.data)
            for _, channel, message in make_reader(f).iter_messages(log_time_order=False)
        ]


def test_a_compressed_bag_has_larger_chunks_at_a_higher_level(tmp_path: Path) -> None:
    appender = write(tmp_path / "bag", 3000, fast=True, compression=CompressionMode.STORAGE)
    assert appender._chunk_limit == mcap_append.COMPRESSED_CHUNK_BYTES
    from mcap.reader import make_reader

    with next((tmp_path / "bag").glob("*.mcap")).open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    chunks = summary.chunk_indexes
    assert chunks and all(c.compression == "zstd" for c in chunks)
    assert max(c.uncompressed_size for c in chunks) > 2**20  # more than rosbags' 1 MB would hold


def test_a_bag_it_cannot_append_to_goes_through_writer_write(tmp_path: Path) -> None:
    appender = write(tmp_path / "compressed", 20, fast=True, compression=CompressionMode.MESSAGE)
    assert not appender.fast
    from rosbags.rosbag2 import Reader

    with Reader(tmp_path / "compressed") as reader:  # rosbag2's per-message compression: rosbags reads it
        assert {c.topic: c.msgcount for c in reader.connections} == dict.fromkeys(KNOWN, 20)


def test_the_record_layout_is_mcap_s(tmp_path: Path) -> None:
    # opcode, length, channel, sequence, log time, publish time: 1 + 8 + 2 + 4 + 8 + 8 bytes
    assert mcap_append._MESSAGE.size == 31
    assert mcap_append._MESSAGE_FIELDS == 2 + 4 + 8 + 8
