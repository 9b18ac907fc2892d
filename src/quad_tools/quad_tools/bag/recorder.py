"""Record ROS 2 topics into a rosbag2 bag (MCAP, metadata v9), in the process that owns the node.

``Recorder`` is the ROS side of ``quadsim bag record`` and is meant to be
embedded (``quadsim fly`` records its run with it): it only creates
subscriptions and, optionally, a discovery timer on the node it is given, and
whoever spins that node drives it. Messages are stored as the serialized CDR
bytes the middleware delivered (``raw=True``), never deserialized, so the bag
holds what was on the wire and recording costs little per message.

Every message received is written, including the simulator's re-sends of a
step at start-up (same header stamp): a bag is a record of the wire, like
rosbag2's, so its counts equal the publishers' published counts.
"""

from __future__ import annotations

import enum
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.subscription import Subscription
from rclpy.timer import Timer
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.store import Typestore

from quad_msgs_bridge import contract
from quad_msgs_bridge.cdr import clock_ns
from quad_tools.cli.nodehelper import message_type

from .mcap_append import Appender

DEFAULT_EXCLUDE = ("/rosout", "/parameter_events")

# rosbags' MCAP writer closes a chunk only once it holds 1 MiB, and a process
# killed with SIGKILL loses the open chunk. Closing one at least this often
# (wall seconds) bounds what a crash costs to about this much of the run;
# `quadsim bag reindex` recovers everything before it.
CHUNK_PERIOD = 1.0

# How often the owner's executor looks for new topics, when the Recorder runs
# its own discovery timer (a steady clock: with use_sim_time and no /clock yet
# a ROS-time timer would never fire, and the simulator may be waiting for us).
DISCOVERY_PERIOD = 0.1


@cache
def _typestore() -> Typestore:
    # Jazzy's standard messages: the source of the ros2msg schemas and of the
    # RIHS01 hashes when a publisher does not report one.
    return get_typestore(Stores.ROS2_JAZZY)


def schema_for(msgtype: str) -> tuple[str, str] | None:
    """(ros2msg definition, RIHS01 hash) of a type rosbags knows, else None."""
    store = _typestore()
    if msgtype not in store.fielddefs:
        return None
    msgdef, _ = store.generate_msgdef(msgtype, ros_version=2)
    return msgdef, store.hash_rihs01(msgtype)


def _time(d: Duration) -> QosTime:
    # rmw reports "infinite" as INT64_MAX ns; rosbag2 Jazzy writes it as
    # sec 9223372036, nsec 854775807, which is what this split gives.
    sec, nsec = divmod(d.nanoseconds, 1_000_000_000)
    return QosTime(sec, nsec)


def to_bag_qos(profile: QoSProfile) -> Qos:
    """An rclpy QoS profile (as a publisher offers it) -> the rosbags record stored in the bag."""
    return Qos(
        QosHistory(int(profile.history)),
        profile.depth,
        QosReliability(int(profile.reliability)),
        QosDurability(int(profile.durability)),
        _time(profile.deadline),
        _time(profile.lifespan),
        QosLiveliness(int(profile.liveliness)),
        _time(profile.liveliness_lease_duration),
        profile.avoid_ros_namespace_conventions,
    )


def adapted_qos(offered: Sequence[QoSProfile]) -> QoSProfile:
    """What to subscribe with, like rosbag2's QoS adaptation.

    OBSERVER (reliable, transient-local, deep) when every publisher offers it;
    otherwise the weaker policy, since a reliable reader does not match a
    best-effort writer and a transient-local reader does not match a volatile one.
    """
    reliable = bool(offered) and all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
    transient = bool(offered) and all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
    return QoSProfile(
        # Keep-all when reliable: a recorder that falls behind must not overwrite what it has not written.
        history=HistoryPolicy.KEEP_ALL if reliable else HistoryPolicy.KEEP_LAST,
        depth=contract.OBSERVER.depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE,
    )


class LogTime(enum.Enum):
    """What a message's log time in the bag is."""

    RECEIPT = "receipt"  # the node's clock at receipt: wall time, or ROS time with use_sim_time
    # The newest /clock this recorder has received, as `ros2 bag record --use-sim-time` stamps:
    # the bag then lasts as long as the flight in sim time and plays at its pace. Tracked from
    # the /clock bytes themselves, not through the node's time source, so a message is never
    # stamped with a time older than the /clock the recorder already wrote.
    SIM = "sim"


