"""FoxgloveBridge on a node of this process, read by a plain websockets client: what it serves, at which times.

The publisher is a test node over DDS; the client speaks the protocol itself (subprotocol
foxglove.sdk.v1), so the frames are checked as a viewer gets them. Timeouts are hang guards.
"""

from __future__ import annotations

import socket
from collections.abc import Iterator
from contextlib import contextmanager

import pytest
from bagsupport import TYPES, KnownPublisher, clock, odometry
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from rosharness import RosHarness, wait_for
from std_msgs.msg import String
from websockets.sync.client import ClientConnection, connect
from websockets.typing import Subprotocol

from quad_msgs_bridge import contract
from quad_tools.bridge.foxglove import FoxgloveBridge
from quad_tools.bridge.wire import SUBPROTOCOL, MessageFrame, TimeFrame, advertised, decode_frame, subscribe
from quad_tools.errors import CliError
from quad_tools.netports import check_free, free_port

pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("own_domain")]

STEP = 2_000_000  # ns: bagsupport's messages i are stamped i * 2 ms


@contextmanager
def client(bridge: FoxgloveBridge, *, max_queue: int | None = None) -> Iterator[ClientConnection]:
    protocols = [Subprotocol(SUBPROTOCOL)]
    with connect(
        bridge.url, subprotocols=protocols, proxy=None, max_size=None, max_queue=max_queue, close_timeout=1
    ) as ws:
        yield ws


def channels(ws: ClientConnection, topics: set[str]) -> dict[str, int]:
    """Read until every one of ``topics`` is advertised; topic -> channel id of everything advertised."""
    found: dict[str, int] = {}
    while not topics <= set(found):
        message = ws.recv(timeout=30)
        if isinstance(message, str):
            found.update({t: c["id"] for t, c in advertised(message).items()})
    return found


def next_message(ws: ClientConnection, times: list[int], timeout: float = 30) -> MessageFrame:
    """The next message frame; the time frames before it go to ``times``. TimeoutError if none comes."""
    while True:
        message = ws.recv(timeout=timeout)
        if isinstance(message, str):
            continue
        frame = decode_frame(message)
        if isinstance(frame, TimeFrame):
            times.append(frame.time)
        else:
            return frame


def is_free(port: int) -> bool:
    try:
        check_free(port, "the test")
    except CliError:
        return False
    return True


@pytest.fixture
def pub(ros: RosHarness) -> KnownPublisher:
    node = ros.add(lambda ctx: KnownPublisher(ctx, name="bridge_test_pub"))
    assert isinstance(node, KnownPublisher)
    return node


@pytest.fixture
def bridge_node(ros: RosHarness) -> Node:
    return ros.add(lambda ctx: Node("bridge_test_node", context=ctx))


def test_serves_every_topic_on_sim_time(bridge_node: Node, pub: KnownPublisher) -> None:
    lines: list[str] = []
    bridge = FoxgloveBridge(bridge_node, port=free_port(), log=lines.append)
    try:
        assert bridge.url.startswith("ws://127.0.0.1:")
        wait_for(lambda: bridge.topics == TYPES, timeout=30, what=f"the bridge to serve {TYPES}, has {bridge.topics}")
        wait_for(pub.matched, timeout=30, what="the bridge's subscriptions to match")
        assert "Serving topic '/odom' (nav_msgs/msg/Odometry)" in lines
        with client(bridge) as ws:
            ids = channels(ws, set(TYPES))
            ws.send(subscribe({1: ids["/odom"], 2: ids["/clock"]}))
            times: list[int] = []
            # Before any /clock the log time is 0. The server takes the subscription in its own
            # time, and what was logged before is not for this client: publish until one comes.
            sent = 0
            for _ in range(300):  # hang guard
                pub.pubs["/odom"].publish(odometry(0))
                sent += 1
                try:
                    first = next_message(ws, times, timeout=0.1)
                    break
                except TimeoutError:
                    continue
            assert (first.subscription, first.log_time) == (1, 0)
            wait_for(lambda: bridge.counts["/odom"] == sent, timeout=30, what="every odometry 0 through the bridge")
            while True:  # the rest of the odometry 0 sent while the subscription took
                try:
                    assert next_message(ws, times, timeout=0.5).log_time == 0
                except TimeoutError:
                    break
            for i in range(1, 6):
                pub.pubs["/clock"].publish(clock(i))
                wait_for(lambda: bridge.sim_time_ns == i * STEP, timeout=30, what=f"/clock {i}")  # noqa: B023
                pub.pubs["/odom"].publish(odometry(i))
                got = {frame.subscription: frame for frame in (next_message(ws, times), next_message(ws, times))}
                assert got[2].log_time == i * STEP  # /clock, at its own time
                assert got[1].log_time == i * STEP  # odometry, at the newest /clock
                odom = deserialize_message(got[1].data, Odometry)
                assert odom.pose.pose.position.z == odometry(i).pose.pose.position.z
            assert times == [i * STEP for i in range(1, 6)]  # the server's time: each /clock
        assert bridge.counts == {"/odom": sent + 5, "/clock": 5, "/imu/data_raw": 0, "/motor_speeds": 0}
        pub.pubs["/clock"].publish(clock(3))  # an older /clock (a re-send): the time stays
        wait_for(lambda: bridge.counts["/clock"] == 6, timeout=30, what="the re-sent /clock")
        assert bridge.sim_time_ns == 5 * STEP
    finally:
        bridge.close()
    bridge.close()  # idempotent
    port = int(bridge.url.rsplit(":", 1)[1])
    wait_for(lambda: is_free(port), timeout=30, what="the port to be free again")


