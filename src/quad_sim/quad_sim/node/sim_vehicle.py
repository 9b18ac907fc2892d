"""One vehicle's side of sim_node: its topics under its namespace, its command rules, its events.

A world of one vehicle has no namespace (the topics of the contract as they are); in a
world of several, vehicle i's topics are quad<i>/imu/data_raw, quad<i>/odom and so on,
and its commands come on quad<i>/command/motor_speed. /clock and sim/events stay global.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from rclpy.node import Node
from rclpy.publisher import Publisher
from sensor_msgs.msg import JointState

from quad_msgs_bridge import contract, conversions
from quad_msgs_bridge.errors import MessageError
from quad_msgs_bridge.runtime import RateLimitedLog
from quad_msgs_bridge.vehicle import VehicleParams
from quad_sim.sensors.barometer import Barometer
from quad_sim.sensors.camera_sensor import CameraFrame, CameraSensor
from quad_sim.sensors.gps import Gps
from quad_sim.state import RigidBodyState, SensorFrame
from quad_sim.world.frames import frame_prefix
from quad_sim.world.vehicle_events import EventDetector, VehicleEvent

NAMESPACE_PREFIX = "quad"


def vehicle_namespaces(n: int) -> list[str]:
    """ "" for a lone vehicle (the contract's own names), quad0 ... quad<n-1> otherwise."""
    return [""] if n == 1 else [f"{NAMESPACE_PREFIX}{i}" for i in range(n)]


def qualified(namespace: str, name: str) -> str:
    """A topic name under a vehicle namespace (still relative, as the contract's names are)."""
    return f"{namespace}/{name}" if namespace else name


class Channel:
    """A publisher that counts what it sent into the node's ledger (what a recorder should hold)."""

    __slots__ = ("_ledger", "_pub", "name")

    def __init__(self, node: Node, topic: contract.Topic, ledger: dict[str, int], namespace: str = "") -> None:
        self.name = qualified(namespace, topic.name)
        self._ledger = ledger
        self._pub: Publisher = node.create_publisher(topic.msg_type, self.name, topic.publisher_qos)
        ledger[self.name] = 0

    @property
    def publisher(self) -> Publisher:
        return self._pub

    def send(self, msg: Any) -> None:
        self._pub.publish(msg)
        self._ledger[self.name] += 1  # per message: an interrupt between two still counts right


class VehicleLink:
    """The topics, the held command and the events of one vehicle of the world.

    now_ns reads the world's sim time; lockstep selects the command rules of docs/design.md sec. 5.
    """

    def __init__(
        self,
        node: Node,
        *,
        index: int,
        namespace: str,
        vehicle: VehicleParams,
        initial_command: np.ndarray,
        lockstep: bool,
        now_ns: Callable[[], int],
        log: RateLimitedLog,
        ledger: dict[str, int],
        detector: EventDetector,
    ) -> None:
        self.index = index
        self.namespace = namespace
        self.vehicle = vehicle
        self.names = vehicle.rotor_names
        # Held until told otherwise; rad/s, one per rotor (what Simulator.step takes).
        self.command: Sequence[float] | np.ndarray = initial_command
        self.answered_ns = -1
        self.newest_command_ns = -1  # free-running: the newest stamp applied, to refuse older ones
        self.controller_lost = False  # latched once on_timeout is hold or motors_off
        self.detector = detector
        self._lockstep = lockstep
        self._now_ns = now_ns
        self._log = log
        self._node = node
        self._ledger = ledger
        # Frame ids of this vehicle's messages: the contract's, prefixed in a swarm (quad_sim.world.frames).
        self.prefix = frame_prefix(namespace)
        self.body_frame = self.prefix + contract.BODY_FRAME
        self._imu_frame = self.prefix + contract.IMU_FRAME
        self._camera_frame = self.prefix + contract.CAMERA_FRAME
        self.imu = Channel(node, contract.IMU_RAW, ledger, namespace)
        self.odom = Channel(node, contract.ODOM, ledger, namespace)
        self.speeds = Channel(node, contract.MOTOR_SPEEDS, ledger, namespace)
        self.command_topic = qualified(namespace, contract.MOTOR_COMMAND.name)
        node.create_subscription(
            contract.MOTOR_COMMAND.msg_type, self.command_topic, self.on_command, contract.MOTOR_COMMAND.qos
        )
        # The optional sensors, bound once: the loop calls each without asking what it is.
        self._optional: list[Callable[[int, RigidBodyState], None]] = []
        self._send_camera: Callable[[CameraFrame], None] | None = None

    @property
    def label(self) -> str:
        """How messages name this vehicle: its namespace, or "the vehicle" when alone."""
        return self.namespace or "the vehicle"

    def _warn(self, kind: str, message: str) -> None:
        if self.namespace:
            self._log.warn(f"{self.namespace}:{kind}", f"{self.namespace}: {message}")
        else:
            self._log.warn(kind, message)

    # -- commands -----------------------------------------------------------------

    def on_command(self, msg: JointState) -> None:
        stamp_ns = conversions.stamp_to_ns(msg.header.stamp)
        now_ns = self._now_ns()
        if self.controller_lost:
            self._warn("lost", f"command stamped {stamp_ns} ns ignored: the controller timed out earlier")
            return
        try:
            _, speeds = conversions.speeds_values(msg, self.names)
        except MessageError as exc:
            # Rejected, last valid command held. In lockstep the answer still
            # counts, so a controller that misbehaves does not also stall the run.
            self._warn(str(exc).split(",")[0], f"command rejected, holding the last: {exc}")
            if stamp_ns == now_ns:
                self.answered_ns = stamp_ns
            return
        if stamp_ns > now_ns:
            self._warn("future", f"command stamped {stamp_ns} ns is from the future (sim time {now_ns} ns): ignored")
            return
        if self._lockstep and stamp_ns < now_ns:
            # An answer to a re-sent or earlier step: the step it answers is gone.
            self._warn("stale", f"command stamped {stamp_ns} ns ignored at sim time {now_ns} ns")
            return
        if not self._lockstep and stamp_ns < self.newest_command_ns:
            self._warn("order", f"command stamped {stamp_ns} ns is older than one applied already: ignored")
            return
        if max(speeds) > self.vehicle.max_speed:
            self._warn("clamped", f"command above max_speed {self.vehicle.max_speed:.1f} rad/s: clamped")
        self.command = speeds  # the motor model clamps into [min_speed, max_speed]
        self.newest_command_ns = stamp_ns
        self.answered_ns = stamp_ns

    def lose_controller(self, *, motors_off: bool) -> None:
        """The controller is declared lost for the rest of the run; its commands are ignored."""
        self.controller_lost = True
        if motors_off:
            self.command = np.full(len(self.names), self.vehicle.min_speed)

    # -- publishing ---------------------------------------------------------------

    # The frame's arrays go in as lists: one tolist() is cheaper than indexing numpy per element.

    def send_imu(self, frame: SensorFrame) -> None:
        imu = frame.imu
        self.imu.send(
            conversions.imu_msg(
                stamp_ns=frame.stamp_ns,
                angular_velocity=imu.angular_velocity.tolist(),
                linear_acceleration=imu.linear_acceleration.tolist(),
                frame_id=self._imu_frame,
            )
        )

    def send_odometry(self, frame: SensorFrame) -> None:
        odom = frame.odometry
        self.odom.send(
            conversions.odometry_msg(
                stamp_ns=frame.stamp_ns,
                position=odom.position.tolist(),
                orientation=odom.orientation.tolist(),
                linear_velocity=odom.linear_velocity.tolist(),
                angular_velocity=odom.angular_velocity.tolist(),
                child_frame_id=self.body_frame,
            )
        )
        self.speeds.send(
            conversions.speeds_msg(stamp_ns=frame.stamp_ns, names=self.names, speeds=frame.motor_speeds.tolist())
        )

    def body_pose(self, frame: SensorFrame) -> conversions.FramePose:
        """base_link in odom at this frame's step: what /tf carries for this vehicle."""
        odom = frame.odometry
        p, q = odom.position.tolist(), odom.orientation.tolist()
        return conversions.FramePose(self.body_frame, (p[0], p[1], p[2]), (q[0], q[1], q[2], q[3]))

    def add_gps(self, gps: Gps) -> None:
        fix_ch = Channel(self._node, contract.GPS_FIX, self._ledger, self.namespace)
        vel_ch = Channel(self._node, contract.GPS_VELOCITY, self._ledger, self.namespace)
        gps_frame = self.prefix + contract.GPS_FRAME

        def sample(stamp_ns: int, state: RigidBodyState) -> None:
            if gps.due(stamp_ns):
                fix = gps.sample(stamp_ns, state.position, state.linear_velocity)
                fix_ch.send(
                    conversions.navsatfix_msg(
                        stamp_ns=stamp_ns,
                        latitude=fix.latitude,
                        longitude=fix.longitude,
                        altitude=fix.altitude,
                        covariance_diagonal=fix.position_covariance,
                        frame_id=gps_frame,
                    )
                )
                vel_ch.send(conversions.gps_velocity_msg(stamp_ns=stamp_ns, velocity_enu=fix.velocity_enu))

        self._optional.append(sample)

    def add_barometer(self, baro: Barometer) -> None:
        channel = Channel(self._node, contract.AIR_PRESSURE, self._ledger, self.namespace)

        def sample(stamp_ns: int, state: RigidBodyState) -> None:
            if baro.due(stamp_ns):
                reading = baro.sample(stamp_ns, float(state.position[2]))
                channel.send(
                    conversions.air_pressure_msg(
                        stamp_ns=stamp_ns,
                        pressure=reading.pressure,
                        variance=reading.variance,
                        frame_id=self.body_frame,
                    )
                )

        self._optional.append(sample)

    def add_camera(self, camera: CameraSensor) -> None:
        """Colour, depth and their CameraInfo; the frames come from the node's camera pipeline
        (world/cameras.py), which says at which step each goes out (send_camera)."""
        colour = Channel(self._node, contract.CAMERA_IMAGE, self._ledger, self.namespace)
        depth = Channel(self._node, contract.CAMERA_DEPTH_IMAGE, self._ledger, self.namespace)
        info_ch = Channel(self._node, contract.CAMERA_INFO, self._ledger, self.namespace)
        info = camera.info
        optical = self._camera_frame

        def send(frame: CameraFrame) -> None:
            # Stamped with the step the frame shows, whichever step publishes it. publish()
            # returns once the middleware holds the message.
            stamp_ns = frame.stamp_ns
            colour.send(conversions.image_msg(stamp_ns=stamp_ns, pixels=frame.rgb, encoding="rgb8", frame_id=optical))
            depth.send(conversions.image_msg(stamp_ns=stamp_ns, pixels=frame.depth, encoding="32FC1", frame_id=optical))
            info_ch.send(
                conversions.camera_info_msg(
                    stamp_ns=stamp_ns,
                    width=info.width,
                    height=info.height,
                    k=info.k,
                    p=info.p,
                    d=info.d,
                    r=info.r,
                    frame_id=optical,
                )
            )

        self._send_camera = send

    def send_camera(self, frame: CameraFrame) -> None:
        if self._send_camera is None:
            raise RuntimeError(f"{self.label} has no camera")  # the pipeline only has frames of cameras
        self._send_camera(frame)

    def sample_optional(self, stamp_ns: int, state: RigidBodyState) -> None:
        for sample in self._optional:
            sample(stamp_ns, state)

    def events(self, stamp_ns: int, state: RigidBodyState) -> list[VehicleEvent]:
        return self.detector.update(stamp_ns, state)
