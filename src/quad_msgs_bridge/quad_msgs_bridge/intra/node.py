"""ComposableNode: an rclpy Node that uses the intra-process path when its context has one.

The node's code stays plain rclpy (create_publisher, create_subscription,
publish); only the base class changes. Alone in its process (``quadsim run``) it
is exactly an rclpy Node. Composed with others into a context where
IntraProcess.enable() was called, its endpoints join that context's manager,
the time source's /clock subscription included (rclpy's TimeSource subscribes
through the node it is attached to).
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any

from rclpy.context import Context
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import HistoryPolicy, QoSProfile
from rclpy.subscription import Subscription
from rclpy.utilities import get_default_context

from ..readers import note_birth
from .endpoints import ClockFanout, IntraPublisher, LocalSubscription, is_time_source_callback, takes_info
from .manager import ECHO_WINDOW, IntraProcess


class ComposableNode(Node):
    """A Node whose topics go intra-process between nodes of the same context (when enabled)."""

    def __init__(self, node_name: str, *, context: Context | None = None, **kwargs: Any) -> None:
        # The context's DDS participant comes up with its first node: how long discovery has had
        # when the simulator starts (quad_msgs_bridge.readers.Settle).
        note_birth(context or get_default_context())
        super().__init__(node_name, context=context, **kwargs)

    def create_publisher(
        self,
        msg_type: Any,
        topic: str,
        qos_profile: QoSProfile | int,
        *,
        publisher_class: type[Publisher] = Publisher,
        **kwargs: Any,
    ) -> Publisher:
        intra = IntraProcess.of(self.context)
        if intra is None or publisher_class is not Publisher:
            return super().create_publisher(msg_type, topic, qos_profile, publisher_class=publisher_class, **kwargs)
        pub = super().create_publisher(msg_type, topic, qos_profile, publisher_class=IntraPublisher, **kwargs)
        assert isinstance(pub, IntraPublisher)
        pub.attach(intra, self.resolve_topic_name(topic))
        return pub

    def create_subscription(
        self,
        msg_type: Any,
        topic: str,
        callback: Callable[..., None],
        qos_profile: QoSProfile | int,
        *,
        raw: bool = False,
        **kwargs: Any,
    ) -> Subscription:
        intra = IntraProcess.of(self.context)
        if intra is None:
            return super().create_subscription(msg_type, topic, callback, qos_profile, raw=raw, **kwargs)
        resolved = self.resolve_topic_name(topic)
        local = LocalSubscription(
            intra,
            node_name=self.get_fully_qualified_name(),
            resolved_name=resolved,
            msg_type=msg_type,
            callback=callback,
            raw=raw,
            with_info=takes_info(callback),
        )
        # The DDS twin hears publishers outside the process; it takes bytes, so an echo
        # of a local publisher is recognised before anything is deserialised.
        # A keep-all twin is kept to the echo window's depth: it also receives the echo of every
        # message a local publisher writes to DDS (once a reader outside is matched), and an echo
        # taken after the window has forgotten it would count as a message from outside (measured:
        # ~2000 duplicates per topic in a bag when the twin held the run's 3001). The intra-process
        # queue keeps all the same: it is the one that must not lose anything.
        twin_qos: QoSProfile | int = qos_profile
        keep_all = isinstance(qos_profile, QoSProfile) and qos_profile.history == HistoryPolicy.KEEP_ALL
        if keep_all:
            bounded = copy.copy(qos_profile)
            assert isinstance(bounded, QoSProfile)
            bounded.history, bounded.depth = HistoryPolicy.KEEP_LAST, ECHO_WINDOW
            twin_qos = bounded
        sub = super().create_subscription(msg_type, topic, local.on_dds, twin_qos, raw=True, **kwargs)
        if keep_all:
            wanted = copy.copy(sub.qos_profile)
            wanted.history = HistoryPolicy.KEEP_ALL
            local.configure(wanted)
        else:
            local.configure(sub.qos_profile)
        if not raw and is_time_source_callback(callback):
            # rclpy's TimeSource subscribing to /clock: inside the process it is served by the
            # context's one fan-out; its twin still hears a /clock from outside (bag play).
            source = callback.__self__  # type: ignore[attr-defined]
            qos = sub.qos_profile
            intra.add_time_source(
                source,
                resolved_name=resolved,
                make_fanout=lambda: ClockFanout(intra, resolved_name=resolved, msg_type=msg_type, qos=qos),
            )
            self._time_sources()[sub] = (intra, source)
        else:
            self._locals()[sub] = local
            intra.add_subscription(local)
        return sub

    def destroy_publisher(self, publisher: Publisher) -> bool:
        if isinstance(publisher, IntraPublisher):
            publisher.detach()
        return super().destroy_publisher(publisher)

    def destroy_subscription(self, subscription: Subscription) -> bool:
        local = self._locals().pop(subscription, None)
        if local is not None:
            local.intra.remove_subscription(local)
        served = self._time_sources().pop(subscription, None)
        if served is not None:
            served[0].remove_time_source(served[1])
        return super().destroy_subscription(subscription)

    def _locals(self) -> dict[Subscription, LocalSubscription]:
        # Also during Node.__init__, where the time source subscribes before our fields exist.
        found: dict[Subscription, LocalSubscription] = self.__dict__.setdefault("_intra_locals", {})
        return found

    def _time_sources(self) -> dict[Subscription, tuple[IntraProcess, Any]]:
        found: dict[Subscription, tuple[IntraProcess, Any]] = self.__dict__.setdefault("_intra_time_sources", {})
        return found
