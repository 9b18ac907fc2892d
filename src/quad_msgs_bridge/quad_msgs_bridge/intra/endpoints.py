"""The two ends of the intra-process path: a publisher that hands messages over, a subscription's queue.

Both keep their DDS twin: an IntraPublisher *is* an rclpy Publisher (made by
Node.create_publisher with ``publisher_class``) that also hands each message to
the matching local subscriptions, and a LocalSubscription stands beside the
ordinary rclpy Subscription that hears publishers outside the process.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from typing import Any

from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.serialization import deserialize_message
from rclpy.time import Time
from rclpy.time_source import TimeSource

from .. import cdr
from .manager import IntraProcess, IntraProcessError, Topic, compatible, queue_depth


class IntraPublisher(Publisher):
    """A Publisher whose messages reach local subscriptions by reference and DDS only when needed.

    The message object is handed over as is, not copied, as rclcpp's intra-process
    path hands over a unique_ptr: do not change a message after publishing it.
    """

    # Set by attach(), right after Node.create_publisher made the DDS publisher.
    resolved_name: str
    _intra: IntraProcess
    _topic: Topic
    _ready: deque[LocalSubscription]
    _matched: list[LocalSubscription]
    _object_queues: list[Callable[[Any], None]]
    _object_subs: list[LocalSubscription]
    _raw_subs: list[LocalSubscription]
    _twins: int
    _to_dds: bool
    _dds_readers: Callable[[], int]
    _history: deque[Any] | None
    _encode: Callable[[Any], bytes]

    def attach(self, intra: IntraProcess, resolved_name: str) -> None:
        self.resolved_name = resolved_name
        self._intra = intra
        self._topic = intra.topic(resolved_name)
        self._ready = intra.ready
        self._matched = []
        self._object_queues, self._object_subs, self._raw_subs = [], [], []
        self._twins = 0
        self._to_dds = False
        self._dds_readers = self.handle.get_subscription_count
        # Transient local: what a local subscription that joins late is given first, as DDS would.
        transient = self.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
        self._history = deque(maxlen=queue_depth(self.qos_profile)) if transient else None
        # The bytes DDS would deliver (zeroed padding, unlike serialize_message), so a bag
        # recorded in the process is the one a recorder outside it would write.
        self._encode = cdr.wire_encoder_for(self.msg_type)  # type: ignore[arg-type]
        intra.add_publisher(self)

    def detach(self) -> None:
        self._intra.remove_publisher(self)

    def match(self, subscriptions: list[LocalSubscription]) -> None:
        self._matched = subscriptions
        # Split once here, not asked per message: who takes the object, who the bytes.
        self._object_queues = [sub.queue.append for sub in subscriptions if not sub.raw]
        self._object_subs = [sub for sub in subscriptions if not sub.raw]
        self._raw_subs = [sub for sub in subscriptions if sub.raw]
        # The local DDS readers this publisher's DDS twin is matched with (DDS matches them
        # exactly when the intra-process path does): what its matched count holds beyond
        # the readers outside the process.
        self._twins = sum(1 for sub in subscriptions if sub.has_twin) + self._topic.bare_twins

    def history(self) -> list[Any]:
        return [] if self._history is None else list(self._history)

    def get_subscription_count(self) -> int:
        """Local subscriptions plus the readers outside this process (as a DDS publisher counts them)."""
        return self._twins + self.outside_readers()

    def outside_readers(self) -> int:
        return max(super().get_subscription_count() - self._twins, 0)

    def publish(self, msg: Any) -> None:
        if type(msg) is not self.msg_type:
            if isinstance(msg, bytes):
                msg = deserialize_message(msg, self.msg_type)  # bag play and friends publish raw bytes
            elif not isinstance(msg, self.msg_type):  # type: ignore[arg-type]
                raise TypeError(f"Expected {self.msg_type}, got {type(msg)}")
        history = self._history
        if history is not None:
            history.append(msg)
        data: bytes | None = None
        matched = self._matched
        if matched:
            # In matching order (the order DDS would deliver in does not matter: one queue each);
            # the FIFO gets one entry per message handed over.
            for append in self._object_queues:
                append(msg)
            self._ready.extend(self._object_subs)
            raws = self._raw_subs
            if raws:
                data = self._serialize(msg)
                for sub in raws:
                    sub.queue.append(data)
                self._ready.extend(raws)
        # The DDS handle's own count of matched readers (Publisher.get_subscription_count's
        # context manager would triple the cost of this check, made on every publish).
        # Once a reader outside was matched, DDS gets every message for the rest of the run:
        # a transient-local writer's history with holes in it would hand the next reader
        # that joins the messages of an earlier episode first.
        if self._to_dds or self._dds_readers() > self._twins:
            self._to_dds = True
            # A reader outside the process (or a plain rclpy node in it): DDS, with the same bytes.
            if data is None:
                data = self._serialize(msg)
            if self._twins:
                self._topic.remember_echo(data)
            super().publish(data)
        if matched:
            self._intra.wake_if_foreign()

    def _serialize(self, msg: Any) -> bytes:
        start = time.perf_counter()
        data = self._encode(msg)
        self._intra.serialize_seconds += time.perf_counter() - start
        return data


class LocalSubscription:
    """The intra-process side of one subscription: its queue, its callback and its DDS twin."""

    __slots__ = (
        "callback",
        "closed",
        "cost",
        "has_twin",
        "intra",
        "msg_type",
        "qos",
        "queue",
        "raw",
        "resolved_name",
        "topic",
    )

    def __init__(
        self,
        intra: IntraProcess,
        *,
        node_name: str,
        resolved_name: str,
        msg_type: Any,
        callback: Callable[..., None],
        raw: bool,
        with_info: bool,
    ) -> None:
        self.intra = intra
        self.resolved_name = resolved_name
        self.msg_type = msg_type
        self.raw = raw
        self.topic = intra.topic(resolved_name)
        self.cost = intra.cost_of(node_name)
        self.closed = False
        self.has_twin = True  # an ordinary rclpy Subscription beside it hears DDS
        self.qos = QoSProfile(depth=1)
        self.queue: deque[Any] = deque(maxlen=1)
        self.callback: Callable[[Any], None] = _with_info(callback) if with_info else callback

    def configure(self, qos: QoSProfile) -> None:
        """The QoS the DDS twin ended up with (parameter overrides applied); before it is registered."""
        self.qos = qos
        self.queue = deque(maxlen=queue_depth(qos))

    def accepts(self, pub: IntraPublisher) -> bool:
        return pub.msg_type is self.msg_type and compatible(pub.qos_profile, self.qos)

    def hand(self, msg: Any, ready: deque[LocalSubscription]) -> None:
        """Queue one message (an object, or bytes for a raw subscription) for delivery."""
        if self.raw and not isinstance(msg, bytes):
            msg = cdr.as_delivered(cdr.serialize(msg))
        elif not self.raw and isinstance(msg, bytes):
            msg = deserialize_message(msg, self.msg_type)
        self.queue.append(msg)
        ready.append(self)

    def on_dds(self, data: bytes) -> None:
        """What the DDS twin received: a publisher outside the process, or the echo of a local one."""
        if self.closed or self.topic.is_echo(data):
            return
        start = time.perf_counter()
        self.callback(data if self.raw else deserialize_message(data, self.msg_type))
        self.cost.seconds += time.perf_counter() - start
        self.cost.calls += 1


def _with_info(callback: Callable[[Any, Any], None]) -> Callable[[Any], None]:
    """A callback that takes (msg, MessageInfo): given what the intra-process path knows."""

    def call(msg: Any) -> None:
        now = time.time_ns()
        info = {
            "source_timestamp": now,
            "received_timestamp": now,
            "publication_sequence_number": None,
            "reception_sequence_number": None,
        }
        callback(msg, info)

    return call


def takes_info(callback: Callable[..., None]) -> bool:
    """rclpy's own rule: a callback that cannot take one argument but takes two wants MessageInfo."""
    import inspect

    try:
        inspect.signature(callback).bind(object())
        return False
    except TypeError:
        pass
    try:
        inspect.signature(callback).bind(object(), object())
        return True
    except TypeError:
        raise IntraProcessError(
            "a subscription callback takes one argument (the message) or two (the message and its info)"
        ) from None


