"""Recorder round trips, read back with the mcap library (not our code), and a real lockstep run recorded.

The recorder keeps every message it receives, including the simulator's
re-sends of a step at start-up (same stamp): the bag's counts must equal the
counts the simulator says it published.
"""

from __future__ import annotations

import ast
import re
import signal
from pathlib import Path

import pytest
import yaml
from bagsupport import KNOWN, TYPES, KnownPublisher, odometry, read_mcap
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosharness import RosHarness, wait_for

from quad_controller.scenario import load_scenario
from quad_msgs_bridge.paths import resolve
from quad_tools.bag.recorder import LogTime, Recorder, schema_for
from quad_tools.flight.graph import Graph, NodeSpec

N = 200  # per topic; below the publishers' depth of 1000, so transient-local covers any discovery delay

pytestmark = pytest.mark.integration


def check_metadata(bag: Path, counts: dict[str, int]) -> dict[str, object]:
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9
    assert meta["storage_identifier"] == "mcap"
    assert meta["relative_file_paths"] == [f"{bag.name}.mcap"]
    assert meta["message_count"] == sum(counts.values())
    assert meta["duration"]["nanoseconds"] > 0
    assert meta["starting_time"]["nanoseconds_since_epoch"] > 0
    assert meta["files"][0]["path"] == f"{bag.name}.mcap"
    assert meta["files"][0]["message_count"] == sum(counts.values())
    topics = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    assert {name: t["message_count"] for name, t in topics.items()} == counts
    for name, t in topics.items():
        tm = t["topic_metadata"]
        assert tm["serialization_format"] == "cdr"
        known = schema_for(tm["type"])
        assert known is not None and tm["type_description_hash"] == known[1], name
        qos = tm["offered_qos_profiles"]
        assert qos and qos[0]["reliability"] in ("reliable", "best_effort"), name
    return topics


def test_round_trip_in_process(ros: RosHarness, tmp_path: Path) -> None:
    recorder_node = ros.add(lambda ctx: Node("bag_test_recorder", context=ctx))
    pub = ros.add(lambda ctx: KnownPublisher(ctx))
    assert isinstance(pub, KnownPublisher)
    bag = tmp_path / "rt"
    recorder = Recorder(recorder_node, bag, topics=list(KNOWN), log=None)
    try:
        wait_for(lambda: set(recorder.topics) == set(KNOWN), timeout=30, what="the recorder to subscribe")
        wait_for(pub.matched, timeout=30, what="the recorder's subscriptions to match")
        for i in range(N):
            pub.publish_step(i)
        wait_for(lambda: recorder.counts == pub.sent, timeout=60, what=f"{pub.sent} recorded, have {recorder.counts}")
    finally:
        recorder.close()
    recorder.close()  # idempotent
    assert recorder.topics == TYPES

    back = read_mcap(bag / "rt.mcap", decode=["/odom"])
    assert back.types == TYPES
    assert back.counts == pub.sent == dict.fromkeys(KNOWN, N)
    assert back.log_times == sorted(back.log_times)
    assert back.statistics is not None and back.statistics.message_count == 4 * N
    for i, got in enumerate(back.decoded["/odom"]):
        want = odometry(i)
        assert got.header.stamp.sec == want.header.stamp.sec and got.header.stamp.nanosec == want.header.stamp.nanosec
        assert got.header.frame_id == "odom" and got.child_frame_id == "base_link"
        assert got.pose.pose.position.x == want.pose.pose.position.x
        assert got.pose.pose.position.z == want.pose.pose.position.z
        assert got.twist.twist.angular.x == want.twist.twist.angular.x
    topics = check_metadata(bag, back.counts)
    qos = topics["/odom"]["topic_metadata"]["offered_qos_profiles"]  # type: ignore[index]
    assert qos[0]["reliability"] == "reliable" and qos[0]["durability"] == "transient_local"


@pytest.mark.parametrize("record_clock", [True, False], ids=["clock-recorded", "clock-not-recorded"])
def test_sim_time_log_times_follow_clock(ros: RosHarness, tmp_path: Path, record_clock: bool) -> None:
    recorder_node = ros.add(lambda ctx: Node("bag_test_recorder_sim", context=ctx))
    pub = ros.add(lambda ctx: KnownPublisher(ctx, name="bag_test_pub_sim"))
    assert isinstance(pub, KnownPublisher)
    bag = tmp_path / "sim"
    topics = list(KNOWN) if record_clock else ["/odom"]
    recorder = Recorder(recorder_node, bag, topics=topics, log=None, log_time=LogTime.SIM)
    try:
        wait_for(lambda: set(recorder.topics) == set(topics), timeout=30, what="the recorder to subscribe")
        # /clock is subscribed either way: for the stamps, if not to record it.
        wait_for(
            lambda: all(pub.pubs[t].get_subscription_count() >= 1 for t in ("/odom", "/clock")),
            timeout=30,
            what="the recorder's subscriptions to match",
        )
        for i in range(N):
            pub.publish_step(i)  # /odom i, then /clock i (KNOWN's order)
        want = {t: pub.sent[t] for t in topics}
        wait_for(lambda: recorder.counts == want, timeout=60, what=f"{want} recorded, have {recorder.counts}")
    finally:
        recorder.close()
    back = read_mcap(bag / "sim.mcap", decode=["/odom"])
    step = 2_000_000  # bagsupport.clock(i) is i steps of 2 ms
    # Sim time, not wall time: the bag lasts N - 1 steps and never runs ahead of /clock.
    assert max(back.log_times) <= (N - 1) * step
    assert max(back.log_times) >= (N - 2) * step
    assert back.log_times == sorted(back.log_times)
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["starting_time"]["nanoseconds_since_epoch"] < step * N