def test_the_topics_asked_for_and_the_time_from_clock_all_the_same(bridge_node: Node, pub: KnownPublisher) -> None:
    bridge = FoxgloveBridge(bridge_node, port=free_port(), topics=["odom"], log=None)
    try:
        wait_for(lambda: bridge.topics == {"/odom": TYPES["/odom"]}, timeout=30, what="/odom served")
        wait_for(
            lambda: pub.pubs["/clock"].get_subscription_count() >= 1, timeout=30, what="/clock subscribed for the time"
        )
        pub.pubs["/clock"].publish(clock(7))
        wait_for(lambda: bridge.sim_time_ns == 7 * STEP, timeout=30, what="the time from /clock")
        assert "/clock" not in bridge.counts  # not served
        with client(bridge) as ws:
            assert set(channels(ws, {"/odom"})) == {"/odom"}
    finally:
        bridge.close()


def test_a_port_in_use_is_refused(bridge_node: Node) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        sock.listen(1)
        port = int(sock.getsockname()[1])
        with pytest.raises(
            CliError, match=rf"^Foxglove bridge: port {port} on 127\.0\.0\.1 is in use; choose another$"
        ):
            FoxgloveBridge(bridge_node, port=port, log=None)


def test_close_with_a_client_that_stopped_reading(ros: RosHarness, bridge_node: Node) -> None:
    """The server's queue for that client drops, the callbacks never wait, and close() frees the port all the same."""
    lines: list[str] = []
    port = free_port()
    big = ros.add(lambda ctx: Node("bridge_test_big", context=ctx))
    publisher = big.create_publisher(String, "/big", contract.PUBLISHED)
    bridge = FoxgloveBridge(bridge_node, port=port, log=lines.append)
    try:
        wait_for(lambda: "/big" in bridge.topics, timeout=30, what="/big served")
        wait_for(lambda: publisher.get_subscription_count() >= 1, timeout=30, what="the bridge to subscribe /big")
        with client(bridge, max_queue=1) as ws:
            ws.send(subscribe({1: channels(ws, {"/big"})["/big"]}))
            # 40 MB the client never reads: far beyond the socket buffers, so the server's
            # writer to it is stuck, and its queue (1024 messages) overflows.
            message = String(data="x" * 100_000)
            for _ in range(400):
                publisher.publish(message)
            wait_for(lambda: bridge.counts["/big"] == 400, timeout=60, what="every message through the bridge")
            bridge.close()
        wait_for(lambda: is_free(port), timeout=30, what="the port to be free again")
    finally:
        bridge.close()
    assert any("does not read" in line for line in lines), lines


def test_a_client_that_comes_late_still_gets_a_latched_topic(ros: RosHarness, bridge_node: Node) -> None:
    """/tf_static and robot_description are published once: a client subscribing after gets the last one."""
    from tf2_msgs.msg import TFMessage

    from quad_tools.bridge.foxglove import latched

    latcher = ros.add(lambda ctx: Node("bridge_test_latcher", context=ctx))
    description = latcher.create_publisher(String, "/robot_description", contract.LATCHED)
    volatile = latcher.create_publisher(String, "/chatter", contract.PUBLISHED)
    assert latched("/a", [contract.LATCHED]) and not latched("/a", [contract.PUBLISHED]) and not latched("/a", [])
    assert not latched("/a", [contract.LATCHED, contract.PUBLISHED])
    # By name too: DDS reports another process's writer without its depth.
    assert latched("/tf_static", []) and latched("/quad0/robot_description", [contract.PUBLISHED])
    assert TFMessage  # /tf_static's type: the same QoS (contract.TF_STATIC)
    bridge = FoxgloveBridge(bridge_node, port=free_port(), log=None)
    try:
        wait_for(lambda: "/robot_description" in bridge.topics and "/chatter" in bridge.topics, timeout=30, what="both")
        wait_for(lambda: description.get_subscription_count() >= 1, timeout=30, what="a match")
        description.publish(String(data="<robot/>"))
        volatile.publish(String(data="once"))
        wait_for(lambda: bridge.counts["/robot_description"] == 1, timeout=30, what="the description at the bridge")
        wait_for(lambda: bridge.counts["/chatter"] == 1, timeout=30, what="the chatter at the bridge")
        with client(bridge) as ws:  # connects after both were published
            ids = channels(ws, {"/robot_description", "/chatter"})
            ws.send(subscribe({1: ids["/robot_description"], 2: ids["/chatter"]}))
            frame = next_message(ws, [], timeout=30)
            assert frame.subscription == 1 and deserialize_message(frame.data, String).data == "<robot/>"
            with pytest.raises(TimeoutError):  # a volatile topic's past is not replayed
                next_message(ws, [], timeout=1.0)
    finally:
        bridge.close()
