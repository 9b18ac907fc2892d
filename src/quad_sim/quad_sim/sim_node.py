"""sim_node: the PyBullet world on ROS 2 topics, in lockstep on /clock or free-running.

Thin by design: the physics, motors and sensors are quad_sim.simulator; this node
declares parameters, publishes each SensorFrame, takes commands and owns the
lockstep protocol of DESIGN.md sec. 5.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.executors import Executor
from rclpy.node import Node
from sensor_msgs.msg import JointState

from quad_msgs_bridge import contract, conversions
from quad_msgs_bridge.errors import ConfigError, MessageError
from quad_msgs_bridge.paths import default_vehicle
from quad_msgs_bridge.runtime import EXIT_LOCKSTEP_TIMEOUT, RateLimitedLog, RunFailed, run_node
from quad_msgs_bridge.vehicle import load_vehicle

from .backend import BackendKind, make_backend
from .errors import SimError
from .sensors import IdealNoise, NoiseModel, WhiteNoise
from .simulator import Simulator
from .state import SensorFrame

PARAMETERS: dict[str, tuple[object, str]] = {
    "params_file": ("", "vehicle parameter file; empty = the bundled Hummingbird"),
    "backend": ("pybullet", "physics backend: pybullet or reference"),
    "lockstep": (True, "advance only when the command stamped with the current time has arrived"),
    "lockstep_timeout": (10.0, "wall seconds to wait for a command before giving up (lockstep)"),
    "resend_period": (0.1, "wall seconds between re-sends of the current step while waiting (lockstep)"),
    "physics_rate": (1000.0, "physics steps per sim second, Hz"),
    "sensor_rate": (500.0, "sensor messages (and control steps) per sim second, Hz"),
    "real_time_factor": (1.0, "sim seconds per wall second when lockstep is off"),
    "initial_position": ([0.0, 0.0, 0.0], "[x, y, z] m of the body origin in odom; z = 0 rests on the ground"),
    "initial_rotor_speed": (0.0, "rad/s of every rotor at t = 0; below the idle speed means idle"),
    "wait_for_subscribers": (0, "before the first step, wait until odom has this many subscribers (observers)"),
    "duration": (0.0, "sim seconds to run, then exit 0; 0 runs until stopped"),
    "gui": (False, "open the PyBullet GUI (needs a display)"),
    "seed": (0, "seed of the sensor noise generator"),
    "gyro_noise_std": (0.0, "white gyro noise, rad/s per sample (0 = ideal)"),
    "accel_noise_std": (0.0, "white accelerometer noise, m/s^2 per sample (0 = ideal)"),
}


class SimNode(Node):
    def __init__(self, *, context: Context | None = None) -> None:
        super().__init__("sim_node", context=context)
        for name, (default, text) in PARAMETERS.items():
            self.declare_parameter(name, default, ParameterDescriptor(description=text))
        p = self.get_parameter
        params_file = str(p("params_file").value) or str(default_vehicle())
        self.vehicle = load_vehicle(params_file)
        self.lockstep = bool(p("lockstep").value)
        self.timeout = self._positive("lockstep_timeout")
        self.resend_period = self._positive("resend_period")
        self.real_time_factor = self._positive("real_time_factor")
        physics_rate = self._positive("physics_rate")
        sensor_rate = self._positive("sensor_rate")
        self.wait_for_subscribers = int(p("wait_for_subscribers").value)
        self.duration_ns = round(float(p("duration").value) * 1e9)
        position = [float(v) for v in p("initial_position").value]
        if len(position) != 3:
            raise ConfigError(f"initial_position: expected [x, y, z] in m, got {position}")
        try:
            kind = BackendKind(str(p("backend").value))
        except ValueError:
            allowed = ", ".join(k.value for k in BackendKind)
            raise ConfigError(f"backend: unknown {p('backend').value!r} (allowed: {allowed})") from None
        try:
            self.sim = Simulator(
                self.vehicle,
                backend=make_backend(kind, self.vehicle, dt=1.0 / physics_rate, gui=bool(p("gui").value)),
                physics_rate=physics_rate,
                sensor_rate=sensor_rate,
                initial_position=tuple(position),
                initial_rotor_speed=self._initial_speed(),
                noise=self._noise(),
            )
        except SimError as exc:
            raise ConfigError(str(exc)) from None
        self.sensor_period = 1.0 / sensor_rate
        self.names = self.vehicle.rotor_names
        self.command = self.sim.frame.motor_speeds.copy()  # hold the initial speeds until told otherwise
        self.answered_ns = -1
        self._deadline: float | None = None  # wall time of the next free-running step
        self.log = RateLimitedLog(self)
        self.cost = {"wait": 0.0, "physics": 0.0, "publish": 0.0, "steps": 0.0}
        self.published = {t.name: 0 for t in (contract.CLOCK, contract.IMU_RAW, contract.ODOM, contract.MOTOR_SPEEDS)}

        self.clock_pub = self.create_publisher(
            contract.CLOCK.msg_type, contract.CLOCK.name, contract.CLOCK.publisher_qos
        )
        self.imu_pub = self.create_publisher(
            contract.IMU_RAW.msg_type, contract.IMU_RAW.name, contract.IMU_RAW.publisher_qos
        )
        self.odom_pub = self.create_publisher(contract.ODOM.msg_type, contract.ODOM.name, contract.ODOM.publisher_qos)
        self.speeds_pub = self.create_publisher(
            contract.MOTOR_SPEEDS.msg_type, contract.MOTOR_SPEEDS.name, contract.MOTOR_SPEEDS.publisher_qos
        )
        self.create_subscription(
            contract.MOTOR_COMMAND.msg_type, contract.MOTOR_COMMAND.name, self._on_command, contract.MOTOR_COMMAND.qos
        )
        mode = "lockstep" if self.lockstep else f"free-running at {self.real_time_factor}x"
        self.get_logger().info(
            f"{self.vehicle.name} at {position} m, physics {physics_rate:g} Hz, sensors {sensor_rate:g} Hz, {mode}"
        )

    def _positive(self, name: str) -> float:
        value = float(self.get_parameter(name).value)
        if not value > 0.0:
            raise ConfigError(f"{name} must be > 0, got {value}")
        return value

    def _initial_speed(self) -> float | None:
        speed = float(self.get_parameter("initial_rotor_speed").value)
        return None if speed < self.vehicle.min_speed else speed  # None: the motors idle

    def _noise(self) -> NoiseModel:
        gyro = float(self.get_parameter("gyro_noise_std").value)
        accel = float(self.get_parameter("accel_noise_std").value)
        if gyro < 0.0 or accel < 0.0:
            raise ConfigError(f"gyro_noise_std and accel_noise_std must be >= 0, got {gyro}, {accel}")
        if gyro == 0.0 and accel == 0.0:
            return IdealNoise()
        rng = np.random.default_rng(int(self.get_parameter("seed").value))
        return WhiteNoise(gyro_std=gyro, accel_std=accel, rng=rng)

    # -- commands -----------------------------------------------------------------

    def _on_command(self, msg: JointState) -> None:
        stamp_ns = conversions.stamp_to_ns(msg.header.stamp)
        try:
            _, speeds = conversions.read_speeds(msg, self.names)
        except MessageError as exc:
            # Rejected, last valid command held. In lockstep the answer still
            # counts, so a controller that misbehaves does not also stall the run.
            self.log.warn(type(exc).__name__ + str(exc).split(",")[0], f"command rejected, holding the last: {exc}")
            if stamp_ns == self.sim.time_ns:
                self.answered_ns = stamp_ns
            return
        if self.lockstep and stamp_ns != self.sim.time_ns:
            # An answer to a re-sent or earlier step: the step it answers is gone.
            self.log.warn("stale", f"command stamped {stamp_ns} ns ignored at sim time {self.sim.time_ns} ns")
            return
        self.command = speeds
        self.answered_ns = stamp_ns

    # -- publishing ---------------------------------------------------------------

    def publish(self, frame: SensorFrame) -> None:
        # Order matters for the step's latency: imu/data_raw feeds the longest
        # path (filter, then PID), /clock feeds the setpoint source, odom goes
        # straight to the PID; motor_speeds is read only by observers.
        t = frame.stamp_ns
        imu = frame.imu
        self.imu_pub.publish(
            conversions.imu_msg(
                stamp_ns=t, angular_velocity=imu.angular_velocity, linear_acceleration=imu.linear_acceleration
            )
        )
        self.clock_pub.publish(conversions.clock_msg(t))
        odom = frame.odometry
        self.odom_pub.publish(
            conversions.odometry_msg(
                stamp_ns=t,
                position=odom.position,
                orientation=odom.orientation,
                linear_velocity=odom.linear_velocity,
                angular_velocity=odom.angular_velocity,
            )
        )
        self.speeds_pub.publish(conversions.speeds_msg(stamp_ns=t, names=self.names, speeds=frame.motor_speeds))
        for name in self.published:
            self.published[name] += 1

    # -- the loop -----------------------------------------------------------------

    def run(self, executor: Executor) -> None:
        frame = self.sim.frame
        self.publish(frame)
        self._wait_for_subscribers(executor, frame)
        wait = self._wait_for_answer if self.lockstep else self._wait_paced
        clock = time.perf_counter
        cost = self.cost
        while rclpy.ok():
            if self.duration_ns and frame.stamp_ns >= self.duration_ns:
                self.get_logger().info(f"reached {frame.stamp_ns / 1e9:.3f} s of sim time, published {self.published}")
                self._flush()
                self._report_cost()
                return
            t0 = clock()
            wait(executor, frame)
            t1 = clock()
            frame = self.sim.step(self.command)
            t2 = clock()
            self.publish(frame)
            t3 = clock()
            cost["wait"] += t1 - t0
            cost["physics"] += t2 - t1
            cost["publish"] += t3 - t2
            cost["steps"] += 1

    def _flush(self, timeout: float = 10.0) -> None:
        """Stay until every reader acknowledged the last step: a writer that goes away
        takes its unacknowledged messages with it (measured: under load a recorder lost
        the final step of a run)."""
        for pub in (self.imu_pub, self.clock_pub, self.odom_pub, self.speeds_pub):
            if not pub.wait_for_all_acked(Duration(seconds=timeout)):
                self.get_logger().warning(f"{pub.topic_name}: not every reader acknowledged within {timeout:g} s")

    def _report_cost(self) -> None:
        """Where a step's wall time went: the next optimisation should be obvious from this line."""
        n = max(self.cost["steps"], 1)
        parts = ", ".join(f"{k} {self.cost[k] / n * 1e6:.0f} us" for k in ("physics", "publish", "wait"))
        self.get_logger().info(f"per step: {parts} ({n:.0f} steps)")

    def _wait_for_subscribers(self, executor: Executor, frame: SensorFrame) -> None:
        """Hold t = 0 until the observers (a recorder, a monitor) are matched, so they miss nothing."""
        self._hold(
            executor,
            frame,
            done=lambda: self.odom_pub.get_subscription_count() >= self.wait_for_subscribers,
            timeout_message=lambda: (
                f"only {self.odom_pub.get_subscription_count()} of {self.wait_for_subscribers} subscribers "
                f"of {contract.ODOM.name} appeared within {self.timeout:g} s"
            ),
            poll=0.02,
        )

    def _wait_for_answer(self, executor: Executor, frame: SensorFrame) -> None:
        self._hold(
            executor,
            frame,
            done=lambda: self.answered_ns == frame.stamp_ns,
            timeout_message=lambda: (
                f"lockstep: no {contract.MOTOR_COMMAND.name} stamped {frame.stamp_ns / 1e9:.3f} s "
                f"within {self.timeout:g} s wall time; is a controller running on this ROS_DOMAIN_ID?"
            ),
            poll=self.resend_period,
        )

    def _hold(
        self,
        executor: Executor,
        frame: SensorFrame,
        *,
        done: Callable[[], bool],
        timeout_message: Callable[[], str],
        poll: float,
    ) -> None:
        """Spin until ``done()``, re-sending ``frame`` every resend_period; give up after lockstep_timeout."""
        start = last_sent = time.monotonic()
        while not done():
            executor.spin_once(timeout_sec=poll)
            if not rclpy.ok():
                return
            now = time.monotonic()
            if now - start > self.timeout:
                raise RunFailed(timeout_message(), EXIT_LOCKSTEP_TIMEOUT)
            if now - last_sent >= self.resend_period:
                # Whoever joined late (or whose discovery was not done) missed
                # this step: send it again with the same stamp.
                self.publish(frame)
                last_sent = now

    def _wait_paced(self, executor: Executor, frame: SensorFrame) -> None:
        """Free-running: hold each step until its wall deadline, taking commands as they come."""
        if self._deadline is None:
            self._deadline = time.monotonic()
        self._deadline += self.sensor_period / self.real_time_factor
        while rclpy.ok():
            remaining = self._deadline - time.monotonic()
            if remaining <= 0.0:
                break
            executor.spin_once(timeout_sec=remaining)
        # Drain whatever arrived meanwhile, so the newest command is applied.
        executor.spin_once(timeout_sec=0.0)


def main(args: list[str] | None = None) -> int:
    return run_node(SimNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