def test_adapts_to_a_best_effort_volatile_publisher(ros: RosHarness, tmp_path: Path) -> None:
    best_effort = QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=10,
        reliability=ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.VOLATILE,
    )
    recorder_node = ros.add(lambda ctx: Node("bag_test_recorder_be", context=ctx))
    pub = ros.add(lambda ctx: KnownPublisher(ctx, qos=best_effort, name="bag_test_pub_be"))
    assert isinstance(pub, KnownPublisher)
    bag = tmp_path / "be"
    recorder = Recorder(recorder_node, bag, topics=["/odom"], log=None)
    try:
        # A reliable reader would never match a best-effort writer: it matching shows the adaptation.
        wait_for(lambda: pub.pubs["/odom"].get_subscription_count() >= 1, timeout=30, what="a match")
        sub = recorder._topics["/odom"].subscription
        assert sub.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
        assert sub.qos_profile.durability == DurabilityPolicy.VOLATILE
        pub.pubs["/odom"].publish(odometry(1))
        wait_for(lambda: recorder.counts.get("/odom", 0) >= 1, timeout=30, what="one message")
    finally:
        recorder.close()
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    qos = meta["topics_with_message_count"][0]["topic_metadata"]["offered_qos_profiles"][0]
    assert (qos["reliability"], qos["durability"]) == ("best_effort", "volatile")


def test_round_trip_with_the_record_verb(ros: RosHarness, procs: object, tmp_path: Path) -> None:
    pub = ros.add(lambda ctx: KnownPublisher(ctx))
    assert isinstance(pub, KnownPublisher)
    bag = tmp_path / "verb"
    proc = procs.quadsim("bag", "record", *KNOWN, "-o", str(bag), stderr=tmp_path / "record.err")  # type: ignore[attr-defined]
    wait_for(pub.matched, timeout=60, what="`quadsim bag record` to subscribe")
    for i in range(N):
        pub.publish_step(i)
    # Reliable and transient-local: it has them all once its history has been acked.
    for p in pub.pubs.values():
        p.wait_for_all_acked()
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=60) == 0, (tmp_path / "record.err").read_text()
    err = (tmp_path / "record.err").read_text()
    for topic in KNOWN:
        assert f"Subscribed to topic '{topic}'" in err
    assert "Traceback" not in err
    back = read_mcap(bag / "verb.mcap", decode=["/odom"])
    assert back.counts == dict.fromkeys(KNOWN, N)
    assert back.types == TYPES
    assert back.log_times == sorted(back.log_times)
    assert back.decoded["/odom"][-1].pose.pose.position.x == float(N - 1)
    check_metadata(bag, back.counts)


# --- a real lockstep run --------------------------------------------------------------------------


def lockstep_graph(log_dir: Path, duration: float) -> Graph:
    scenario = load_scenario(resolve("scenarios", "paper"))
    sim = {
        "use_sim_time": True,
        "lockstep": True,
        "lockstep_timeout": 60.0,
        "initial_position": list(scenario.initial_position),
        "initial_rotor_speed": 411.64,
        "duration": duration,
        "wait_for_subscribers": 2,  # the PID node and the recorder
    }
    return Graph(
        [
            NodeSpec("sim_node", "quad_sim.node.sim_node", sim),
            NodeSpec("filter_node", "quad_controller.filter_node", {"use_sim_time": True}),
            NodeSpec("pid_node", "quad_controller.pid_node", {"use_sim_time": True}),
            NodeSpec("setpoint_node", "quad_controller.setpoint_node", {"use_sim_time": True, "scenario": "paper"}),
        ],
        log_dir=log_dir,
    )


def published_counts(log: str) -> dict[str, int]:
    match = re.search(r"published (\{[^}]*\})", log)
    assert match, log[-2000:]
    counts: dict[str, int] = ast.literal_eval(match.group(1))
    return {(k if k.startswith("/") else "/" + k): v for k, v in counts.items()}


def test_records_a_lockstep_run(ros: RosHarness, tmp_path: Path) -> None:
    recorder_node = ros.add(lambda ctx: Node("bag_test_lockstep_recorder", context=ctx))
    bag = tmp_path / "run"
    # All topics, as `bag record -a --use-sim-time`, and so fly's recorder.
    recorder = Recorder(recorder_node, bag, log=None, log_time=LogTime.SIM)
    try:
        with lockstep_graph(tmp_path / "logs", 1.0) as graph:
            sim = graph.get("sim_node")
            wait_for(lambda: sim.process.poll() is not None, timeout=300, what="the simulator to finish 1 s")
            assert sim.process.returncode == 0, sim.tail()
            published = published_counts(sim.log_path.read_text())
            wait_for(
                lambda: all(recorder.counts.get(t, 0) >= n for t, n in published.items()),
                timeout=60,
                what=f"the recorder to catch up with {published}, has {recorder.counts}",
            )
    finally:
        recorder.close()
    back = read_mcap(bag / "run.mcap", decode=["/odom"])
    for topic, n in published.items():
        assert back.counts.get(topic, 0) == n, (topic, back.counts, published)
    stamps = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in back.decoded["/odom"]}
    assert len(stamps) == 501  # 1 s at 500 Hz, plus t = 0; the rest are start-up re-sends of a step
    assert back.counts["/odom"] - 501 == back.counts["/clock"] - 501  # re-sends repeat every topic of the step
    for topic in ("/imu/data", "/setpoint", "/command/motor_speed"):
        assert back.counts.get(topic, 0) >= 500, (topic, back.counts)
    assert back.log_times == sorted(back.log_times)
    # Sim time: the bag spans the run's 1 s of sim time, not the wall time it took.
    assert (back.log_times[0], back.log_times[-1]) == (0, 1_000_000_000)
