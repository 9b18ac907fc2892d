"""The topic table of docs/design.md sec. 4: names, types, QoS and frames."""

from __future__ import annotations

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, FluidPressure, Image, Imu, JointState, NavSatFix
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage
from trajectory_msgs.msg import MultiDOFJointTrajectory

from quad_msgs_bridge import contract
from quad_msgs_bridge.contract import ALL_TOPICS, Topic

EXPECTED = {
    "/clock": Clock,
    "imu/data_raw": Imu,
    "imu/data": Imu,
    "odom": Odometry,
    "motor_speeds": JointState,
    "command/motor_speed": JointState,
    "setpoint": PoseStamped,
    "command/trajectory": MultiDOFJointTrajectory,
    "sim/events": DiagnosticArray,
    "/tf": TFMessage,
    "/tf_static": TFMessage,
    "robot_description": String,
    "gps/fix": NavSatFix,
    "gps/vel": TwistStamped,
    "air_pressure": FluidPressure,
    "camera/image_raw": Image,
    "camera/depth/image_raw": Image,
    "camera/camera_info": CameraInfo,
    "estimate/odom": Odometry,
}


def test_the_table_is_the_documented_one() -> None:
    assert {t.name: t.msg_type for t in ALL_TOPICS} == EXPECTED
    assert len({t.name for t in ALL_TOPICS}) == len(ALL_TOPICS)


def test_named_constants() -> None:
    assert contract.CLOCK.name == "/clock"
    assert contract.IMU_RAW.name == "imu/data_raw"
    assert contract.IMU.name == "imu/data"
    assert contract.ODOM.name == "odom"
    assert contract.MOTOR_SPEEDS.name == "motor_speeds"
    assert contract.MOTOR_COMMAND.name == "command/motor_speed"
    assert contract.SETPOINT.name == "setpoint"
    assert contract.TRAJECTORY.name == "command/trajectory"  # RotorS's name


@pytest.mark.parametrize("topic", ALL_TOPICS, ids=lambda t: t.name)
def test_names_are_relative_except_clock_and_tf(topic: Topic) -> None:
    # Relative names follow the vehicle's namespace (/quad0/odom); /clock and tf2's topics are global.
    if topic in (contract.CLOCK, contract.TF, contract.TF_STATIC):
        assert topic.name.startswith("/")
    else:
        assert not topic.name.startswith(("/", "~")), topic.name
        assert all(part.isidentifier() for part in topic.name.split("/")), topic.name


@pytest.mark.parametrize("topic", ALL_TOPICS, ids=lambda t: t.name)
def test_qos_is_reliable_and_volatile_but_for_the_latched(topic: Topic) -> None:
    assert topic.qos.reliability == ReliabilityPolicy.RELIABLE
    latched = topic in (contract.TF_STATIC, contract.ROBOT_DESCRIPTION)
    # A latched topic is one message for later readers: only a transient-local reader gets it.
    assert topic.qos.durability == (DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
    assert topic.qos.history == HistoryPolicy.KEEP_LAST
    assert topic.qos.depth >= 1
    assert topic.description


@pytest.mark.parametrize("topic", ALL_TOPICS, ids=lambda t: t.name)
def test_publishers_offer_a_reliable_backlog_that_chain_readers_still_match(topic: Topic) -> None:
    pub = topic.publisher_qos
    assert pub.reliability == ReliabilityPolicy.RELIABLE
    assert pub.durability == DurabilityPolicy.TRANSIENT_LOCAL  # a late observer still gets step 0
    assert pub.depth >= topic.qos.depth
    # DDS request/offer: a publisher offering reliable + transient local serves a reader
    # asking for reliable (or best effort) + volatile, so the chain's readers match.
    assert topic.qos.depth <= pub.depth


def test_latched_topics_keep_one_message() -> None:
    for topic in (contract.TF_STATIC, contract.ROBOT_DESCRIPTION):
        assert topic.publisher_qos.depth == 1 and topic.publisher_qos.durability == DurabilityPolicy.TRANSIENT_LOCAL


def test_camera_topics_keep_a_shorter_history_that_still_covers_the_lag_the_others_cover() -> None:
    # 100 frames at 30 Hz on the 500 Hz tick span 1667 steps, more than LOCKSTEP_DEPTH.
    for topic in (contract.CAMERA_IMAGE, contract.CAMERA_DEPTH_IMAGE, contract.CAMERA_INFO):
        assert topic.qos.depth == topic.publisher_qos.depth == contract.CAMERA_DEPTH
    assert contract.CAMERA_DEPTH * 500.0 / 30.0 > contract.LOCKSTEP_DEPTH


def test_observers_ask_for_the_backlog() -> None:
    assert contract.OBSERVER.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert contract.OBSERVER.reliability == ReliabilityPolicy.RELIABLE


def test_frames() -> None:
    assert (contract.WORLD_FRAME, contract.BODY_FRAME, contract.IMU_FRAME) == ("odom", "base_link", "imu_link")


def test_topics_are_frozen() -> None:
    with pytest.raises(AttributeError):
        contract.ODOM.name = "other"  # type: ignore[misc]
