"""LiveView: a flight drawn as it flies, from an observer node's subscriptions, served to a browser.

fly attaches it to its monitor node. The callbacks run on the flight's executor thread (composed,
the same thread as the lockstep chain), so each reads a few fields and appends them to a batch
(log.py), and the batches go out as columns every BATCH_STEPS /clock messages. Nothing here
publishes, and nothing writes to a message: on the intra-process path the objects are shared.
"""

from __future__ import annotations

import uuid
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import rerun as rr
from rclpy.node import Node
from rclpy.subscription import Subscription

from quad_msgs_bridge import contract
from quad_msgs_bridge.vehicle import VehicleParams
from quad_sim.node.sim_vehicle import qualified
from quad_tools.netports import LOOPBACK

from .log import FlightLog
from .scene import BATCH_STEPS
from .server import WebServer, attach_sinks, page_url

APPLICATION = "quadsim"
RGB8, DEPTH32 = "rgb8", "32FC1"
CAMERA_TOPICS = (contract.CAMERA_IMAGE.name, contract.CAMERA_DEPTH_IMAGE.name)

Callback = Callable[[Any], None]


def _ns(stamp: Any) -> int:
    return int(stamp._sec) * 1_000_000_000 + int(stamp._nanosec)


def handlers(log: FlightLog, ns: str) -> dict[str, Callback]:
    """One vehicle's callbacks by relative topic name. They read rosidl's slots (``_x`` behind
    the property ``x``), as the monitor's handlers do: a property call costs more than its number."""

    def odom(msg: Any) -> None:
        pose = msg._pose._pose
        p, q = pose._position, pose._orientation
        log.on_odom(ns, _ns(msg._header._stamp), (p._x, p._y, p._z), (q._x, q._y, q._z, q._w))

    def estimate(msg: Any) -> None:
        q = msg._orientation
        log.on_estimate(ns, _ns(msg._header._stamp), (q._x, q._y, q._z, q._w))

    def setpoint(msg: Any) -> None:
        pose = msg._pose
        q = pose._orientation
        log.on_setpoint(ns, _ns(msg._header._stamp), pose._position._z, (q._x, q._y, q._z, q._w))

    def motors(msg: Any) -> None:
        log.on_motors(ns, _ns(msg._header._stamp), msg._velocity.tolist())

    def reference(msg: Any) -> None:
        points = msg._points
        if points and points[0]._transforms:
            p = points[0]._transforms[0]._translation
            log.on_reference(ns, _ns(msg._header._stamp), (p._x, p._y, p._z))

    def image(depth: bool, encoding: str) -> Callback:
        def take(msg: Any) -> None:
            stamp = _ns(msg._header._stamp)
            if msg._encoding == encoding and log.wants_frame(ns, stamp, depth=depth):
                log.on_frame(ns, stamp, msg._width, msg._height, depth=depth, data=msg._data)

        return take

    return {
        contract.ODOM.name: odom,
        contract.IMU.name: estimate,
        contract.SETPOINT.name: setpoint,
        contract.MOTOR_SPEEDS.name: motors,
        contract.TRAJECTORY.name: reference,
        contract.CAMERA_IMAGE.name: image(False, RGB8),
        contract.CAMERA_DEPTH_IMAGE.name: image(True, DEPTH32),
    }


class LiveView:
    """The flight on ``node``'s subscriptions drawn into a recording: view.rrd at ``rrd``, and (``serve``)
    a gRPC server with the web viewer's page at ``url``."""

    def __init__(
        self,
        node: Node,
        *,
        namespaces: Sequence[str],
        vehicle: VehicleParams,
        rrd: Path,
        web_port: int = 9090,
        grpc_port: int = 9876,
        host: str = LOOPBACK,
        serve: bool = True,
        batch_steps: int = BATCH_STEPS,
    ) -> None:
        self.url = page_url(host, web_port, grpc_port)
        self.rrd = rrd
        self._node = node
        self.rec = rr.RecordingStream(APPLICATION, recording_id=uuid.uuid4())
        # Only the sim-time timeline: wall-clock times would differ between two runs of one flight.
        self.rec.set_log_time_enabled(False)
        self.rec.set_log_tick_enabled(False)
        self._web: WebServer | None = attach_sinks(
            self.rec, rrd, serve=serve, host=host, web_port=web_port, grpc_port=grpc_port
        )
        self.log = FlightLog(self.rec, namespaces, vehicle, batch_steps=batch_steps)
        # Every callback by its full topic name: what the bench feeds messages into.
        self.callbacks: dict[str, Callback] = {contract.CLOCK.name: self._on_clock}
        types = {t.name: t for t in contract.ALL_TOPICS}
        self._subs: list[Subscription] = [
            node.create_subscription(contract.CLOCK.msg_type, contract.CLOCK.name, self._on_clock, contract.OBSERVER)
        ]
        for ns in namespaces:
            for relative, callback in handlers(self.log, ns).items():
                name = qualified(ns, relative)
                self.callbacks[name] = callback
                topic = types[relative]
                # As an observer, at the camera's depth: frames are 0.2-0.3 MB each.
                qos = contract.CAMERA_PUBLISHED if relative in CAMERA_TOPICS else contract.OBSERVER
                self._subs.append(node.create_subscription(topic.msg_type, name, callback, qos))
        self._closed = False

    def _on_clock(self, msg: Any) -> None:
        self.log.step()

    @property
    def dropped_frames(self) -> int:
        return self.log.frames.dropped

    def close(self) -> None:
        """Stop subscribing and send everything: view.rrd holds the whole flight (its index, the
        file's footer, is written by shutdown while the gRPC server still serves); the servers stay."""
        if self._closed:
            return
        self._closed = True
        for sub in self._subs:
            self._node.destroy_subscription(sub)
        self._subs.clear()
        self.log.close()
        self.rec.flush()
        if self._web is None:
            self.rec.disconnect()  # nothing served: finish the file now

    def shutdown(self) -> None:
        """Stop the servers (closing first if need be); view.rrd gets its footer."""
        self.close()
        self.rec.disconnect()
        if self._web is not None:
            self._web.stop()
            self._web = None
