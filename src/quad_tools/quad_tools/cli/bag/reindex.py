"""``quadsim bag reindex DIR``: make a bag cut off by a crash readable again.

A recorder killed with SIGKILL leaves an MCAP file without its summary (no
Statistics, which rosbag2 Jazzy's reader needs) and no metadata.yaml, and the
last record may be half written. This verb reads the data section with the
mcap library's non-seeking StreamReader, up to the last complete top-level
record (so a torn chunk is dropped whole, never half-decoded), and writes the
recovered schemas, channels and messages into a complete MCAP with a summary
and a version 9 metadata.yaml, through the same rosbags writer the recorder uses.
"""

from __future__ import annotations

import argparse
import os
import shutil
import struct
import sys
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from mcap.exceptions import McapError
from mcap.records import Channel, Footer, Message, Schema
from mcap.stream_reader import StreamReader
from rosbags.interfaces import Qos
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.errors import ReaderError
from rosbags.rosbag2.metadata import parse_qos

from quad_tools.bag.bagfile import METADATA, BagInfo, bag_dir, load
from quad_tools.bag.recorder import schema_for
from quad_tools.errors import CliError

MAGIC = b"\x89MCAP0\r\n"
RECORD_HEADER = 9  # opcode (1 byte) + length (8 bytes)
FOOTER_OPCODE = 0x02
NO_HASH = "RIHS01_" + "0" * 64


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", type=Path, metavar="DIR", help="the bag directory")


def complete_length(f: IO[bytes]) -> tuple[int, bool]:
    """Bytes of ``f`` that hold whole records only, and whether the footer was among them.

    Walks the top-level framing (opcode, length, body) without decoding. A
    record whose body runs past the end of the file is where the crash hit.
    """
    size = os.fstat(f.fileno()).st_size
    f.seek(0)
    if f.read(len(MAGIC)) != MAGIC:
        return 0, False
    end = len(MAGIC)
    while end + RECORD_HEADER <= size:
        f.seek(end)
        opcode, length = struct.unpack("<BQ", f.read(RECORD_HEADER))
        if end + RECORD_HEADER + length > size:
            break
        end += RECORD_HEADER + length
        if opcode == FOOTER_OPCODE:
            return end, True
    return end, False


class _Limited:
    """A read-only view of the first ``limit`` bytes of a file, for the non-seeking reader."""

    def __init__(self, f: IO[bytes], limit: int) -> None:
        self._f = f
        self._left = limit

    def read(self, n: int = -1) -> bytes:
        n = self._left if n < 0 else min(n, self._left)
        data = self._f.read(n)
        self._left -= len(data)
        return data


@dataclass
class Recovered:
    file: str
    size: int
    complete_bytes: int
    had_footer: bool
    messages: int = 0
    per_topic: dict[str, int] = field(default_factory=dict)


def records(path: Path) -> Iterator[tuple[Any, Recovered]]:
    """Schema, Channel and Message records of the whole records of ``path``, in file order."""
    with path.open("rb") as f:
        end, footer = complete_length(f)
        info = Recovered(path.name, os.fstat(f.fileno()).st_size, end, footer)
        if end == 0:
            return
        # skip_magic: our limited view ends before the closing magic of a cut-off file.
        f.seek(len(MAGIC))
        view = _Limited(f, end - len(MAGIC))
        reader = StreamReader(view, skip_magic=True)  # type: ignore[arg-type]
        stream = reader.records
        while True:
            try:
                record = next(stream)
            except StopIteration:
                return
            except (McapError, struct.error, ValueError, UnicodeDecodeError):
                # EndOfFile at the last whole record (or a chunk damaged inside): stop there.
                return
            yield record, info
            if isinstance(record, Footer):
                return


def _old_metadata(bag: Path) -> BagInfo | None:
    try:
        return load(bag)
    except CliError:
        return None


def _qos_of(channel: Channel) -> list[Qos]:
    text = channel.metadata.get("offered_qos_profiles", "")
    try:
        return parse_qos(text) if text else []
    except (ReaderError, KeyError, TypeError):
        return []


