"""sim_node: the PyBullet world on ROS 2 topics, in lockstep on /clock or free-running.

Thin by design: the physics, motors and sensors are quad_sim.simulator, the
parameters and their checks quad_sim.sim_settings, crash and flip detection
quad_sim.vehicle_events; this node publishes each SensorFrame, takes commands,
owns the lockstep protocol of DESIGN.md sec. 5 and applies the timeout policy.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import rclpy
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from sensor_msgs.msg import JointState

from quad_msgs_bridge import contract, conversions
from quad_msgs_bridge.errors import ConfigError, MessageError
from quad_msgs_bridge.events import EventLevel, event_msg
from quad_msgs_bridge.paths import default_vehicle, resolve
from quad_msgs_bridge.runtime import (
    EXIT_LOCKSTEP_TIMEOUT,
    EXIT_VEHICLE_EVENT,
    RateLimitedLog,
    RunFailed,
    run_node,
)
from quad_msgs_bridge.vehicle import load_vehicle

from .aero_config import load_effects
from .backend import BackendKind, make_backend
from .barometer import Barometer
from .errors import SimError
from .gps import Gps
from .imu_noise import ImuNoise
from .sensor_config import ImuNoiseParams, load_sensors
from .sensors import IdealNoise, NoiseModel, WhiteNoise
from .sim_settings import PARAMETERS, LiveSettings, TimeoutPolicy, non_negative, positive
from .simulator import Simulator
from .state import SensorFrame
from .vehicle_events import EventDetector, VehicleEvent


class SimNode(Node):
    def __init__(self, *, context: Context | None = None) -> None:
        super().__init__("sim_node", context=context)
        for name, param in PARAMETERS.items():
            self.declare_parameter(
                name, param.default, ParameterDescriptor(description=param.description, read_only=not param.live)
            )
        p = self.get_parameter
        self.vehicle = load_vehicle(str(p("params_file").value) or str(default_vehicle()))
        self.lockstep = bool(p("lockstep").value)
        try:
            self.settings = LiveSettings.from_values({n: p(n).value for n, q in PARAMETERS.items() if q.live})
            physics_rate = positive("physics_rate", p("physics_rate").value)
            sensor_rate = positive("sensor_rate", p("sensor_rate").value)
            duration = non_negative("duration", p("duration").value)
            kind = _backend_kind(p("backend").value)
            position = [float(v) for v in p("initial_position").value]
            if len(position) != 3:
                raise SimError(f"initial_position: expected [x, y, z] in m, got {position}")
            sensors = load_sensors(resolve("sensors", str(p("sensors").value)))
            # One stream per sensor: switching the GPS on must not change the IMU noise.
            imu_seed, gps_seed, baro_seed, aero_seed = np.random.SeedSequence(int(p("seed").value)).spawn(4)
            effects = load_effects(
                resolve("aero", str(p("aero").value)), self.vehicle, np.random.default_rng(aero_seed)
            )
            self.sim = Simulator(
                self.vehicle,
                backend=make_backend(kind, self.vehicle, dt=1.0 / physics_rate, gui=bool(p("gui").value)),
                physics_rate=physics_rate,
                sensor_rate=sensor_rate,
                initial_position=tuple(position),
                initial_rotor_speed=self._initial_speed(),
                noise=self._noise(sensors.imu, np.random.default_rng(imu_seed)),
                effects=effects,
            )
            self.detector = EventDetector(self.vehicle, limits=self.settings.limits)
        except SimError as exc:
            raise ConfigError(str(exc)) from None
        self.wait_for_subscribers = int(p("wait_for_subscribers").value)
        # Its own bound: discovery on a loaded machine may take longer than a step may.
        self.startup_timeout = positive("startup_timeout", p("startup_timeout").value)
        self.duration_ns = round(duration * 1e9)
        self.sensor_period = 1.0 / sensor_rate
        self.names = self.vehicle.rotor_names
        self.command = self.sim.frame.motor_speeds.copy()  # hold the initial speeds until told otherwise
        self.answered_ns = -1
        self.newest_command_ns = -1  # free-running: the newest stamp applied, to refuse older ones
        self.controller_lost = False  # latched once on_timeout is hold or motors_off
        self._deadline: float | None = None  # wall time of the next free-running step
        self._stop = threading.Event()  # set by run_node on Ctrl-C
        self._wait: Callable[[Executor, SensorFrame], None] = (
            self._wait_for_answer if self.lockstep else self._wait_paced
        )
        self.log = RateLimitedLog(self)
        self.cost = {"wait": 0.0, "physics": 0.0, "publish": 0.0, "steps": 0.0}
        self.published: dict[str, int] = {}

        self.imu_pub = self._publisher(contract.IMU_RAW)
        self.clock_pub = self._publisher(contract.CLOCK)
        self.odom_pub = self._publisher(contract.ODOM)
        self.speeds_pub = self._publisher(contract.MOTOR_SPEEDS)
        self.events_pub = self._publisher(contract.EVENTS)
        self.create_subscription(
            contract.MOTOR_COMMAND.msg_type, contract.MOTOR_COMMAND.name, self._on_command, contract.MOTOR_COMMAND.qos
        )
        # The optional sensors, bound once: the loop calls each without asking what it is.
        period_ns = round(1e9 / sensor_rate)
        self._optional: list[Callable[[int], None]] = []
        try:
            if sensors.gps.enabled:
                self._optional.append(self._gps_sampler(Gps(sensors.gps, period_ns, np.random.default_rng(gps_seed))))
            if sensors.baro.enabled:
                baro = Barometer(sensors.baro, period_ns, np.random.default_rng(baro_seed))
                self._optional.append(self._baro_sampler(baro))
        except SimError as exc:
            raise ConfigError(f"{sensors.source}: {exc}") from None
        self.add_on_set_parameters_callback(self._on_set_parameters)
        mode = "lockstep" if self.lockstep else f"free-running at {self.settings.real_time_factor}x"
        self.get_logger().info(
            f"{self.vehicle.name} at {position} m, physics {physics_rate:g} Hz, sensors {sensor_rate:g} Hz, {mode}, "
            f"on_timeout={self.settings.on_timeout.value}"
        )

    def _gps_sampler(self, gps: Gps) -> Callable[[int], None]:
        fix_pub, vel_pub = self._publisher(contract.GPS_FIX), self._publisher(contract.GPS_VELOCITY)

        def sample(stamp_ns: int) -> None:
            if gps.due(stamp_ns):
                state = self.sim.state
                fix = gps.sample(stamp_ns, state.position, state.linear_velocity)
                msg = conversions.navsatfix_msg(
                    stamp_ns=stamp_ns,
                    latitude=fix.latitude,
                    longitude=fix.longitude,
                    altitude=fix.altitude,
                    covariance_diagonal=fix.position_covariance,
                )
                self._send(fix_pub, contract.GPS_FIX.name, msg)
                vel = conversions.gps_velocity_msg(stamp_ns=stamp_ns, velocity_enu=fix.velocity_enu)
                self._send(vel_pub, contract.GPS_VELOCITY.name, vel)

        return sample

    def _baro_sampler(self, baro: Barometer) -> Callable[[int], None]:
        pub = self._publisher(contract.AIR_PRESSURE)

        def sample(stamp_ns: int) -> None:
            if baro.due(stamp_ns):
                reading = baro.sample(stamp_ns, float(self.sim.state.position[2]))
                msg = conversions.air_pressure_msg(
                    stamp_ns=stamp_ns, pressure=reading.pressure, variance=reading.variance
                )
                self._send(pub, contract.AIR_PRESSURE.name, msg)

        return sample

    def _publisher(self, topic: contract.Topic) -> Publisher:
        self.published[topic.name] = 0
        return self.create_publisher(topic.msg_type, topic.name, topic.publisher_qos)

    def _initial_speed(self) -> float | None:
        speed = float(self.get_parameter("initial_rotor_speed").value)
        return None if speed < self.vehicle.min_speed else speed  # None: the motors idle

    def _noise(self, imu: ImuNoiseParams, rng: np.random.Generator) -> NoiseModel:
        gyro = non_negative("gyro_noise_std", self.get_parameter("gyro_noise_std").value)
        accel = non_negative("accel_noise_std", self.get_parameter("accel_noise_std").value)
        white = gyro > 0.0 or accel > 0.0
        if imu.enabled and white:
            raise SimError("gyro_noise_std/accel_noise_std and a sensors file with imu noise: choose one")
        if imu.enabled:
            return ImuNoise(imu, rng)
        if not white:
            return IdealNoise()
        rng = np.random.default_rng(int(self.get_parameter("seed").value))
        return WhiteNoise(gyro_std=gyro, accel_std=accel, rng=rng)

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        """Live changes take effect at the next step; a refused one changes nothing."""
        try:
            settings = self.settings.with_changes({param.name: param.value for param in params})
        except SimError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        if settings != self.settings:
            self.settings = settings
            self.detector.limits = settings.limits
            self.get_logger().info(f"settings now {settings.values()}")
        return SetParametersResult(successful=True)

    # -- commands -----------------------------------------------------------------

    def _on_command(self, msg: JointState) -> None:
        stamp_ns = conversions.stamp_to_ns(msg.header.stamp)
        now_ns = self.sim.time_ns
        if self.controller_lost:
            self.log.warn("lost", f"command stamped {stamp_ns} ns ignored: the controller timed out earlier")
            return
        try:
            _, speeds = conversions.read_speeds(msg, self.names)
        except MessageError as exc:
            # Rejected, last valid command held. In lockstep the answer still
            # counts, so a controller that misbehaves does not also stall the run.
            self.log.warn(str(exc).split(",")[0], f"command rejected, holding the last: {exc}")
            if stamp_ns == now_ns:
                self.answered_ns = stamp_ns
            return
        if stamp_ns > now_ns:
            self.log.warn("future", f"command stamped {stamp_ns} ns is from the future (sim time {now_ns} ns): ignored")
            return
        if self.lockstep and stamp_ns < now_ns:
            # An answer to a re-sent or earlier step: the step it answers is gone.
            self.log.warn("stale", f"command stamped {stamp_ns} ns ignored at sim time {now_ns} ns")
            return
        if not self.lockstep and stamp_ns < self.newest_command_ns:
            self.log.warn("order", f"command stamped {stamp_ns} ns is older than one applied already: ignored")
            return
        if (speeds > self.vehicle.max_speed).any():
            self.log.warn("clamped", f"command above max_speed {self.vehicle.max_speed:.1f} rad/s: clamped")
        self.command = speeds  # the motor model clamps into [min_speed, max_speed]
        self.newest_command_ns = stamp_ns
        self.answered_ns = stamp_ns

    # -- publishing ---------------------------------------------------------------

    def _send(self, pub: Publisher, name: str, msg: Any) -> None:
        pub.publish(msg)
        self.published[name] += 1  # per message: an interrupt between two still counts right

    def publish(self, frame: SensorFrame) -> None:
        # Order matters for the step's latency: imu/data_raw feeds the longest
        # path (filter, then PID), /clock feeds the setpoint source, odom goes
        # straight to the PID; motor_speeds is read only by observers.
        t = frame.stamp_ns
        imu, odom = frame.imu, frame.odometry
        imu_msg = conversions.imu_msg(
            stamp_ns=t, angular_velocity=imu.angular_velocity, linear_acceleration=imu.linear_acceleration
        )
        self._send(self.imu_pub, contract.IMU_RAW.name, imu_msg)
        self._send(self.clock_pub, contract.CLOCK.name, conversions.clock_msg(t))
        odom_msg = conversions.odometry_msg(
            stamp_ns=t,
            position=odom.position,
            orientation=odom.orientation,
            linear_velocity=odom.linear_velocity,
            angular_velocity=odom.angular_velocity,
        )
        self._send(self.odom_pub, contract.ODOM.name, odom_msg)
        speeds = conversions.speeds_msg(stamp_ns=t, names=self.names, speeds=frame.motor_speeds)
        self._send(self.speeds_pub, contract.MOTOR_SPEEDS.name, speeds)

    def publish_event(self, *, stamp_ns: int, name: str, message: str, values: Mapping[str, object]) -> None:
        self.get_logger().error(message)
        msg = event_msg(stamp_ns=stamp_ns, name=name, level=EventLevel.ERROR, message=message, values=values)
        self._send(self.events_pub, contract.EVENTS.name, msg)

    # -- the loop -----------------------------------------------------------------

    def run(self, executor: Executor, stop: threading.Event | None = None) -> None:
        self._stop = stop or threading.Event()
        try:
            self._run(executor)
        finally:
            # Also after a Ctrl-C or a failure: what a recorder should hold.
            self.get_logger().info(f"published {self.published}")
            self._report_cost()

    def _running(self) -> bool:
        return rclpy.ok() and not self._stop.is_set()

    def _run(self, executor: Executor) -> None:
        frame = self.sim.frame
        self.publish(frame)
        self._wait_for_subscribers(executor, frame)
        for sample in self._optional:
            sample(frame.stamp_ns)
        clock = time.perf_counter
        cost = self.cost
        while self._running():
            if self.duration_ns and frame.stamp_ns >= self.duration_ns:
                self.get_logger().info(f"reached {frame.stamp_ns / 1e9:.3f} s of sim time")
                self._flush()
                return
            t0 = clock()
            self._wait(executor, frame)
            t1 = clock()
            try:
                frame = self.sim.step(self.command)
            except SimError as exc:
                # A diverged state: end the run with the reason rather than publish NaN.
                raise RunFailed(f"simulation stopped at {frame.stamp_ns / 1e9:.3f} s: {exc}") from None
            t2 = clock()
            self.publish(frame)
            for sample in self._optional:
                sample(frame.stamp_ns)
            t3 = clock()
            cost["wait"] += t1 - t0
            cost["physics"] += t2 - t1
            cost["publish"] += t3 - t2
            cost["steps"] += 1
            for event in self.detector.update(frame.stamp_ns, self.sim.state):
                self._on_vehicle_event(event)

    def _on_vehicle_event(self, event: VehicleEvent) -> None:
        self.publish_event(stamp_ns=event.stamp_ns, name=event.kind.value, message=event.message, values=event.values)
        if event.kind in self.settings.end_on:
            self._flush()
            raise RunFailed(f"run ended by end_on: {event.message}", EXIT_VEHICLE_EVENT)

    def _flush(self, timeout: float = 10.0) -> None:
        """Stay until every reader acknowledged the last step: a writer that goes away
        takes its unacknowledged messages with it (measured: under load a recorder lost
        the final step of a run)."""
        for pub in self.publishers:
            if not pub.wait_for_all_acked(Duration(seconds=timeout)):
                self.get_logger().warning(f"{pub.topic_name}: not every reader acknowledged within {timeout:g} s")

    def _report_cost(self) -> None:
        """Where a step's wall time went: the next optimisation should be obvious from this line."""
        n = max(self.cost["steps"], 1)
        parts = ", ".join(f"{k} {self.cost[k] / n * 1e6:.0f} us" for k in ("physics", "publish", "wait"))
        self.get_logger().info(f"per step: {parts} ({n:.0f} steps)")

    def _wait_for_subscribers(self, executor: Executor, frame: SensorFrame) -> None:
        """Hold t = 0 until the observers (a recorder, a monitor) are matched, so they miss nothing."""
        done = self._hold(
            executor,
            frame,
            done=lambda: self.odom_pub.get_subscription_count() >= self.wait_for_subscribers,
            timeout=self.startup_timeout,
        )
        if not done:
            raise RunFailed(
                f"only {self.odom_pub.get_subscription_count()} of {self.wait_for_subscribers} subscribers "
                f"of {contract.ODOM.name} appeared within {self.startup_timeout:g} s",
                EXIT_LOCKSTEP_TIMEOUT,
            )

    def _wait_for_answer(self, executor: Executor, frame: SensorFrame) -> None:
        if self._hold(executor, frame, done=lambda: self.answered_ns == frame.stamp_ns):
            return
        policy = self.settings.on_timeout
        message = (
            f"lockstep: no {contract.MOTOR_COMMAND.name} stamped {frame.stamp_ns / 1e9:.3f} s within "
            f"{self.settings.lockstep_timeout:g} s wall time; is a controller running on this ROS_DOMAIN_ID? "
            f"on_timeout={policy.value}"
        )
        self.publish_event(
            stamp_ns=frame.stamp_ns,
            name=contract.EVENT_CONTROLLER_TIMEOUT,
            message=message,
            values={"timeout": self.settings.lockstep_timeout, "policy": policy.value},
        )
        if policy is TimeoutPolicy.STOP:
            self._flush()
            raise RunFailed(message, EXIT_LOCKSTEP_TIMEOUT)
        # The controller is declared lost for the rest of the run: the world goes
        # on at real_time_factor with the fallback command, so the user sees what
        # the vehicle does without it.
        self.controller_lost = True
        if policy is TimeoutPolicy.MOTORS_OFF:
            self.command = np.full(len(self.names), self.vehicle.min_speed)
        self._wait = self._wait_paced

    def _hold(
        self, executor: Executor, frame: SensorFrame, *, done: Callable[[], bool], timeout: float | None = None
    ) -> bool:
        """Spin until ``done()``, re-sending ``frame`` every resend_period; False after ``timeout``
        (default lockstep_timeout) wall seconds."""
        start = last_sent = time.monotonic()
        while not done():
            executor.spin_once(timeout_sec=min(0.02, self.settings.resend_period))
            if not self._running():
                return True
            now = time.monotonic()
            if now - start > (self.settings.lockstep_timeout if timeout is None else timeout):
                return False
            if now - last_sent >= self.settings.resend_period:
                # Whoever joined late (or whose discovery was not done) missed
                # this step: send it again with the same stamp.
                self.publish(frame)
                last_sent = now
        return True

    def _wait_paced(self, executor: Executor, frame: SensorFrame) -> None:
        """Free-running: hold each step until its wall deadline, taking commands as they come."""
        if self._deadline is None:
            self._deadline = time.monotonic()
        self._deadline += self.sensor_period / self.settings.real_time_factor
        while self._running():
            remaining = self._deadline - time.monotonic()
            if remaining <= 0.0:
                break
            executor.spin_once(timeout_sec=remaining)
        # Drain whatever arrived meanwhile, so the newest command is applied.
        executor.spin_once(timeout_sec=0.0)


def _backend_kind(value: object) -> BackendKind:
    try:
        return BackendKind(str(value))
    except ValueError:
        allowed = ", ".join(k.value for k in BackendKind)
        raise SimError(f"backend: unknown {value!r} (allowed: {allowed})") from None


def main(args: list[str] | None = None) -> int:
    return run_node(SimNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
