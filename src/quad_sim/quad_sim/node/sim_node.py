"""sim_node: the PyBullet world on ROS 2 topics, in lockstep on /clock or free-running.

Wiring over ROS-free pieces: the parameters and their checks are node/sim_settings.py, which
reads them into a WorldSpec that world/factory.py builds (one World for every vehicle); when a
step may advance is node/lockstep.py (the hold of docs/design.md sec. 5, the free-running pace);
crash, flip and collision detection is world/vehicle_events.py; each vehicle's topics and command
rules are node/sim_vehicle.py. This node owns the one /clock, spins the executor it is given,
and applies the timeout policy to each vehicle whose controller stopped answering.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Mapping, Sequence

from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.context import Context
from rclpy.executors import Executor
from rclpy.parameter import Parameter
from std_msgs.msg import String

from quad_msgs_bridge import contract, conversions
from quad_msgs_bridge.errors import ConfigError
from quad_msgs_bridge.events import EventLevel, event_msg
from quad_msgs_bridge.intra import ComposableNode
from quad_msgs_bridge.paths import default_vehicle, resolve
from quad_msgs_bridge.readers import born
from quad_msgs_bridge.runtime import (
    EXIT_LOCKSTEP_TIMEOUT,
    EXIT_STARTUP,
    EXIT_VEHICLE_EVENT,
    RateLimitedLog,
    RunFailed,
    flush_publishers,
    run_node,
)
from quad_msgs_bridge.vehicle import load_vehicle
from quad_sim.errors import SimError
from quad_sim.physics.scenery import LandingPad, object_name
from quad_sim.sensors.camera_config import CameraParams
from quad_sim.sensors.camera_sensor import CameraSensor
from quad_sim.sensors.render_backend import RenderError
from quad_sim.state import RigidBodyState, SensorFrame
from quad_sim.world.cameras import CameraPipeline, camera_pipeline
from quad_sim.world.description import description_urdf
from quad_sim.world.factory import build_world
from quad_sim.world.frames import vehicle_frames
from quad_sim.world.vehicle_events import CollisionDetector, EventDetector, SceneryCollisionDetector, VehicleEvent

from .lockstep import Hold, Pace, Verdict
from .outside import OutsideReaders
from .sim_settings import (
    PARAMETERS,
    LiveSettings,
    TimeoutPolicy,
    non_negative,
    positive,
    reader_window,
    window_for_camera,
    world_spec,
)
from .sim_vehicle import Channel, VehicleLink, vehicle_namespaces


class SimNode(ComposableNode):
    def __init__(self, *, context: Context | None = None, cli_args: list[str] | None = None) -> None:
        super().__init__("sim_node", context=context, cli_args=cli_args)
        # When this process's participant came up: what discovery has had by the first step.
        self._born = born(self.context, time.monotonic())
        for name, param in PARAMETERS.items():
            self.declare_parameter(
                name, param.default, ParameterDescriptor(description=param.description, read_only=not param.live)
            )
        values = {name: self.get_parameter(name).value for name in PARAMETERS}
        self.vehicle = load_vehicle(str(values["params_file"]) or str(default_vehicle()))
        self.lockstep = bool(values["lockstep"])
        self.log = RateLimitedLog(self)
        self.published: dict[str, int] = {}
        try:
            self.settings = LiveSettings.from_values({n: v for n, v in values.items() if PARAMETERS[n].live})
            duration = non_negative("duration", values["duration"])
            spec = world_spec(values, self.vehicle, resolve=resolve)
            built = build_world(spec)
            detectors = [EventDetector(self.vehicle, limits=self.settings.limits) for _ in spec.positions]
        except SimError as exc:
            raise ConfigError(str(exc)) from None
        self.fleet = built.world
        self._world_closed = False
        self.cameras: CameraPipeline | None = None  # set once the links exist
        positions, physics_rate, sensor_rate = spec.positions, spec.physics_rate, spec.sensor_rate
        self.wait_for_subscribers = int(values["wait_for_subscribers"])
        # Its own bound: discovery on a loaded machine may take longer than a step may.
        self.startup_timeout = positive("startup_timeout", values["startup_timeout"])
        self.duration_ns = round(duration * 1e9)
        try:
            window = reader_window(values["reader_window"])
            reader_timeout = positive("reader_timeout", values["reader_timeout"])
            settle = non_negative("discovery_settle", values["discovery_settle"])
        except SimError as exc:
            raise ConfigError(str(exc)) from None
        self._pace = Pace(1.0 / sensor_rate)  # free-running: each step's wall deadline
        self._stop = threading.Event()  # set by run_node on Ctrl-C
        self._context_checked, self._context_up = -1.0, True
        self._wait: Callable[[Executor, int, list[SensorFrame]], None] = (
            self._wait_for_answers if self.lockstep else self._wait_paced
        )
        self.cost = {"wait": 0.0, "physics": 0.0, "publish": 0.0, "steps": 0.0}

        frames = self.fleet.frames
        self.links = [
            VehicleLink(
                self,
                index=i,
                namespace=ns,
                vehicle=self.vehicle,
                initial_command=frame.motor_speeds.copy(),  # hold the initial speeds until told otherwise
                lockstep=self.lockstep,
                now_ns=lambda: self.fleet.time_ns,
                log=self.log,
                ledger=self.published,
                detector=detector,
            )
            for i, (ns, frame, detector) in enumerate(
                zip(vehicle_namespaces(len(frames)), frames, detectors, strict=True)
            )
        ]
        self._live = list(self.links)  # whose controller still answers: lockstep waits for these
        self.clock = Channel(self, contract.CLOCK, self.published)
        self.events = Channel(self, contract.EVENTS, self.published)
        self.tf = Channel(self, contract.TF, self.published)
        for link, gps, baro, camera in zip(self.links, built.gps, built.barometers, built.cameras, strict=True):
            if gps is not None:
                link.add_gps(gps)
            if baro is not None:
                link.add_barometer(baro)
            if camera is not None:
                link.add_camera(camera)
        try:
            # Last of what can fail here: its worker processes are stopped by destroy_node.
            self.cameras = camera_pipeline(spec, built, values["camera_workers"])
        except SimError as exc:
            self.fleet.close()
            self._world_closed = True
            raise ConfigError(str(exc)) from None
        self._publish_description([None if c is None else c.source.params for c in built.cameras])
        camera_rates = [c.source.params.rate for c in built.cameras if c is not None]
        window = window_for_camera(
            window,
            sensor_rate=sensor_rate,
            camera_rate=max(camera_rates) if camera_rates else None,
            camera_depth=contract.CAMERA_DEPTH,
        )
        # Lockstep promises readers outside the process every message (docs/topics-and-lockstep.md);
        # free-running promises nothing and never waits for them.
        self.outside = (
            OutsideReaders(self, lambda: self.publishers, window=window, timeout=reader_timeout, settle=settle)
            if self.lockstep
            else None
        )
        # Bound once: a lone vehicle has nothing to collide with.
        self._collisions: Callable[[int, list[RigidBodyState]], None] = (
            self._collisions_of(CollisionDetector([link.label for link in self.links]))
            if len(self.links) > 1
            else lambda stamp_ns, states: None
        )
        # Bound once too: a world without objects (or with only a landing pad) has none to touch.
        objects = [object_name(k, obj) for k, obj in enumerate(spec.scenery.objects)]
        pads = [object_name(k, obj) for k, obj in enumerate(spec.scenery.objects) if isinstance(obj, LandingPad)]
        self._scenery_hits: Callable[[int, list[RigidBodyState]], None] = (
            self._scenery_hits_of(SceneryCollisionDetector([link.label for link in self.links], objects, pads), objects)
            if len(objects) > len(pads)
            else lambda stamp_ns, states: None
        )
        self.add_on_set_parameters_callback(self._on_set_parameters)
        mode = "lockstep" if self.lockstep else f"free-running at {self.settings.real_time_factor}x"
        where = f"at {positions[0]} m" if len(positions) == 1 else f"x{len(positions)} at {list(positions)} m"
        self.get_logger().info(
            f"{self.vehicle.name} {where}, physics {physics_rate:g} Hz, sensors {sensor_rate:g} Hz, {mode}, "
            f"on_timeout={self.settings.on_timeout.value}{_camera_line(built.cameras, self.cameras)}"
        )

    def destroy_node(self) -> None:
        """The node, then its world: a PyBullet client holds 35 MB of native memory that nothing
        else frees, and a process that flies many flights (a campaign worker) held 3.5 GB after 100."""
        super().destroy_node()
        if self.cameras is not None:
            self.cameras.close()  # its render workers' processes, on every way out
        if not self._world_closed:
            self._world_closed = True
            self.fleet.close()

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        """Live changes take effect at the next step; a refused one changes nothing."""
        try:
            settings = self.settings.with_changes({param.name: param.value for param in params})
        except SimError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        if settings != self.settings:
            self.settings = settings
            for link in self.links:
                link.detector.limits = settings.limits
            self.get_logger().info(f"settings now {settings.values()}")
        return SetParametersResult(successful=True)

    # -- publishing ---------------------------------------------------------------

    def _publish_description(self, cameras: Sequence[CameraParams | None]) -> None:
        """/tf_static and each vehicle's robot_description, once: both are latched (transient local,
        depth 1), so a viewer that comes later gets them, and the one /tf_static message holds
        every vehicle's fixed frames."""
        fixed = []
        self._latched = [Channel(self, contract.TF_STATIC, self.published)]
        for link, camera in zip(self.links, cameras, strict=True):
            description = Channel(self, contract.ROBOT_DESCRIPTION, self.published, link.namespace)
            description.send(String(data=description_urdf(self.vehicle, camera, prefix=link.prefix)))
            self._latched.append(description)
            for f in vehicle_frames(self.vehicle, camera, prefix=link.prefix):
                fixed.append((f.parent, conversions.FramePose(f.child, f.translation, f.rotation)))
        self._latched[0].send(conversions.tf_msg(stamp_ns=0, frames=fixed))

    def publish(self, frames: list[SensorFrame]) -> None:
        # Order matters for the step's latency: imu/data_raw feeds the longest
        # path (filter, then PID), /clock feeds the setpoint sources, odom goes
        # straight to the PIDs; motor_speeds is read only by observers.
        for link, frame in zip(self.links, frames, strict=True):
            link.send_imu(frame)
        self.clock.send(conversions.clock_msg(frames[0].stamp_ns))
        for link, frame in zip(self.links, frames, strict=True):
            link.send_odometry(frame)
        # For viewers only, after everything the chain reads.
        world = contract.WORLD_FRAME
        self.tf.send(
            conversions.tf_msg(
                stamp_ns=frames[0].stamp_ns,
                frames=[(world, link.body_pose(frame)) for link, frame in zip(self.links, frames, strict=True)],
            )
        )

    def publish_event(
        self,
        *,
        stamp_ns: int,
        name: str,
        message: str,
        values: Mapping[str, object],
        vehicle: str = "",
    ) -> None:
        """One event on the global sim/events; ``vehicle`` (its namespace) goes into values and message."""
        if vehicle:
            message, values = f"{vehicle}: {message}", {**values, "vehicle": vehicle}
        self.get_logger().error(message)
        self.events.send(
            event_msg(stamp_ns=stamp_ns, name=name, level=EventLevel.ERROR, message=message, values=values)
        )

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
        """Not stopped (Ctrl-C) and the context still up; the context's lock is taken at most every 10 ms."""
        if self._stop.is_set():
            return False
        now = time.monotonic()
        if now - self._context_checked >= 0.01:
            self._context_checked = now
            self._context_up = self.context.ok()
        return self._context_up

    def _sample_optional(self, stamp_ns: int) -> None:
        states = self.fleet.states
        for link, state in zip(self.links, states, strict=True):
            link.sample_optional(stamp_ns, state)
        if self.cameras is not None:
            # Frames due now start rendering; those whose step has come (this one, in process,
            # or delay_steps before it) are published, waiting for their renderer if need be.
            try:
                frames = self.cameras.step(stamp_ns, states)
            except RenderError as exc:
                raise RunFailed(f"camera at {stamp_ns / 1e9:.3f} s: {exc}") from None
            for i, frame in frames:
                self.links[i].send_camera(frame)

    def _drain_cameras(self) -> None:
        """The run ends: the frames still in flight go out at its last step."""
        if self.cameras is not None:
            try:
                frames = self.cameras.drain()
            except RenderError as exc:
                raise RunFailed(f"camera at the end: {exc}") from None
            for i, frame in frames:
                self.links[i].send_camera(frame)

    def _run(self, executor: Executor) -> None:
        fleet = self.fleet
        frames = fleet.frames
        stamp_ns = frames[0].stamp_ns
        outside = self.outside
        if outside is not None:
            self._settle(outside, executor)
        self.publish(frames)
        self._wait_for_subscribers(executor, frames)
        self._sample_optional(stamp_ns)
        clock = time.perf_counter
        cost = self.cost
        links = self.links
        gate = None if outside is None or not outside.gate.window else outside.gate
        steps = 0
        while self._running():
            if self.duration_ns and stamp_ns >= self.duration_ns:
                self.get_logger().info(f"reached {stamp_ns / 1e9:.3f} s of sim time")
                self._drain_cameras()
                self._flush()
                return
            t0 = clock()
            self._wait(executor, stamp_ns, frames)
            t1 = clock()
            if gate is not None:
                # Every message of step k is out now (the chain answered it): no reader outside
                # may be more than a window of steps behind.
                steps += 1
                gate.after_step(steps)
                t1 = clock()
            try:
                frames = fleet.step([link.command for link in links])
            except SimError as exc:
                # A diverged state: end the run with the reason rather than publish NaN.
                raise RunFailed(f"simulation stopped at {stamp_ns / 1e9:.3f} s: {exc}") from None
            stamp_ns = frames[0].stamp_ns
            t2 = clock()
            self.publish(frames)
            self._sample_optional(stamp_ns)
            t3 = clock()
            cost["wait"] += t1 - t0
            cost["physics"] += t2 - t1
            cost["publish"] += t3 - t2
            cost["steps"] += 1
            states = fleet.states
            for link, state in zip(links, states, strict=True):
                for event in link.events(stamp_ns, state):
                    self._on_vehicle_event(event, link.namespace)
            self._collisions(stamp_ns, states)
            self._scenery_hits(stamp_ns, states)

    def _collisions_of(self, detector: CollisionDetector) -> Callable[[int, list[RigidBodyState]], None]:
        def check(stamp_ns: int, states: list[RigidBodyState]) -> None:
            for i, j, event in detector.update(stamp_ns, self.fleet.contacts(), states):
                pair = f"{self.links[i].label},{self.links[j].label}"
                self._on_vehicle_event(event, "", extra={"vehicles": pair})

        return check

    def _scenery_hits_of(
        self, detector: SceneryCollisionDetector, objects: Sequence[str]
    ) -> Callable[[int, list[RigidBodyState]], None]:
        def check(stamp_ns: int, states: list[RigidBodyState]) -> None:
            for i, event in detector.update(stamp_ns, self.fleet.scenery_contacts(), states):
                k = int(event.values["object"])
                self._on_vehicle_event(event, self.links[i].namespace, extra={"object": objects[k]})

        return check

    def _on_vehicle_event(self, event: VehicleEvent, vehicle: str, extra: Mapping[str, object] | None = None) -> None:
        values = {**event.values, **(extra or {})}
        self.publish_event(
            stamp_ns=event.stamp_ns, name=event.kind.value, message=event.message, values=values, vehicle=vehicle
        )
        if event.kind in self.settings.end_on:
            self._flush()
            who = f"{vehicle}: " if vehicle else ""
            raise RunFailed(f"run ended by end_on: {who}{event.message}", EXIT_VEHICLE_EVENT)

    def _flush(self, timeout: float = 10.0) -> None:
        """Stay until every reader acknowledged the last step: a writer that goes away
        takes its unacknowledged messages with it (measured: under load a recorder lost
        the final step of a run). One budget for them all; a topic whose reader outside
        stopped acknowledging, or whose reader's process has gone, is not waited for
        (runtime.flush_publishers)."""
        gate = None if self.outside is None else self.outside.gate
        flushed = flush_publishers(self, timeout, skip=None if gate is None else gate.is_stalled)
        for note in flushed.notes:
            self.get_logger().warning(note)

    def _report_cost(self) -> None:
        """Where a step's wall time went: the next optimisation should be obvious from this line."""
        n = max(self.cost["steps"], 1)
        parts = ", ".join(f"{k} {self.cost[k] / n * 1e6:.0f} us" for k in ("physics", "publish", "wait"))
        self.get_logger().info(f"per step: {parts} ({n:.0f} steps)")
        if self.outside is not None and (self.outside.gate.windows or self.outside.settle_seconds):
            gate = self.outside.gate
            self.get_logger().info(
                f"readers outside: discovery settled in {self.outside.settle_seconds:.3f} s; waited for "
                f"acknowledgements at {gate.waits} windows of {gate.window} steps, {gate.seconds:.3f} s in all; "
                f"the gate's {gate.windows} windows took {gate.checked * 1e3:.3f} ms"
            )

    def _settle(self, outside: OutsideReaders, executor: Executor) -> None:
        """Before step 0: let discovery of the readers already running finish (bounded), so they get the run."""
        pending = outside.settle(executor, born=self._born, running=self._running)
        if pending:
            shown = ", ".join(pending[:4]) + (f" and {len(pending) - 4} more" if len(pending) > 4 else "")
            self.get_logger().warning(
                f"discovery: {shown} still not matched after {outside.settle_seconds:.1f} s "
                f"(discovery_settle); starting anyway"
            )

    def _wait_for_subscribers(self, executor: Executor, frames: list[SensorFrame]) -> None:
        """Hold t = 0 until the observers (a recorder, a monitor) are matched, so they miss nothing."""

        def fewest() -> Channel:
            return min((link.odom for link in self.links), key=lambda ch: ch.publisher.get_subscription_count())

        done = self._hold(
            executor,
            frames,
            done=lambda: fewest().publisher.get_subscription_count() >= self.wait_for_subscribers,
            timeout=self.startup_timeout,
        )
        if not done:
            short = fewest()
            raise RunFailed(
                f"start-up: only {short.publisher.get_subscription_count()} of {self.wait_for_subscribers} "
                f"subscribers of {short.name} appeared within {self.startup_timeout:g} s (startup_timeout)",
                EXIT_STARTUP,
            )

    def _wait_for_answers(self, executor: Executor, stamp_ns: int, frames: list[SensorFrame]) -> None:
        """Lockstep: hold the step until every vehicle whose controller still answers has answered it."""
        live = self._live
        if self._hold(executor, frames, done=lambda: all(link.answered_ns == stamp_ns for link in live)):
            return
        policy = self.settings.on_timeout
        silent = [link for link in live if link.answered_ns != stamp_ns]
        messages = []
        for link in silent:
            message = (
                f"lockstep: no {link.command_topic} stamped {stamp_ns / 1e9:.3f} s within "
                f"{self.settings.lockstep_timeout:g} s wall time; is a controller running on this ROS_DOMAIN_ID? "
                f"on_timeout={policy.value}"
            )
            messages.append(message)
            self.publish_event(
                stamp_ns=stamp_ns,
                name=contract.EVENT_CONTROLLER_TIMEOUT,
                message=message,
                values={"timeout": self.settings.lockstep_timeout, "policy": policy.value},
                vehicle=link.namespace,
            )
        if policy is TimeoutPolicy.STOP:
            self._flush()
            raise RunFailed("; ".join(messages), EXIT_LOCKSTEP_TIMEOUT)
        # Each silent controller is declared lost for the rest of the run: its vehicle flies
        # on with the fallback command, so the user sees what it does without it. The others
        # stay in lockstep; with none left the world goes on at real_time_factor.
        for link in silent:
            link.lose_controller(motors_off=policy is TimeoutPolicy.MOTORS_OFF)
        self._live = [link for link in live if not link.controller_lost]
        if not self._live:
            self._wait = self._wait_paced

    def _hold(
        self,
        executor: Executor,
        frames: list[SensorFrame],
        *,
        done: Callable[[], bool],
        timeout: float | None = None,
    ) -> bool:
        """Spin until ``done()``, re-sending ``frames`` every resend_period; False after ``timeout``
        (default lockstep_timeout) wall seconds."""
        settings = self.settings
        limit = settings.lockstep_timeout if timeout is None else timeout
        hold = Hold(timeout=limit, resend_period=settings.resend_period, now=time.monotonic())
        while not done():
            executor.spin_once(timeout_sec=hold.spin_timeout)
            if not self._running():
                return True
            verdict = hold.after_spin(time.monotonic())
            if verdict is Verdict.TIMED_OUT:
                return False
            if verdict is Verdict.RESEND:
                # Whoever joined late (or whose discovery was not done) missed
                # this step: send it again with the same stamp.
                self.publish(frames)
        return True

    def _wait_paced(self, executor: Executor, stamp_ns: int, frames: list[SensorFrame]) -> None:
        """Free-running: hold each step until its wall deadline, taking commands as they come."""
        deadline = self._pace.next_deadline(time.monotonic(), self.settings.real_time_factor)
        while self._running():
            remaining = deadline - time.monotonic()
            if remaining <= 0.0:
                break
            executor.spin_once(timeout_sec=remaining)
        # Drain whatever arrived meanwhile, so the newest command is applied.
        executor.spin_once(timeout_sec=0.0)


def _camera_line(cameras: Sequence[CameraSensor | None], pipeline: CameraPipeline | None) -> str:
    """Which camera and renderer run: a benchmark or a user comparing images must know which one drew them."""
    camera = next((c for c in cameras if c is not None), None)
    if camera is None or pipeline is None:
        return ""
    params = camera.source.params
    where = (
        "in process, each frame published on its step"
        if not pipeline.workers
        else f"in {pipeline.workers} worker process(es), each frame published {pipeline.delay_steps} steps later"
    )
    return (
        f", camera {params.width}x{params.height} at {params.rate:g} Hz on the {camera.source.renderer.value} "
        f"renderer, {where}"
    )


def main(args: list[str] | None = None) -> int:
    return run_node(SimNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
