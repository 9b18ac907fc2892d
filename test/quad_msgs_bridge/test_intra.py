"""The intra-process path: what a publish hands to the subscriptions of its own context, and what
still goes over DDS. A second rclpy Context is a second DDS participant, so it stands for a
process outside (a ``topic echo``, an external controller) without starting one."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from rosharness import fresh_domain
from std_msgs.msg import Int32, String

from quad_msgs_bridge import cdr, contract
from quad_msgs_bridge.intra import (
    ComposableNode,
    IntraProcess,
    IntraProcessError,
    IntraProcessExecutor,
    IntraPublisher,
)

RELIABLE = contract.RELIABLE  # reliable, volatile, depth 1000
LATCHED = contract.PUBLISHED  # reliable, transient local, depth 1000


def wait_until(predicate: Callable[[], bool], spin: Callable[[], None], *, what: str, timeout: float = 10.0) -> None:
    """Spin until predicate(); the bound is a hang guard, not a performance claim."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")
        spin()


class Graph:
    """One context with the intra-process path, its nodes and their one executor."""

    def __init__(self, *, args: list[str] | None = None) -> None:
        self.context = Context()
        rclpy.init(context=self.context, args=args or [])
        self.intra = IntraProcess.enable(self.context)
        self.executor = IntraProcessExecutor(context=self.context)
        self.nodes: list[Node] = []

    def node(self, name: str, **kwargs: object) -> ComposableNode:
        node = ComposableNode(name, context=self.context, **kwargs)  # type: ignore[arg-type]
        self.executor.add_node(node)
        self.nodes.append(node)
        return node

    def spin(self, timeout: float = 0.01) -> None:
        self.executor.spin_once(timeout_sec=timeout)

    def close(self) -> None:
        for node in self.nodes:
            self.executor.remove_node(node)
            node.destroy_node()
        self.executor.shutdown()
        rclpy.shutdown(context=self.context)


class Outside:
    """A plain rclpy context: another DDS participant, as another process would be."""

    def __init__(self) -> None:
        self.context = Context()
        rclpy.init(context=self.context, args=[])
        self.node = Node("outside", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin(self) -> None:
        self.executor.spin_once(timeout_sec=0.01)

    def close(self) -> None:
        self.executor.remove_node(self.node)
        self.node.destroy_node()
        self.executor.shutdown()
        rclpy.shutdown(context=self.context)


@pytest.fixture
def graph() -> Iterator[Graph]:
    fresh_domain()
    g = Graph()
    try:
        yield g
    finally:
        g.close()


@pytest.fixture
def outside(graph: Graph) -> Iterator[Outside]:
    o = Outside()
    try:
        yield o
    finally:
        o.close()


def test_a_publish_reaches_every_local_subscription_in_order_on_the_spinning_thread(graph: Graph) -> None:
    a, b = graph.node("a"), graph.node("b")
    seen: list[tuple[str, str, int]] = []
    for label in ("first", "second"):
        b.create_subscription(
            String, "t", lambda m, label=label: seen.append((label, m.data, threading.get_ident())), RELIABLE
        )
    other: list[int] = []
    b.create_subscription(Int32, "n", lambda m: other.append(m.data), RELIABLE)
    pub, pub_n = a.create_publisher(String, "t", LATCHED), a.create_publisher(Int32, "n", LATCHED)
    assert isinstance(pub, IntraPublisher)
    pub.publish(String(data="x"))
    pub_n.publish(Int32(data=7))
    pub.publish(String(data="y"))
    assert seen == []  # handed over, not delivered: callbacks run when the executor spins
    graph.spin()
    me = threading.get_ident()
    assert seen == [("first", "x", me), ("second", "x", me), ("first", "y", me), ("second", "y", me)]
    assert other == [7]
    assert pub.get_subscription_count() == 2 and pub.outside_readers() == 0


def test_the_message_is_handed_over_not_copied(graph: Graph) -> None:
    a, b = graph.node("a"), graph.node("b")
    got: list[String] = []
    b.create_subscription(String, "t", got.append, RELIABLE)
    msg = String(data="same")
    a.create_publisher(String, "t", LATCHED).publish(msg)
    graph.spin()
    assert got[0] is msg


def test_a_chain_of_nodes_runs_in_one_spin(graph: Graph) -> None:
    source, relay, sink = graph.node("source"), graph.node("relay"), graph.node("sink")
    out = relay.create_publisher(Int32, "b", LATCHED)
    relay.create_subscription(Int32, "a", lambda m: out.publish(Int32(data=m.data + 1)), RELIABLE)
    got: list[int] = []
    sink.create_subscription(Int32, "b", lambda m: got.append(m.data), RELIABLE)
    source.create_publisher(Int32, "a", LATCHED).publish(Int32(data=1))
    graph.spin()
    assert got == [2]


def test_keep_last_keeps_the_newest_depth_messages(graph: Graph) -> None:
    a, b = graph.node("a"), graph.node("b")
    last3: list[int] = []
    everything: list[int] = []
    b.create_subscription(Int32, "n", lambda m: last3.append(m.data), QoSProfile(depth=3))
    b.create_subscription(
        Int32, "n", lambda m: everything.append(m.data), QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1)
    )
    pub = a.create_publisher(Int32, "n", LATCHED)
    for i in range(10):
        pub.publish(Int32(data=i))
    graph.spin()
    assert last3 == [7, 8, 9]
    assert everything == list(range(10))


