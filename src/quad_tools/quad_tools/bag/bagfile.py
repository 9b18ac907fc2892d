"""Open a rosbag2 directory for reading: its metadata (metadata.yaml, or the MCAP summary) and its messages.

``info`` and ``play`` share this, so both refuse a bad bag with the same one
line. Messages are read with the ``mcap`` library straight from the files, in
the bag's order (log time, ties in file order, as rosbag2 plays them), and are
never deserialized: play republishes the CDR bytes as they were recorded.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel
from rosbags.interfaces import Qos
from rosbags.rosbag2.errors import ReaderError
from rosbags.rosbag2.metadata import parse_qos

from ..errors import CliError

METADATA = "metadata.yaml"
SUPPORTED_VERSIONS = range(1, 10)  # rosbag2 metadata versions 1..9 share the fields we read


@dataclass
class BagTopic:
    name: str
    type: str
    count: int
    serialization_format: str = "cdr"
    offered_qos: list[Qos] = field(default_factory=list)
    type_hash: str = ""


@dataclass
class BagInfo:
    path: Path
    files: list[str]  # relative to path, as metadata.yaml lists them
    storage_id: str
    ros_distro: str
    start_ns: int
    duration_ns: int
    message_count: int
    topics: list[BagTopic]
    source: str  # "metadata.yaml", or "MCAP summary" when metadata.yaml is missing

    @property
    def end_ns(self) -> int:
        return self.start_ns + self.duration_ns

    @property
    def size(self) -> int:
        return sum((self.path / f).stat().st_size for f in self.files if (self.path / f).is_file())

    def topic(self, name: str) -> BagTopic | None:
        return next((t for t in self.topics if t.name == name), None)


RUN_BAG = "bag"  # where ``quadsim fly`` puts a run's bag: runs/<run>/bag


def bag_dir(path: Path) -> Path:
    """The bag a verb should read at ``path``: ``path`` itself, or ``path/bag`` for the run directory
    that ``fly`` prints (no metadata.yaml or MCAP file of its own, a ``bag/`` inside)."""
    if path.is_dir() and not (path / METADATA).exists() and (path / RUN_BAG).is_dir() and not any(path.glob("*.mcap")):
        return path / RUN_BAG
    return path


def _reindex_hint(path: Path) -> str:
    return f"if recording was cut off, `quadsim bag reindex {path}` rebuilds it"


def load(path: Path, *, allow_summary: bool = False) -> BagInfo:
    """The bag at ``path``; CliError (one line) when it is missing, incomplete or unreadable.

    Without metadata.yaml, ``allow_summary`` lets ``info`` fall back to the
    summary of the directory's one MCAP file, as ``ros2 bag info`` can. A run directory
    stands for its bag (bag_dir).
    """
    path = bag_dir(path)
    if not path.exists():
        raise CliError(f"bag {path} does not exist")
    if not path.is_dir():
        raise CliError(f"{path} is not a bag directory (give the directory that holds {METADATA})")
    meta = path / METADATA
    if not meta.is_file():
        mcaps = sorted(p.name for p in path.glob("*.mcap"))
        if allow_summary and len(mcaps) == 1:
            info = _from_summary(path, mcaps[0])
            if info is not None:
                return info
        what = f"{len(mcaps)} MCAP file(s) but no {METADATA}" if mcaps else f"no {METADATA}"
        raise CliError(f"{path} has {what}; {_reindex_hint(path)}")
    return _from_metadata(path, meta)


def _from_metadata(path: Path, meta: Path) -> BagInfo:
    try:
        doc = yaml.safe_load(meta.read_text())
        bag = doc["rosbag2_bagfile_information"]
        version = int(bag["version"])
        if version not in SUPPORTED_VERSIONS:
            raise CliError(f"{meta}: metadata version {version} is not supported (1 to 9 are)")
        storage = str(bag["storage_identifier"])
        files = [str(f) for f in bag["relative_file_paths"]]
        topics = [
            BagTopic(
                name=str(t["topic_metadata"]["name"]),
                type=str(t["topic_metadata"]["type"]),
                count=int(t["message_count"]),
                serialization_format=str(t["topic_metadata"].get("serialization_format", "cdr")),
                offered_qos=parse_qos(t["topic_metadata"].get("offered_qos_profiles") or []),
                type_hash=str(t["topic_metadata"].get("type_description_hash", "")),
            )
            for t in bag.get("topics_with_message_count") or []
        ]
        info = BagInfo(
            path=path,
            files=files,
            storage_id=storage,
            ros_distro=str(bag.get("ros_distro") or ""),
            start_ns=int(bag["starting_time"]["nanoseconds_since_epoch"]),
            duration_ns=int(bag["duration"]["nanoseconds"]),
            message_count=int(bag["message_count"]),
            topics=topics,
            source=METADATA,
        )
    except CliError:
        raise
    except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError, ReaderError) as exc:
        detail = f"missing key {exc}" if isinstance(exc, KeyError) else str(exc).splitlines()[0]
        raise CliError(f"{meta} is not a rosbag2 metadata file ({detail}); {_reindex_hint(path)}") from None
    if info.storage_id != "mcap":
        raise CliError(f"{path}: storage {info.storage_id!r} is not supported (only mcap, the Jazzy default)")
    missing = [f for f in info.files if not (path / f).is_file()]
    if missing:
        raise CliError(f"{path}: {METADATA} lists {', '.join(missing)}, which is missing")
    return info


def _channel_qos(channel: Channel) -> list[Qos]:
    text = channel.metadata.get("offered_qos_profiles", "")
    try:
        return parse_qos(text) if text else []
    except (ReaderError, KeyError, TypeError):
        return []


def _from_summary(path: Path, name: str) -> BagInfo | None:
    """A BagInfo from the MCAP summary (Statistics, Channels, Schemas); None if the file has none."""
    try:
        with (path / name).open("rb") as f:
            summary = make_reader(f).get_summary()
    except (McapError, OSError, EOFError, ValueError, struct.error):
        return None
    if summary is None or summary.statistics is None:
        return None
    stats = summary.statistics
    topics = [
        BagTopic(
            name=ch.topic,
            type=summary.schemas[ch.schema_id].name if ch.schema_id in summary.schemas else "",
            count=stats.channel_message_counts.get(ch.id, 0),
            serialization_format=ch.message_encoding,
            offered_qos=_channel_qos(ch),
        )
        for ch in summary.channels.values()
    ]
    start = stats.message_start_time if stats.message_count else 0
    return BagInfo(
        path=path,
        files=[name],
        storage_id="mcap",
        ros_distro="",
        start_ns=start,
        duration_ns=max(0, stats.message_end_time - start) if stats.message_count else 0,
        message_count=stats.message_count,
        topics=topics,
        source="MCAP summary",
    )


@dataclass(frozen=True)
class BagMessage:
    topic: str
    log_time_ns: int
    data: bytes


def iter_messages(info: BagInfo, topics: Sequence[str] | None = None) -> Iterator[BagMessage]:
    """Every message of the bag (or of ``topics``) in the bag's order; CliError if a file cannot be read."""
    wanted = None if topics is None else list(topics)
    for name in info.files:
        file = info.path / name
        try:
            with file.open("rb") as f:
                reader: Any = make_reader(f)
                for _schema, channel, message in reader.iter_messages(topics=wanted, log_time_order=True):
                    yield BagMessage(channel.topic, message.log_time, bytes(message.data))
        except (McapError, OSError, EOFError, ValueError, KeyError, struct.error) as exc:
            raise CliError(f"cannot read {file}: {exc or type(exc).__name__}; {_reindex_hint(info.path)}") from None


def check_readable(info: BagInfo) -> None:
    """CliError now, before anything starts, if a file of the bag is not an MCAP file."""
    for name in info.files:
        file = info.path / name
        try:
            with file.open("rb") as f:
                make_reader(f).get_header()
        except (McapError, OSError, EOFError, ValueError, struct.error) as exc:
            raise CliError(f"cannot read {file}: {exc or type(exc).__name__}") from None