def reindex(bag: Path) -> list[Recovered]:
    """Rebuild ``bag`` in place; CliError (bag untouched) when nothing is recoverable."""
    if not bag.is_dir():
        raise CliError(f"bag {bag} does not exist" if not bag.exists() else f"{bag} is not a bag directory")
    old = _old_metadata(bag)
    names = [f for f in old.files if f.endswith(".mcap")] if old is not None else []
    if not names:
        names = sorted(p.name for p in bag.glob("*.mcap"))
    if not names:
        raise CliError(f"nothing to reindex: {bag} has no MCAP file")

    tmp_root = bag.parent / f".{bag.name}.reindex-{os.getpid()}"
    if tmp_root.exists():
        shutil.rmtree(tmp_root)
    tmp_root.mkdir()
    try:
        writer = Writer(tmp_root / bag.name, version=9, storage_plugin=StoragePlugin.MCAP)
        writer.open()
        schemas: dict[int, Schema] = {}
        connections: dict[tuple[str, int], Any] = {}  # (file, channel id) -> rosbags Connection
        topics_of: dict[tuple[str, int], str] = {}
        done: list[Recovered] = []
        for name in names:
            info: Recovered | None = None
            for record, info in records(bag / name):
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    key = (name, record.id)
                    if key in connections:
                        continue
                    schema = schemas.get(record.schema_id)
                    if schema is None or not schema.name:
                        continue  # no type: nothing a reader could do with these messages
                    connections[key] = _connection(writer, record, schema, old)
                    topics_of[key] = record.topic
                elif isinstance(record, Message):
                    key = (name, record.channel_id)
                    conn = connections.get(key)
                    if conn is None:
                        continue
                    writer.write(conn, record.log_time, record.data)
                    info.messages += 1
                    topic = topics_of[key]
                    info.per_topic[topic] = info.per_topic.get(topic, 0) + 1
            if info is not None:
                done.append(info)
            else:
                with (bag / name).open("rb") as f:
                    done.append(Recovered(name, os.fstat(f.fileno()).st_size, 0, False))
        total = sum(r.messages for r in done)
        if total == 0:
            writer.abort()
            raise CliError(
                f"nothing recoverable in {bag}: "
                + "; ".join(f"{r.file} ({r.size} bytes) holds no complete message" for r in done)
            )
        writer.close()
        new_dir = tmp_root / bag.name
        new_file = next(new_dir.glob("*.mcap"))
        # Put the rebuilt file in place first, then drop what it replaces.
        os.replace(new_file, bag / new_file.name)
        for name in names:
            if name != new_file.name:
                (bag / name).unlink(missing_ok=True)
        os.replace(new_dir / METADATA, bag / METADATA)
        return done
    finally:
        shutil.rmtree(tmp_root, ignore_errors=True)


def _connection(writer: Writer, channel: Channel, schema: Schema, old: BagInfo | None) -> Any:
    msgtype = schema.name
    msgdef = schema.data.decode(errors="replace") if schema.encoding in ("ros2msg", "ros2idl") else ""
    old_topic = old.topic(channel.topic) if old is not None else None
    rihs01 = old_topic.type_hash if old_topic is not None and old_topic.type_hash else ""
    if not rihs01:
        known = schema_for(msgtype)
        rihs01 = known[1] if known is not None else NO_HASH
    if not msgdef:
        known = schema_for(msgtype)
        msgdef = known[0] if known is not None else ""
    qos = _qos_of(channel) or (old_topic.offered_qos if old_topic is not None else [])
    return writer.add_connection(
        channel.topic,
        msgtype,
        msgdef=msgdef,
        rihs01=rihs01,
        serialization_format=channel.message_encoding or "cdr",
        offered_qos_profiles=qos,
    )


def main(args: argparse.Namespace) -> int:
    args.bag = bag_dir(args.bag)  # a run directory stands for its bag
    recovered = reindex(args.bag)
    for r in recovered:
        state = "complete" if r.had_footer else f"cut off; whole records end at byte {r.complete_bytes} of {r.size}"
        topics = ", ".join(f"{t} {n}" for t, n in sorted(r.per_topic.items())) or "none"
        print(f"{r.file}: {state}; recovered {r.messages} messages ({topics})", file=sys.stderr)
    total = sum(r.messages for r in recovered)
    print(f"Reindexed {args.bag}: {total} messages, metadata.yaml and MCAP summary rewritten", file=sys.stderr)
    return 0