def test_a_late_transient_local_subscription_gets_what_the_publisher_kept(graph: Graph) -> None:
    a, b = graph.node("a"), graph.node("b")
    pub = a.create_publisher(Int32, "n", QoSProfile(depth=2, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    for i in range(5):
        pub.publish(Int32(data=i))
    late: list[int] = []
    volatile: list[int] = []
    b.create_subscription(
        Int32, "n", lambda m: late.append(m.data), QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    )
    b.create_subscription(Int32, "n", lambda m: volatile.append(m.data), QoSProfile(depth=10))
    graph.spin()
    assert late == [3, 4] and volatile == []


def test_qos_decides_a_match_as_dds_would(graph: Graph) -> None:
    a, b = graph.node("a"), graph.node("b")
    reliable: list[int] = []
    latched: list[int] = []
    b.create_subscription(Int32, "n", lambda m: reliable.append(m.data), RELIABLE)
    b.create_subscription(Int32, "n", lambda m: latched.append(m.data), LATCHED)
    best_effort = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)
    a.create_publisher(Int32, "n", best_effort).publish(Int32(data=1))  # reliable readers do not match it
    a.create_publisher(Int32, "n", QoSProfile(depth=5)).publish(Int32(data=2))  # volatile: not a latched reader
    graph.spin()
    assert reliable == [2] and latched == []


def test_a_raw_subscription_gets_the_bytes_dds_would_deliver(graph: Graph) -> None:
    a, b = graph.node("a"), graph.node("b")
    raw: list[bytes] = []
    b.create_subscription(String, "t", raw.append, RELIABLE, raw=True)
    msg = String(data="abc")
    a.create_publisher(String, "t", LATCHED).publish(msg)
    graph.spin()
    assert raw == [cdr.serialize(msg)]
    assert graph.intra.serialize_seconds > 0.0


def test_nothing_is_written_to_dds_without_a_reader_outside(graph: Graph) -> None:
    a, b = graph.node("a"), graph.node("b")
    b.create_subscription(String, "t", lambda m: None, RELIABLE)
    pub = a.create_publisher(String, "t", LATCHED)
    assert isinstance(pub, IntraPublisher)
    for _ in range(10):
        pub.publish(String(data="x"))
    graph.spin()
    assert pub.outside_readers() == 0
    assert graph.intra.serialize_seconds == 0.0  # not even serialised


def test_a_reader_outside_gets_every_message_and_the_local_one_no_echo(graph: Graph, outside: Outside) -> None:
    a, b = graph.node("a"), graph.node("b")
    local: list[str] = []
    b.create_subscription(String, "t", lambda m: local.append(m.data), RELIABLE)
    pub = a.create_publisher(String, "t", LATCHED)
    assert isinstance(pub, IntraPublisher)
    far: list[str] = []
    outside.node.create_subscription(String, "/t", lambda m: far.append(m.data), RELIABLE)
    wait_until(lambda: pub.outside_readers() == 1, graph.spin, what="the outside reader to match")
    for i in range(20):
        pub.publish(String(data=str(i)))

    def both() -> None:
        graph.spin()
        outside.spin()

    wait_until(lambda: len(far) == 20, both, what="the outside reader to get every message")
    for _ in range(20):  # time for an echo to arrive, if one were let through
        both()
    assert far == [str(i) for i in range(20)]
    assert local == [str(i) for i in range(20)]  # once each: the DDS echo was dropped


def test_a_publisher_outside_reaches_a_local_subscription(graph: Graph, outside: Outside) -> None:
    b = graph.node("b")
    got: list[str] = []
    b.create_subscription(String, "t", lambda m: got.append(m.data), RELIABLE)
    pub = outside.node.create_publisher(String, "/t", LATCHED)
    wait_until(lambda: pub.get_subscription_count() == 1, outside.spin, what="the local twin to match")
    pub.publish(String(data="from outside"))
    wait_until(lambda: got == ["from outside"], graph.spin, what="the message from outside")


def test_a_plain_rclpy_node_in_the_context_is_served_over_dds(graph: Graph) -> None:
    a = graph.node("a")
    plain = Node("plain", context=graph.context)
    graph.executor.add_node(plain)
    graph.nodes.append(plain)
    got: list[int] = []
    plain.create_subscription(Int32, "n", lambda m: got.append(m.data), RELIABLE)
    pub = a.create_publisher(Int32, "n", LATCHED)
    assert isinstance(pub, IntraPublisher)
    wait_until(lambda: pub.outside_readers() == 1, graph.spin, what="the plain subscription to match")
    pub.publish(Int32(data=5))
    wait_until(lambda: got == [5], graph.spin, what="the plain subscription's message")


def test_a_destroyed_subscription_gets_nothing_more(graph: Graph) -> None:
    a, b = graph.node("a"), graph.node("b")
    got: list[int] = []
    sub = b.create_subscription(Int32, "n", lambda m: got.append(m.data), RELIABLE)
    pub = a.create_publisher(Int32, "n", LATCHED)
    pub.publish(Int32(data=1))
    b.destroy_subscription(sub)  # before delivery: the queued message goes too
    pub.publish(Int32(data=2))
    graph.spin()
    assert got == []
    assert pub.get_subscription_count() == 0
    assert graph.intra.local_subscription_count("/n") == 0


def test_a_callback_that_takes_message_info_gets_one(graph: Graph) -> None:
    a, b = graph.node("a"), graph.node("b")
    infos: list[dict[str, object]] = []
    b.create_subscription(Int32, "n", lambda m, info: infos.append(info), RELIABLE)
    a.create_publisher(Int32, "n", LATCHED).publish(Int32(data=1))
    graph.spin()
    assert len(infos) == 1 and isinstance(infos[0]["source_timestamp"], int)


def test_a_callback_with_the_wrong_arity_is_refused(graph: Graph) -> None:
    b = graph.node("b")
    with pytest.raises(IntraProcessError, match=r"takes one argument \(the message\) or two"):
        b.create_subscription(Int32, "n", lambda: None, RELIABLE)


def test_an_exception_in_a_callback_leaves_the_rest_queued(graph: Graph) -> None:
    a, b = graph.node("a"), graph.node("b")
    got: list[int] = []

    def picky(m: Int32) -> None:
        if m.data == 1:
            raise RuntimeError("boom")
        got.append(m.data)

    b.create_subscription(Int32, "n", picky, RELIABLE)
    pub = a.create_publisher(Int32, "n", LATCHED)
    for i in range(3):
        pub.publish(Int32(data=i))
    with pytest.raises(RuntimeError, match=r"^boom$"):
        graph.spin()
    graph.spin()
    assert got == [0, 2]


def test_a_publish_from_another_thread_wakes_the_waiting_executor(graph: Graph) -> None:
    a, b = graph.node("a"), graph.node("b")
    got: list[float] = []
    b.create_subscription(Int32, "n", lambda m: got.append(time.monotonic()), RELIABLE)
    pub = a.create_publisher(Int32, "n", LATCHED)
    graph.spin(0.0)  # this thread is the one that spins
    sent = threading.Event()

    def later() -> None:
        time.sleep(0.2)
        pub.publish(Int32(data=1))
        sent.set()

    threading.Thread(target=later).start()
    start = time.monotonic()
    graph.spin(timeout=30.0)  # returns when woken, long before its timeout
    if not got:  # woken by the publish itself, before the delivery: the next spin delivers
        graph.spin(timeout=0.0)
    assert sent.is_set() and got
    assert time.monotonic() - start < 20.0


def test_one_context_is_spun_by_one_intra_process_executor(graph: Graph) -> None:
    node = graph.node("a")
    other = IntraProcessExecutor(context=graph.context)
    try:
        with pytest.raises(IntraProcessError, match="spun by one IntraProcessExecutor"):
            other.add_node(node)
    finally:
        other.shutdown()


def test_each_node_s_callback_time_is_counted(graph: Graph) -> None:
    a, b = graph.node("a"), graph.node("b", namespace="ns")
    b.create_subscription(Int32, "n", lambda m: time.sleep(0.001), RELIABLE)
    pub = a.create_publisher(Int32, "/ns/n", LATCHED)
    for i in range(3):
        pub.publish(Int32(data=i))
    graph.spin()
    cost = graph.intra.costs["/ns/b"]
    assert cost.calls == 3 and cost.seconds >= 0.003


def test_without_the_manager_a_composable_node_is_a_plain_node() -> None:
    fresh_domain()
    context = Context()
    rclpy.init(context=context, args=[])
    try:
        node = ComposableNode("alone", context=context)
        pub = node.create_publisher(Int32, "n", LATCHED)
        assert type(pub).__name__ == "Publisher"
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)


