"""The fly listener's command lateness: steps behind the newest /clock and ms since the step's /clock,
from message objects (on the intra-process path) and from raw bytes (over DDS) alike."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
import rclpy
from rclpy.context import Context
from rosgraph_msgs.msg import Clock

from quad_msgs_bridge import cdr, contract
from quad_msgs_bridge import conversions as cv
from quad_tools.flight.monitor import Monitor

STEP = 2_000_000


@pytest.fixture(params=[False, True], ids=["objects", "raw"])
def monitor(request: pytest.FixtureRequest) -> Iterator[Monitor]:
    context = Context()
    rclpy.init(context=context, args=[])
    node = Monitor(context=context, raw=request.param)
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)


def clock(monitor: Monitor, k: int) -> None:
    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = divmod(k * STEP, 1_000_000_000)
    monitor._on_clock(msg)


def command(monitor: Monitor, k: int) -> None:
    """What the command subscription's callback is handed: an object, or its CDR bytes."""
    sub = next(s for s in monitor.subscriptions if s.topic_name == "/" + contract.MOTOR_COMMAND.name)
    msg = cv.speeds_msg(stamp_ns=k * STEP, names=["r0", "r1", "r2", "r3"], speeds=[400.0] * 4)
    sub.callback(cdr.serialize(msg) if sub.raw else msg)


def test_a_command_for_the_newest_step_is_on_time_and_a_later_one_counts_its_steps(monitor: Monitor) -> None:
    for k in range(3):
        clock(monitor, k)
    command(monitor, 2)  # the newest step's: on time
    for k in range(3, 7):
        clock(monitor, k)
    command(monitor, 3)  # three steps behind step 6
    command(monitor, 3)  # an answer again (a re-send): not counted twice
    command(monitor, 1)  # older than one counted: not counted
    late = monitor.record.latency
    assert [(stamp, steps) for stamp, steps, _ in late] == [(2 * STEP, 0.0), (3 * STEP, 3.0)]
    assert all(ms is not None and ms >= 0.0 for _, _, ms in late)
    assert monitor.period_ns == STEP
    assert len(monitor.recent_lateness()) == 2
    assert monitor.recent_lateness() == []  # only what came since the last call


def deliver(monitor: Monitor, topic: str, msg: object) -> None:
    """What the subscription of ``topic`` is handed: the object, or its CDR bytes."""
    sub = next(s for s in monitor.subscriptions if s.topic_name == topic)
    sub.callback(cdr.serialize(msg) if sub.raw else msg)


def test_the_listener_counts_every_message_it_received_re_sends_included(monitor: Monitor) -> None:
    speeds = [400.0] * 4
    for k in (0, 0, 1, 2, 2, 2):  # steps 0 and 2 re-sent: six messages, three stamps
        clock(monitor, k)
        deliver(
            monitor,
            "/" + contract.MOTOR_SPEEDS.name,
            cv.speeds_msg(stamp_ns=k * STEP, names=list("abcd"), speeds=speeds),
        )
    deliver(monitor, "/" + contract.MOTOR_SPEEDS.name, cv.speeds_msg(stamp_ns=0, names=list("abcd"), speeds=speeds))
    counts = monitor.topic_counts()
    assert counts["/clock"] == 6
    assert counts["/" + contract.MOTOR_SPEEDS.name] == 7  # an out-of-order stamp is received all the same
    assert len(monitor.record.motor_speeds.stamps) == 3  # while the record keeps the first of each stamp
    assert counts["/" + contract.ODOM.name] == 0 and counts["/" + contract.EVENTS.name] == 0
    assert set(counts) == {s.topic_name for s in monitor.subscriptions}  # one per topic it subscribes


def test_a_listener_of_several_vehicles_counts_each_vehicles_topics() -> None:
    context = Context()
    rclpy.init(context=context, args=[])
    node = Monitor(context=context, namespaces=("quad0", "quad1"), raw=False)
    try:
        deliver(
            node,
            "/quad1/odom",
            cv.odometry_msg(
                stamp_ns=0,
                position=[0.0, 0.0, 1.0],
                orientation=[0.0, 0.0, 0.0, 1.0],
                linear_velocity=[0.0] * 3,
                angular_velocity=[0.0] * 3,
            ),
        )
        counts = node.topic_counts()
        assert counts["/quad1/odom"] == 1 and counts["/quad0/odom"] == 0
        assert "/odom" not in counts and counts["/clock"] == 0
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)
