"""The intra-process manager of one rclpy Context: who publishes and who subscribes in this process.

rclpy has no intra-process path (rclcpp has one): two nodes in one process still
serialise, hand the bytes to DDS, take them back and deserialise for every
message. Here a publish hands the message object itself to every matching
subscription of the same context, through one FIFO that an
:class:`~quad_msgs_bridge.intra.executor.IntraProcessExecutor` drains on its own
thread, in publish order. DDS is still there for everyone else: every endpoint
keeps its DDS twin (so outside tools discover it and outside publishers reach
it), and a publisher writes to DDS from the moment a reader outside the
process is first matched (then for good, so its transient-local history has no
holes). docs/intra-process.md has the rules and their reasons.
"""

from __future__ import annotations

import threading
import time
import weakref
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

from rclpy.context import Context
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ..errors import BridgeError

if TYPE_CHECKING:
    from .endpoints import ClockFanout, IntraPublisher, LocalSubscription


_get_ident = threading.get_ident


class IntraProcessError(BridgeError):
    """The intra-process path was used in a way it cannot serve (the message says how)."""


@dataclass
class NodeCost:
    """Wall time spent in one node's intra-process callbacks (for the per-step split)."""

    seconds: float = 0.0
    calls: int = 0


def queue_depth(qos: QoSProfile) -> int | None:
    """How many undelivered messages a subscription keeps: its depth, or all of them (KEEP_ALL)."""
    if qos.history == HistoryPolicy.KEEP_ALL:
        return None
    return max(int(qos.depth), 1)


def compatible(offered: QoSProfile, requested: QoSProfile) -> bool:
    """Whether DDS would match this writer and reader (the policies that matter here).

    A reliable reader does not match a best-effort writer, a transient-local
    reader does not match a volatile writer; the intra-process path matches
    exactly what DDS would.
    """
    if requested.reliability == ReliabilityPolicy.RELIABLE and offered.reliability == ReliabilityPolicy.BEST_EFFORT:
        return False
    return not (
        requested.durability == DurabilityPolicy.TRANSIENT_LOCAL and offered.durability == DurabilityPolicy.VOLATILE
    )


# How many of the latest messages written to DDS a topic remembers, to know their echoes.
ECHO_WINDOW = 1000


@dataclass
class Topic:
    """One resolved topic name: its local endpoints and the bytes its publishers wrote to DDS."""

    name: str
    publishers: list[IntraPublisher] = field(default_factory=list)
    subscriptions: list[LocalSubscription] = field(default_factory=list)
    # What local publishers wrote to DDS lately (for readers outside the process). The
    # local subscriptions' DDS twins receive it too, and already had it intra-process:
    # a DDS message with these exact bytes is that echo and is dropped.
    echoes: dict[bytes, int] = field(default_factory=dict)
    echo_order: deque[bytes] = field(default_factory=deque)
    echo_window: int = ECHO_WINDOW
    # Local DDS readers with no LocalSubscription of their own (the time sources' twins,
    # served by the ClockFanout): matched by every local publisher all the same.
    bare_twins: int = 0

    def remember_echo(self, data: bytes) -> None:
        self.echoes[data] = self.echoes.get(data, 0) + 1
        self.echo_order.append(data)
        while len(self.echo_order) > self.echo_window:
            old = self.echo_order.popleft()
            left = self.echoes[old] - 1
            if left:
                self.echoes[old] = left
            else:
                del self.echoes[old]

    def is_echo(self, data: bytes) -> bool:
        return data in self.echoes

    def rematch(self) -> None:
        """Recompute which local subscription each local publisher hands its messages to."""
        for pub in self.publishers:
            pub.match([sub for sub in self.subscriptions if sub.accepts(pub)])