def test_time_sources_follow_clock_from_one_fan_out() -> None:
    fresh_domain()
    g = Graph(args=["--ros-args", "-p", "use_sim_time:=true"])
    try:
        sim, others = g.node("sim"), [g.node(f"n{i}") for i in range(3)]
        clock = sim.create_publisher(Clock, "/clock", contract.PUBLISHED)
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = 12, 345
        clock.publish(msg)
        g.spin()
        for node in (sim, *others):
            assert node.get_clock().now().nanoseconds == 12_000_000_345, node.get_name()
        # The time sources share one subscription (and one callback per /clock), and their
        # DDS twins are known as local: nothing goes over DDS.
        assert g.intra.costs["(time sources)"].calls == 1
        assert g.intra.local_subscription_count("/clock") == 1
        assert isinstance(clock, IntraPublisher) and clock.outside_readers() == 0
        assert g.intra.serialize_seconds == 0.0
        others[0].set_parameters([Parameter("use_sim_time", value=False)])  # its time source unsubscribes
        msg.clock.sec = 13
        clock.publish(msg)
        g.spin()
        assert sim.get_clock().now().nanoseconds == 13_000_000_345
        assert others[0].get_clock().now().nanoseconds > 1_000_000_000_000_000_000  # wall time again
    finally:
        g.close()