class ClockFanout(LocalSubscription):
    """One /clock subscription for every rclpy TimeSource of the context, instead of one each.

    rclpy gives every node its own TimeSource, and each turns every /clock message
    into a Time and sets its clocks: in a composed graph of N nodes that is N
    callbacks per step. Here the message becomes a Time once and each source's
    clocks are set from it, which is what TimeSource.clock_callback does.
    """

    __slots__ = ("sources",)

    def __init__(self, intra: IntraProcess, *, resolved_name: str, msg_type: Any, qos: QoSProfile) -> None:
        super().__init__(
            intra,
            node_name="(time sources)",
            resolved_name=resolved_name,
            msg_type=msg_type,
            callback=self._fan_out,
            raw=False,
            with_info=False,
        )
        self.configure(qos)
        self.has_twin = False  # each time source keeps its own DDS twin (Topic.bare_twins)
        self.sources: list[Any] = []

    def _fan_out(self, msg: Any) -> None:
        now = Time.from_msg(msg.clock)
        handle = now._time_handle
        for source in self.sources:
            source._last_time_set = now  # what clock_callback keeps for clocks attached later
            for clock in source._associated_clocks:
                # ROSClock.set_ros_time_override's own call, without its type check and lock context.
                clock.handle.set_ros_time_override(handle)


def is_time_source_callback(callback: Callable[..., None]) -> bool:
    """Whether a subscription callback is rclpy's TimeSource.clock_callback, with the state it sets."""
    owner = getattr(callback, "__self__", None)
    return (
        isinstance(owner, TimeSource)
        and getattr(callback, "__func__", None) is TimeSource.clock_callback
        and hasattr(owner, "_associated_clocks")
        and hasattr(owner, "_last_time_set")
    )
