"""The live view's cost per control step (``quadsim bench``, its view section), beside the physics step.

A lone vehicle's messages of one control step (/clock, odom, imu/data, setpoint, motor_speeds, and
with ``camera`` a colour and a depth frame at the camera's 30 Hz) are built once per step, as the
nodes build them, and handed to a LiveView's own callbacks (serve=False: the recording goes to a
file only), for ``steps`` steps of a hover with a roll doublet. Only the callbacks are timed, the
batches they send included. Simulator.step is measured in the same run, just before, so the ratio
holds on a slow day and a fast one.
"""

from __future__ import annotations

import math
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.node import Node

from quad_msgs_bridge import contract
from quad_msgs_bridge.paths import default_vehicle
from quad_msgs_bridge.rotations import euler_to_quaternion
from quad_msgs_bridge.vehicle import load_vehicle
from quad_tools.view.live import LiveView

from . import measure

STEP_NS = 2_000_000  # 500 Hz, the sensor rate
CAMERA_EVERY = 17  # steps between frames: 30 Hz of a 500 Hz step, as the sim node rounds it
CAMERA_SIZE = (320, 240)


@dataclass(frozen=True)
class ViewCost:
    view_us: float  # the view's callbacks per control step
    physics_us: float  # Simulator.step (one control period), measured in the same run
    steps: int
    camera: bool
    dropped_frames: int  # frames the worker had no time for (a live view drops, never waits)

    @property
    def ratio(self) -> float:
        return self.view_us / self.physics_us


def _stamp(header: Any, ns: int) -> None:
    header.stamp.sec, header.stamp.nanosec = divmod(ns, 1_000_000_000)


def _step_messages(k: int, params_hover: float, camera: bool) -> list[tuple[str, Any]]:
    """The topic and message of each of step k's messages, in the order the graph sends them."""
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Image, Imu, JointState

    ns = k * STEP_NS
    t = ns * 1e-9
    roll = math.radians(10.0) * math.sin(2.0 * t)
    q = euler_to_quaternion(roll, 0.0, 0.0)
    clock = Clock()
    clock.clock.sec, clock.clock.nanosec = divmod(ns, 1_000_000_000)
    odom = Odometry()
    _stamp(odom.header, ns)
    odom.pose.pose.position.z = 1.0 + 0.5 * (1.0 - math.exp(-t))
    o = odom.pose.pose.orientation
    o.x, o.y, o.z, o.w = q
    imu = Imu()
    _stamp(imu.header, ns)
    imu.orientation.x, imu.orientation.y, imu.orientation.z, imu.orientation.w = q
    setpoint = PoseStamped()
    _stamp(setpoint.header, ns)
    setpoint.pose.position.z = 1.5
    setpoint.pose.orientation.w = 1.0
    speeds = JointState()
    _stamp(speeds.header, ns)
    speeds.velocity = [params_hover] * 4
    out: list[tuple[str, Any]] = [
        (contract.CLOCK.name, clock),
        (contract.ODOM.name, odom),
        (contract.IMU.name, imu),
        (contract.SETPOINT.name, setpoint),
        (contract.MOTOR_SPEEDS.name, speeds),
    ]
    if camera and k % CAMERA_EVERY == 0:
        w, h = CAMERA_SIZE
        colour = Image(width=w, height=h, encoding="rgb8", step=3 * w)
        _stamp(colour.header, ns)
        colour.data = np.random.default_rng(k).integers(0, 255, h * w * 3, dtype=np.uint8).tobytes()
        depth = Image(width=w, height=h, encoding="32FC1", step=4 * w)
        _stamp(depth.header, ns)
        depth.data = np.full(h * w, 2.5, dtype="<f4").tobytes()
        out += [(contract.CAMERA_IMAGE.name, colour), (contract.CAMERA_DEPTH_IMAGE.name, depth)]
    return out


def view_cost(*, steps: int = 5000, camera: bool = False, out: Path | None = None) -> ViewCost:
    """The LiveView's callbacks per control step, us, with Simulator.step measured just before."""
    physics = measure.physics_step_us(periods=2000)
    params = load_vehicle(default_vehicle())
    context = Context()
    rclpy.init(context=context)
    with tempfile.TemporaryDirectory() as tmp:
        node = Node("quadsim_view_bench", context=context)
        view = LiveView(node, namespaces=[""], vehicle=params, rrd=(out or Path(tmp)) / "view.rrd", serve=False)
        try:
            # Built before the clock starts: the nodes' cost of building them is not the view's.
            messages = [_step_messages(k, params.hover_speed, camera) for k in range(steps)]
            callbacks = view.callbacks
            start = time.perf_counter()
            for step in messages:
                for topic, msg in step:
                    callbacks[topic](msg)
            elapsed = time.perf_counter() - start
        finally:
            view.close()
            view.shutdown()
            node.destroy_node()
            rclpy.shutdown(context=context)
    return ViewCost(elapsed / steps * 1e6, physics, steps, camera, view.dropped_frames)


def _main() -> None:
    for camera in (False, True):
        cost = view_cost(camera=camera)
        print(
            f"view{' + camera' if camera else ''}: {cost.view_us:.1f} us per step,"
            f" physics step {cost.physics_us:.1f} us, ratio {cost.ratio:.3f}"
            f" ({cost.steps} steps, {cost.dropped_frames} frames dropped)"
        )


if __name__ == "__main__":
    _main()