def test_once_a_reader_outside_listened_dds_gets_every_message(graph: Graph, outside: Outside) -> None:
    """So a transient-local reader that joins later gets a tail without holes, as from a DDS-only publisher."""
    a = graph.node("a")
    pub = a.create_publisher(Int32, "n", LATCHED)
    assert isinstance(pub, IntraPublisher)
    first: list[int] = []
    sub = outside.node.create_subscription(Int32, "/n", lambda m: first.append(m.data), RELIABLE)
    wait_until(lambda: pub.outside_readers() == 1, graph.spin, what="the first outside reader")
    for i in range(5):
        pub.publish(Int32(data=i))
    wait_until(lambda: len(first) == 5, outside.spin, what="the first reader's messages")
    outside.node.destroy_subscription(sub)
    wait_until(lambda: pub.outside_readers() == 0, graph.spin, what="the first reader to go")
    for i in range(5, 10):
        pub.publish(Int32(data=i))  # nobody outside listens: written all the same
    late: list[int] = []
    outside.node.create_subscription(Int32, "/n", lambda m: late.append(m.data), LATCHED)
    wait_until(lambda: len(late) == 10, outside.spin, what="the late reader's history")
    pub.publish(Int32(data=10))
    wait_until(lambda: len(late) == 11, outside.spin, what="the late reader's live message")
    assert late == list(range(11))


def test_collections_wait_for_the_end_of_the_block() -> None:
    import gc

    from quad_msgs_bridge.intra import collections_deferred

    assert gc.isenabled()
    with collections_deferred():
        assert not gc.isenabled()
        a: list[object] = []
        a.append(a)  # a cycle made inside the block ...
        del a
    assert gc.isenabled()
    assert gc.collect() == 0  # ... is collected as the block ends
    with pytest.raises(RuntimeError, match=r"^inside$"), collections_deferred():
        raise RuntimeError("inside")
    assert gc.isenabled()
    gc.disable()
    try:
        with collections_deferred():
            pass
        assert not gc.isenabled()  # a collector someone else turned off stays off
    finally:
        gc.enable()
