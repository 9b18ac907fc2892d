"""Open a rosbag2 directory with ``rosbags`` and decode its messages with the Jazzy typestore.

bagdata.py (a flight's series) and images.py (camera frames) read bags this way: deserialized
messages, keyed by their header stamps. bagfile.py is the other way in, for ``bag info`` and
``bag play``: the raw CDR bytes straight from the MCAP files, never deserialized.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import cache
from pathlib import Path
from typing import Any

from rosbags.interfaces import Connection
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.store import Typestore

from quad_tools.errors import CliError

from .bagfile import bag_dir


@cache
def typestore() -> Typestore:
    """The Jazzy message definitions, built once per process."""
    return get_typestore(Stores.ROS2_JAZZY)


def open_bag(path: Path) -> Reader:
    """An open reader of the bag directory ``path`` (or of a run directory's bag); CliError (one line) for
    anything that is not a readable bag."""
    path = bag_dir(path)
    if not path.exists():
        raise CliError(f"no bag at {path}: the directory does not exist")
    if not path.is_dir():
        raise CliError(f"{path} is not a bag directory (expected a rosbag2 directory with metadata.yaml)")
    if not (path / "metadata.yaml").is_file():
        raise CliError(f"{path} is not a rosbag2 bag: it has no metadata.yaml")
    try:
        reader = Reader(path)
        reader.open()
    except Exception as exc:  # rosbags raises several kinds for a broken bag
        raise CliError(f"cannot open the bag {path}: {exc}") from exc
    return reader


def stamp_ns(stamp: Any) -> int:
    """A builtin_interfaces/msg/Time as integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def format_stamp(ns: int) -> str:
    """``1_234_000_000 -> "1.234000000 s"``: exact, as the header carries it."""
    sec, nanosec = divmod(ns, 1_000_000_000)
    return f"{sec}.{nanosec:09d} s"


def checked_connections(reader: Reader, wanted: Mapping[str, str]) -> list[Connection]:
    """The reader's connections on the ``wanted`` topics (full name -> expected type); CliError for a wrong type."""
    connections = [c for c in reader.connections if c.topic in wanted]
    for conn in connections:
        expected = wanted[conn.topic]
        if conn.msgtype != expected:
            raise CliError(f"{conn.topic} in {reader.path} has type {conn.msgtype}, expected {expected}")
    return connections


def missing_topic(reader: Reader, topic: str, msgtype: str, what: str) -> CliError:
    """The error for a bag without ``topic``, naming the topics of the same type it has (a namespace mix-up)."""
    others = sorted(c.topic for c in reader.connections if c.msgtype == msgtype)
    hint = f"; {what} topics in it: {', '.join(others)} (see --namespace)" if others else ""
    return CliError(f"the bag {reader.path} has no {topic} topic{hint}")


def decode(raw: bytes, conn: Connection) -> Any:
    """One message of ``conn`` deserialized; CliError for bytes that are not such a message."""
    try:
        return typestore().deserialize_cdr(raw, conn.msgtype)
    except Exception as exc:  # any decoding failure means a corrupt message
        raise CliError(f"cannot decode a {conn.msgtype} message on {conn.topic}: {exc}") from exc
