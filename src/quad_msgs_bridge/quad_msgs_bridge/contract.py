"""The topic contract (docs/design.md sec. 4): names, types, QoS and frame ids, in one place.

Names are relative, so a vehicle under a namespace (``/quad0/odom``) needs no
change here; only ``/clock``, ``/tf`` and ``/tf_static`` are absolute. Any ROS 2 client that follows this
table can replace one of our nodes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, FluidPressure, Image, Imu, JointState, NavSatFix
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage
from trajectory_msgs.msg import MultiDOFJointTrajectory

# Frames (REP-103/105): world ENU, body FLU; the IMU sits at the body origin.
WORLD_FRAME = "odom"
BODY_FRAME = "base_link"
IMU_FRAME = "imu_link"
GPS_FRAME = "gps_link"  # at the body origin, like imu_link
CAMERA_FRAME = "camera_optical"  # REP-103 optical: z forward, x right, y down; mounted on base_link

# A lockstep step is a handful of messages, but a recorder or monitor may lag
# behind the chain by hundreds of steps on a loaded 2-core machine; a deep
# reliable history keeps it from losing any while the simulator runs ahead. A reader outside
# the process is waited for every 250 steps (quad_msgs_bridge/readers.py), well within it.
LOCKSTEP_DEPTH = 1000


def _reliable(depth: int, durability: DurabilityPolicy) -> QoSProfile:
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE, durability=durability
    )


# What the nodes of the chain subscribe with: reliable, and no backlog, since a
# controller that joins late must answer the current step, not old ones.
RELIABLE = _reliable(LOCKSTEP_DEPTH, DurabilityPolicy.VOLATILE)
# What every publisher offers: the same, plus the last LOCKSTEP_DEPTH messages
# for a reader that asks for them. Discovery is not symmetric: the simulator
# can see a new reader before that reader accepts its data, so without this an
# observer could miss the first step of a run. Volatile readers still match.
PUBLISHED = _reliable(LOCKSTEP_DEPTH, DurabilityPolicy.TRANSIENT_LOCAL)
# What observers (a monitor, a recorder, the tests) subscribe with: the backlog too, and keep-all.
# DDS acknowledges receipt, not reading: a keep-last reader whose callbacks fall more than its depth
# behind overwrites its own oldest messages whatever the writer waits for (measured: with the
# isolated layout under load, fly's recorder lost 80-690 of 3001 steps mid-flight at depth 1000).
OBSERVER = QoSProfile(
    history=HistoryPolicy.KEEP_ALL,
    depth=LOCKSTEP_DEPTH,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
# rclpy's own time source subscribes best effort, volatile, depth 1; a reliable
# transient-local publisher serves it and our subscribers alike.
CLOCK_QOS = RELIABLE
# Camera frames are 0.2-0.3 MB each at 320x240: a history of LOCKSTEP_DEPTH of them would hold
# 0.5 GB per vehicle. 100 frames still cover a lag of 1667 steps at 30 Hz on the 500 Hz tick,
# more than the other topics' 1000.
CAMERA_DEPTH = 100
CAMERA_QOS = _reliable(CAMERA_DEPTH, DurabilityPolicy.VOLATILE)
CAMERA_PUBLISHED = _reliable(CAMERA_DEPTH, DurabilityPolicy.TRANSIENT_LOCAL)
# What tf2's static broadcaster offers and its listener asks for, and robot_state_publisher's
# robot_description: the one latest message, latched, for whoever comes later.
LATCHED = _reliable(1, DurabilityPolicy.TRANSIENT_LOCAL)


@dataclass(frozen=True)
class Topic:
    name: str
    msg_type: Any
    qos: QoSProfile  # for subscribers in the chain
    description: str
    publisher_qos: QoSProfile = field(default_factory=lambda: PUBLISHED)


CLOCK = Topic("/clock", Clock, CLOCK_QOS, "sim time, one message per sensor step")
IMU_RAW = Topic("imu/data_raw", Imu, RELIABLE, "gyro and specific force in imu_link; orientation_covariance[0] = -1")
IMU = Topic("imu/data", Imu, RELIABLE, "imu/data_raw with the complementary filter's orientation")
ODOM = Topic("odom", Odometry, RELIABLE, "ground truth; pose in odom, twist in base_link")
MOTOR_SPEEDS = Topic("motor_speeds", JointState, RELIABLE, "measured rotor speeds after motor dynamics, rad/s")
MOTOR_COMMAND = Topic(
    "command/motor_speed", JointState, RELIABLE, "rotor speed command, rad/s; stamp = sim time of the state it answers"
)
SETPOINT = Topic(
    "setpoint",
    PoseStamped,
    RELIABLE,
    "altitude (position.z) and attitude (orientation) reference; x, y: the horizontal position reference, if any",
)
# The position reference, RotorS's way: one point per lockstep step, stamped with that step.
TRAJECTORY = Topic(
    "command/trajectory",
    MultiDOFJointTrajectory,
    RELIABLE,
    "position reference: one point of joint base_link (transform in odom, velocity and acceleration in odom); "
    "stamp = the step",
)
# The joint a trajectory point is for: the vehicle's body.
TRAJECTORY_JOINT = BODY_FRAME

EVENTS = Topic(
    "sim/events",
    DiagnosticArray,
    RELIABLE,
    "run events (crash, flip, collision, controller_timeout), all vehicles; one status, name = kind",
)

# What a ROS viewer places things with (RViz, Foxglove, the live view). /tf and /tf_static are
# global as tf2 has them; frames are prefixed by the vehicle's namespace in a swarm (quad_sim.world.frames).
TF = Topic("/tf", TFMessage, RELIABLE, "odom -> base_link of every vehicle, every step, stamped with the step")
TF_STATIC = Topic(
    "/tf_static",
    TFMessage,
    LATCHED,
    "base_link -> imu_link, gps_link, rotor_i, camera_link -> camera_optical; latched",
    LATCHED,
)
ROBOT_DESCRIPTION = Topic(
    "robot_description",
    String,
    LATCHED,
    "URDF of the vehicle (quad_sim.physics.urdf.description_urdf); latched",
    LATCHED,
)

# Optional sensors (config/sensors/*.yaml); published only when enabled there.
GPS_FIX = Topic("gps/fix", NavSatFix, RELIABLE, "GPS fix around the configured geodetic origin; diagonal covariance")
GPS_VELOCITY = Topic("gps/vel", TwistStamped, RELIABLE, "GPS velocity, m/s, in odom (ENU)")
AIR_PRESSURE = Topic("air_pressure", FluidPressure, RELIABLE, "barometer static pressure, Pa (ISA)")
CAMERA_IMAGE = Topic(
    "camera/image_raw",
    Image,
    CAMERA_QOS,
    "colour, rgb8, in camera_optical; stamp = sim time of the state it shows",
    CAMERA_PUBLISHED,
)
CAMERA_DEPTH_IMAGE = Topic(
    "camera/depth/image_raw",
    Image,
    CAMERA_QOS,
    "depth, 32FC1, m along the optical axis (REP-118), +inf: nothing within far; same stamp as the colour",
    CAMERA_PUBLISHED,
)
CAMERA_INFO = Topic(
    "camera/camera_info",
    CameraInfo,
    CAMERA_QOS,
    "pinhole intrinsics of both images, plumb_bob, zero distortion",
    CAMERA_PUBLISHED,
)

# An estimator's answer to a frame, and the fused state the position loop can close on
# (fly --position-source). An estimate with pose.covariance[0] < 0 says "no fix for this frame".
ESTIMATE_ODOM = Topic(
    "estimate/odom",
    Odometry,
    RELIABLE,
    "fusion_node: IMU-predicted position and velocity corrected by a vision estimate; every step",
)

# The kinds of event the simulator publishes on EVENTS (DiagnosticStatus.name).
EVENT_CRASH = "crash"
EVENT_FLIP = "flip"
EVENT_COLLISION = "collision"  # two vehicles touched (several vehicles in one world)
EVENT_CONTROLLER_TIMEOUT = "controller_timeout"

ALL_TOPICS = (
    CLOCK,
    IMU_RAW,
    IMU,
    ODOM,
    MOTOR_SPEEDS,
    MOTOR_COMMAND,
    SETPOINT,
    TRAJECTORY,
    EVENTS,
    TF,
    TF_STATIC,
    ROBOT_DESCRIPTION,
    GPS_FIX,
    GPS_VELOCITY,
    AIR_PRESSURE,
    CAMERA_IMAGE,
    CAMERA_DEPTH_IMAGE,
    CAMERA_INFO,
    ESTIMATE_ODOM,
)