@dataclass
class _Topic:
    name: str
    msgtype: str
    connection: Any  # rosbags Connection
    subscription: Subscription


def _stderr(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


class Recorder:
    """Subscribe to topics of ``node``'s graph and write every message into a new bag at ``out_dir``.

    ``topics``: names to record (resolved against the node's namespace), or None
    for every topic seen, minus ``exclude``. New topics are picked up by
    ``poll_topics()``; with ``discovery_period`` (seconds, the default 0.1) a
    steady-clock timer on the node calls it, with None the owner does.

    The bag timestamp of a message is ``node``'s clock at receipt (wall time, or ROS
    time with use_sim_time), or with ``log_time=LogTime.SIM`` the newest /clock the
    recorder received (0 before the first; /clock is then subscribed even when it is
    not recorded). ``compress``: zstd chunks (MCAP storage compression). Callbacks and ``close()`` may run in different
    threads. ``close()`` flushes and writes metadata.yaml; it is idempotent.
    """

    def __init__(
        self,
        node: Node,
        out_dir: Path,
        *,
        topics: Sequence[str] | None = None,
        exclude: Sequence[str] = DEFAULT_EXCLUDE,
        discovery_period: float | None = DISCOVERY_PERIOD,
        log: Callable[[str], None] | None = _stderr,
        log_time: LogTime = LogTime.RECEIPT,
        compress: bool = False,
    ) -> None:
        self.node = node
        self.log_time = log_time
        self._sim_ns = 0  # LogTime.SIM: the newest /clock received
        self._stamp_now = self._sim_stamp if log_time is LogTime.SIM else self._receipt_stamp
        self.out_dir = Path(out_dir)
        self.wanted = None if topics is None else {node.resolve_topic_name(t) for t in topics}
        self.exclude = {node.resolve_topic_name(t) for t in exclude}
        self.counts: dict[str, int] = {}
        self._log = log
        self._topics: dict[str, _Topic] = {}
        self._warned: set[str] = set()
        self._lock = threading.Lock()  # writer state: callbacks vs. poll_topics vs. close
        self._closed = False
        self._clock = node.get_clock()
        self._last_chunk = time.monotonic()

        self._writer = Writer(self.out_dir, version=9, storage_plugin=StoragePlugin.MCAP)
        if compress:
            # MCAP's own zstd chunk compression, as rosbag2's mcap storage presets write it: every
            # MCAP reader opens it, and metadata.yaml still says no rosbag2-level compression.
            self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        self._writer.set_custom_data("recorder", "quadsim bag record")
        self._writer.open()
        self._append = Appender(self._writer).append
        self._wall_stamps = self._wall_clock()

        self._timer: Timer | None = None
        self._clock_only: Subscription | None = None
        clock_name = node.resolve_topic_name(contract.CLOCK.name)
        if log_time is LogTime.SIM and (clock_name in self.exclude or (self.wanted and clock_name not in self.wanted)):
            # Not recorded, but the stamps need it.
            self._clock_only = node.create_subscription(
                contract.CLOCK.msg_type, clock_name, self._on_clock, contract.OBSERVER, raw=True
            )
        self._clock_name = clock_name
        self.poll_topics()
        if discovery_period is not None:
            self._timer = node.create_timer(
                discovery_period, self.poll_topics, clock=Clock(clock_type=ClockType.STEADY_TIME)
            )

    # -- discovery ------------------------------------------------------------------------

    @property
    def topics(self) -> dict[str, str]:
        """Topic -> type of every topic subscribed so far."""
        return {t.name: t.msgtype for t in self._topics.values()}

    def poll_topics(self) -> list[str]:
        """Subscribe to the wanted topics that appeared since the last call; returns their names."""
        if self._closed:
            return []
        self._wall_stamps = self._wall_clock()  # use_sim_time may have changed meanwhile
        added: list[str] = []
        for name, types in self.node.get_topic_names_and_types():
            if name in self._topics or name in self.exclude or not types:
                continue
            if self.wanted is not None and name not in self.wanted:
                continue
            infos = self.node.get_publishers_info_by_topic(name)
            if not infos:
                # Only readers so far: nothing to record, and no offered QoS to
                # adapt to; try again when a publisher shows up.
                continue
            if len(types) > 1 and name not in self._warned:
                self._warned.add(name)
                self._say(f"Topic '{name}' has several types {types}; recording {types[0]}")
            if self._subscribe(name, types[0], infos):
                added.append(name)
        return added

    def _subscribe(self, name: str, msgtype: str, infos: Sequence[Any]) -> bool:
        try:
            cls = message_type(msgtype)
        except Exception as exc:  # noqa: BLE001 - a type we cannot load must not stop the recording
            if name not in self._warned:
                self._warned.add(name)
                self._say(f"Cannot record topic '{name}': {exc}")
            return False
        offered = [info.qos_profile for info in infos if info.topic_type == msgtype]
        offered_hash = next((str(i.topic_type_hash) for i in infos if i.topic_type == msgtype), "")
        known = schema_for(msgtype)
        if known is not None:
            msgdef, rihs01 = known
        else:
            msgdef, rihs01 = "", ""
            self._say(f"No message definition for {msgtype}: topic '{name}' is stored without a schema")
        # The hash the publisher reports is what was on the wire; rosbags' own
        # hash of the Jazzy definition is the fallback.
        if offered_hash.startswith("RIHS01_") and offered_hash != "RIHS01_" + "0" * 64:
            rihs01 = offered_hash
        if not rihs01:
            rihs01 = "RIHS01_" + "0" * 64
        with self._lock:
            if self._closed:
                return False
            connection = self._writer.add_connection(
                name,
                msgtype,
                msgdef=msgdef,
                rihs01=rihs01,
                serialization_format="cdr",
                offered_qos_profiles=[to_bag_qos(q) for q in offered],
            )
            self.counts[name] = 0

        if self.log_time is LogTime.SIM and name == self._clock_name:

            def on_message(data: bytes) -> None:
                self._on_clock(data)
                self._write(name, connection, data)

        else:

            def on_message(data: bytes) -> None:
                self._write(name, connection, data)

        subscription = self.node.create_subscription(cls, name, on_message, adapted_qos(offered), raw=True)
        self._topics[name] = _Topic(name, msgtype, connection, subscription)
        self._say(f"Subscribed to topic '{name}'")
        return True

    # -- writing --------------------------------------------------------------------------

    def _wall_clock(self) -> bool:
        """Whether the node's clock reads wall time now (not sim time): then time.time_ns() is its reading.

        Clock.now() costs about 5 us, as much as writing the message; a ROS-time
        clock without an active override and a system clock both read CLOCK_REALTIME.
        """
        clock = self._clock
        if clock.clock_type == ClockType.SYSTEM_TIME:
            return True
        return clock.clock_type == ClockType.ROS_TIME and not clock.ros_time_is_active  # type: ignore[attr-defined]

    def _on_clock(self, data: bytes) -> None:
        try:
            now = clock_ns(data)
        except ValueError as exc:
            self._say(f"/clock: {exc}; log times not advanced")
            return
        # A re-sent step (the simulator's start-up) repeats an older time: never go back.
        if now > self._sim_ns:
            self._sim_ns = now

    def _sim_stamp(self) -> int:
        return self._sim_ns

    def _receipt_stamp(self) -> int:
        return time.time_ns() if self._wall_stamps else self._clock.now().nanoseconds

    def _write(self, name: str, connection: Any, data: bytes) -> None:
        stamp = self._stamp_now()
        with self._lock:
            if self._closed:
                return
            self._append(connection, stamp, data)
            self.counts[name] += 1
            now = time.monotonic()
            if now - self._last_chunk >= CHUNK_PERIOD:
                self._last_chunk = now
                self._flush_chunk()

    def _flush_chunk(self) -> None:
        """Put the open chunk on disk, so a crash loses at most CHUNK_PERIOD of data."""
        storage = self._writer.storage
        chunk = getattr(storage, "chunk", None)
        close_chunk = getattr(storage, "close_chunk", None)
        if chunk is None or close_chunk is None or not chunk.msgs:
            return
        close_chunk()
        bio = getattr(storage, "bio", None)
        if bio is not None:
            bio.flush()

    @property
    def message_count(self) -> int:
        return sum(self.counts.values())

    def close(self) -> None:
        """Stop recording, write the MCAP summary and metadata.yaml. Safe to call twice."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            self._writer.close()
        if self._timer is not None:
            self.node.destroy_timer(self._timer)
            self._timer = None
        for topic in self._topics.values():
            self.node.destroy_subscription(topic.subscription)
        if self._clock_only is not None:
            self.node.destroy_subscription(self._clock_only)
            self._clock_only = None

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _say(self, line: str) -> None:
        if self._log is not None:
            self._log(line)
