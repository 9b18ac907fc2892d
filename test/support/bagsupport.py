"""Helpers of the bag tests: known messages, a publisher node, bags written without ROS, an independent reader.

The reader is the ``mcap`` library with the ``mcap_ros2`` decoder, never our
own code, so a round trip checks the files, not our reading of them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

from quad_msgs_bridge import contract


def odometry(i: int) -> Odometry:
    msg = Odometry()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(i * 2_000_000, 1_000_000_000)
    msg.header.frame_id = "odom"
    msg.child_frame_id = "base_link"
    msg.pose.pose.position.x = float(i)
    msg.pose.pose.position.z = 1.0 + i * 1e-3
    msg.pose.pose.orientation.w = 1.0
    msg.twist.twist.angular.x = -0.5 * i
    return msg


def imu(i: int) -> Imu:
    msg = Imu()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(i * 2_000_000, 1_000_000_000)
    msg.header.frame_id = "imu_link"
    msg.angular_velocity.x = 0.01 * i
    msg.linear_acceleration.z = 9.81
    msg.orientation_covariance[0] = -1.0
    return msg


def joint_state(i: int) -> JointState:
    msg = JointState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(i * 2_000_000, 1_000_000_000)
    msg.name = [f"rotor_{k}" for k in range(4)]
    msg.velocity = [400.0 + i, 401.0, 402.0, 403.0]
    return msg


def clock(i: int) -> Clock:
    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = divmod(i * 2_000_000, 1_000_000_000)
    return msg


# topic -> message factory, one per type the round trip covers
KNOWN = {"/odom": odometry, "/imu/data_raw": imu, "/motor_speeds": joint_state, "/clock": clock}
TYPES = {
    "/odom": "nav_msgs/msg/Odometry",
    "/imu/data_raw": "sensor_msgs/msg/Imu",
    "/motor_speeds": "sensor_msgs/msg/JointState",
    "/clock": "rosgraph_msgs/msg/Clock",
}


class KnownPublisher(Node):
    """Publishes KNOWN messages on the contract's publisher QoS (or ``qos``), counting what it sent."""

    def __init__(self, context: Context, *, qos: QoSProfile = contract.PUBLISHED, name: str = "bag_test_pub") -> None:
        super().__init__(name, context=context)
        self.pubs = {topic: self.create_publisher(type(make(0)), topic, qos) for topic, make in KNOWN.items()}
        self.sent = dict.fromkeys(KNOWN, 0)

    def publish_step(self, i: int) -> None:
        for topic, make in KNOWN.items():
            self.pubs[topic].publish(make(i))
            self.sent[topic] += 1

    def matched(self, n: int = 1) -> bool:
        return all(p.get_subscription_count() >= n for p in self.pubs.values())


@dataclass
class ReadBack:
    """What the independent reader found in a bag."""

    types: dict[str, str] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    log_times: list[int] = field(default_factory=list)
    decoded: dict[str, list[Any]] = field(default_factory=dict)
    statistics: Any = None


def read_mcap(path: Path, *, decode: Sequence[str] = ()) -> ReadBack:
    out = ReadBack()
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        out.statistics = None if summary is None else summary.statistics
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            out.types[channel.topic] = schema.name if schema is not None else ""
            out.counts[channel.topic] = out.counts.get(channel.topic, 0) + 1
            out.log_times.append(message.log_time)
            if channel.topic in decode:
                out.decoded.setdefault(channel.topic, []).append(decoded)
    return out


def bag_qos(reliable: bool = True, transient: bool = True) -> Qos:
    infinite = QosTime(9223372036, 854775807)
    return Qos(
        QosHistory.UNKNOWN,
        0,
        QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
        QosDurability.TRANSIENT_LOCAL if transient else QosDurability.VOLATILE,
        infinite,
        infinite,
        QosLiveliness.AUTOMATIC,
        infinite,
        False,
    )


START_NS = 1_700_000_000_000_000_000  # Nov 14 2023 22:13:20 UTC


def write_bag(path: Path, *, steps: int, period_ns: int = 10_000_000, topics: Sequence[str] = tuple(KNOWN)) -> None:
    """A bag of ``steps`` KNOWN messages per topic, message i of every topic at START_NS + i * period_ns."""
    store = get_typestore(Stores.ROS2_JAZZY)
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    conns = {t: writer.add_connection(t, TYPES[t], typestore=store, offered_qos_profiles=[bag_qos()]) for t in topics}
    for i in range(steps):
        for t in topics:
            writer.write(conns[t], START_NS + i * period_ns, serialize_message(KNOWN[t](i)))
    writer.close()


def topic_digests(bag_dir: Path) -> dict[str, str]:
    """SHA-256 of every topic's message bytes in order, read with the mcap library.

    How often the simulator re-sends step 0 while discovery completes depends on the
    wall clock, so a message whose bytes equal the previous one on its topic (a
    re-send) is left out; everything else must match bit for bit.
    """
    import hashlib

    hashes: dict[str, Any] = {}
    last: dict[str, bytes] = {}
    with next(bag_dir.glob("*.mcap")).open("rb") as f:
        for _, channel, message in make_reader(f).iter_messages():
            if last.get(channel.topic) == message.data:
                continue
            last[channel.topic] = message.data
            hashes.setdefault(channel.topic, hashlib.sha256()).update(message.data)
    return {topic: h.hexdigest() for topic, h in sorted(hashes.items())}