class IntraProcess:
    """The local topics of one Context and the FIFO of messages handed over but not yet delivered.

    Enable it (``IntraProcess.enable(context)``) before the nodes are created: a
    :class:`~quad_msgs_bridge.intra.node.ComposableNode` asks at creation whether
    its context has one. All of a context's intra-process nodes are spun by one
    IntraProcessExecutor.
    """

    _by_context: ClassVar[weakref.WeakKeyDictionary[Context, IntraProcess]] = weakref.WeakKeyDictionary()

    def __init__(self, context: Context) -> None:
        self.context = context
        self.topics: dict[str, Topic] = {}
        # One entry per message handed over: the subscription whose queue holds it.
        self.ready: deque[LocalSubscription] = deque()
        self.costs: dict[str, NodeCost] = {}
        self.serialize_seconds = 0.0  # serialising for raw subscribers and outside readers
        self._waker: Callable[[], None] | None = None
        self._owner_thread: int | None = None  # the thread that spins this context's nodes
        self._executor: object | None = None
        self._clock_fanout: ClockFanout | None = None

    # -- life cycle -------------------------------------------------------------------

    @classmethod
    def enable(cls, context: Context) -> IntraProcess:
        """The context's manager, made on first call: nodes created from now on use it."""
        manager = cls._by_context.get(context)
        if manager is None:
            manager = cls(context)
            registry = cls._by_context
            registry[context] = manager

            def forget() -> None:
                # The manager holds its context, so the weak key alone never lets either go:
                # a process that flies many flights (each a new default context) kept them all.
                registry.pop(context, None)

            context.on_shutdown(forget)
        return manager

    @classmethod
    def of(cls, context: Context) -> IntraProcess | None:
        """The context's manager, or None when its nodes talk over DDS alone."""
        return cls._by_context.get(context)

    def bind(self, executor: object, waker: Callable[[], None]) -> None:
        """The executor that spins this context's nodes; one only, so delivery has one thread."""
        if self._executor is not None and self._executor is not executor:
            raise IntraProcessError(
                "the nodes of one context with the intra-process path are spun by one IntraProcessExecutor; "
                "this context already has one"
            )
        self._executor, self._waker = executor, waker

    def unbind(self, executor: object) -> None:
        if self._executor is executor:
            self._executor, self._waker = None, None

    def spinning_on(self, thread: int) -> None:
        self._owner_thread = thread

    def wake_if_foreign(self) -> None:
        """A message handed over from another thread: wake the executor blocked in DDS."""
        if _get_ident() != self._owner_thread and self._waker is not None:
            self._waker()

    # -- endpoints ----------------------------------------------------------------------

    def topic(self, name: str) -> Topic:
        topic = self.topics.get(name)
        if topic is None:
            topic = self.topics[name] = Topic(name)
        return topic

    def add_publisher(self, pub: IntraPublisher) -> None:
        topic = self.topic(pub.resolved_name)
        topic.publishers.append(pub)
        if pub.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL:
            topic.echo_window = max(topic.echo_window, queue_depth(pub.qos_profile) or 1000)
        topic.rematch()

    def remove_publisher(self, pub: IntraPublisher) -> None:
        topic = self.topics.get(pub.resolved_name)
        if topic is not None and pub in topic.publishers:
            topic.publishers.remove(pub)
            pub.match([])
            self._forget_if_empty(topic)

    def add_subscription(self, sub: LocalSubscription) -> None:
        """Register a subscription; a transient-local one first gets what the publishers kept."""
        topic = self.topic(sub.resolved_name)
        topic.subscriptions.append(sub)
        topic.rematch()
        if sub.qos.durability == DurabilityPolicy.TRANSIENT_LOCAL:
            for pub in topic.publishers:
                if sub.accepts(pub):
                    for msg in pub.history():
                        sub.hand(msg, self.ready)
            if self.ready:
                self.wake_if_foreign()

    def remove_subscription(self, sub: LocalSubscription) -> None:
        sub.closed = True
        sub.queue.clear()  # what was handed over but not delivered goes with it
        topic = self.topics.get(sub.resolved_name)
        if topic is not None and sub in topic.subscriptions:
            topic.subscriptions.remove(sub)
            topic.rematch()
            self._forget_if_empty(topic)

    def _forget_if_empty(self, topic: Topic) -> None:
        if not topic.publishers and not topic.subscriptions:
            self.topics.pop(topic.name, None)

    def cost_of(self, node_name: str) -> NodeCost:
        cost = self.costs.get(node_name)
        if cost is None:
            cost = self.costs[node_name] = NodeCost()
        return cost

    def add_time_source(self, source: Any, *, resolved_name: str, make_fanout: Callable[[], ClockFanout]) -> None:
        """Serve a node's TimeSource from the context's one /clock fan-out (``make_fanout()`` on first use;
        the caller makes it, so that this module needs the endpoints' types alone)."""
        fanout = self._clock_fanout
        if fanout is None or fanout.closed:
            fanout = self._clock_fanout = make_fanout()
            self.add_subscription(fanout)
        fanout.sources.append(source)
        topic = self.topic(resolved_name)
        topic.bare_twins += 1
        topic.rematch()

    def remove_time_source(self, source: Any) -> None:
        fanout = self._clock_fanout
        if fanout is None or source not in fanout.sources:
            return
        fanout.sources.remove(source)
        topic = self.topic(fanout.resolved_name)
        topic.bare_twins -= 1
        topic.rematch()
        if not fanout.sources:
            self.remove_subscription(fanout)
            self._clock_fanout = None

    def local_subscription_count(self, name: str) -> int:
        topic = self.topics.get(name)
        return 0 if topic is None else len(topic.subscriptions)

    # -- delivery -----------------------------------------------------------------------

    def drain(self) -> None:
        """Deliver what was handed over, in order, until the FIFO is empty.

        Messages that callbacks publish meanwhile join the end of the same FIFO,
        so one call runs a whole chain of nodes. An exception from a callback
        propagates, as from an rclpy executor; what is still queued stays queued.
        """
        ready = self.ready
        clock = time.perf_counter
        while ready:
            sub = ready.popleft()
            queue = sub.queue
            if not queue:
                continue  # dropped by its depth, or its subscription is gone (its queue cleared)
            msg: Any = queue.popleft()
            start = clock()
            sub.callback(msg)
            cost = sub.cost
            cost.seconds += clock() - start
            cost.calls += 1
