"""The readers outside the process, on rclpy: quad_msgs_bridge.readers' gate and settle wired to a node.

Which publishers are waited for: on the intra-process path (fly's default layout) every
publisher of the process, so that a reader outside gets the chain's topics (imu/data,
setpoint, command/motor_speed) as losslessly as the simulator's own; alone in its
process, the simulator's own. Latched topics (depth 1) are left out: they hold one
message, which a reader gets whenever it joins.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Hashable, Iterable

from rclpy._rclpy_pybind11 import NodeNameNonExistentError
from rclpy.duration import Duration
from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import HistoryPolicy, ReliabilityPolicy

from quad_msgs_bridge.intra import IntraProcess
from quad_msgs_bridge.readers import AckGate, Settle, describe_readers
from quad_msgs_bridge.runtime import gone_readers, readers_outside


class PublisherAcks:
    """An rclpy Publisher as the gate's ``Acked``."""

    __slots__ = ("_outside", "pub", "topic_name")

    def __init__(self, pub: Publisher) -> None:
        self.pub = pub
        self.topic_name: str = pub.topic_name
        # An IntraPublisher knows which of its matched readers are outside the process; a plain
        # publisher's readers are all somebody else's.
        self._outside: Callable[[], int] = getattr(pub, "outside_readers", pub.get_subscription_count)

    def outside_readers(self) -> int:
        return self._outside()

    def matched(self) -> int:
        """Every DDS reader this writer matched (local twins included), as the graph counts them."""
        return Publisher.get_subscription_count(self.pub)

    def wait_acked(self, seconds: float) -> bool:
        return bool(self.pub.wait_for_all_acked(Duration(nanoseconds=max(int(seconds * 1e9), 0))))


def _keeps_a_run(pub: Publisher) -> bool:
    qos = pub.qos_profile
    return qos.reliability == ReliabilityPolicy.RELIABLE and (
        qos.history == HistoryPolicy.KEEP_ALL or int(qos.depth) > 1
    )


class OutsideReaders:
    """The simulator's side of the promise to readers outside its process (lockstep only)."""

    def __init__(
        self, node: Node, own: Callable[[], Iterable[Publisher]], *, window: int, timeout: float, settle: float
    ) -> None:
        self.node = node
        self._own = own  # asked each time: a node adds publishers as it builds its sensors
        self._wrapped: dict[int, PublisherAcks] = {}
        self._settle_bound = settle
        self.settle_seconds = 0.0
        self.gate = AckGate(
            self.publishers,
            window=window,
            timeout=timeout,
            warn=node.get_logger().warning,
            name_readers=self.name_readers,
            gone=lambda topic: bool(gone_readers(node, topic)),
        )

    def publishers(self) -> list[PublisherAcks]:
        intra = IntraProcess.of(self.node.context)
        pubs = list(self._own()) if intra is None else [p for t in list(intra.topics.values()) for p in t.publishers]
        wrapped = []
        for pub in pubs:
            acks = self._wrapped.get(id(pub))
            if acks is None or acks.pub is not pub:
                acks = self._wrapped[id(pub)] = PublisherAcks(pub)
            if _keeps_a_run(pub):
                wrapped.append(acks)
        return wrapped

    # -- before step 0 -----------------------------------------------------------------

    def settle(self, executor: Executor, *, born: float, running: Callable[[], bool]) -> list[str]:
        """Spin until discovery settled (Settle's rule) or its bound; what was still pending then."""
        start = time.monotonic()
        settle = Settle(born=born, start=start, bound=self._settle_bound)
        pending: list[str] = []
        while running():
            now = time.monotonic()
            state, pending = self._graph()
            if settle.update(state, pending, now):
                break
            executor.spin_once(timeout_sec=0.01)
        self.settle_seconds = time.monotonic() - start
        return pending

    def _graph(self) -> tuple[Hashable, list[str]]:
        """The graph's state, and what discovery has still to bring: readers not matched yet, and
        nodes whose readers are not known yet."""
        node = self.node
        pubs = self.publishers()
        counts = tuple(node.count_subscribers(p.topic_name) for p in pubs)
        names = tuple(sorted(node.get_node_names_and_namespaces()))
        pending = [f"readers of {p.topic_name}" for p, n in zip(pubs, counts, strict=True) if p.matched() < n]
        pending += [
            f"the readers of node {ns.rstrip('/')}/{name}" for name, ns in names if not self._shows_readers(name, ns)
        ]
        return (names, counts), pending

    def _shows_readers(self, name: str, namespace: str) -> bool:
        """Whether discovery brought any reader of this node: a subscription, or a service (whose
        requests a reader takes; every rclpy and rclcpp node has its parameter services)."""
        node = self.node
        try:
            return bool(
                node.get_subscriber_names_and_types_by_node(name, namespace)
                or node.get_service_names_and_types_by_node(name, namespace)
            )
        except NodeNameNonExistentError:  # gone meanwhile: nothing to wait for
            return True

    # -- naming a reader that stalled ------------------------------------------------------

    def name_readers(self, topic: str) -> str:
        return describe_readers(readers_outside(self.node, topic))
