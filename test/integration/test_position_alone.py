"""The position loop's nodes started the way ``ros2 run`` starts them, and an outside position controller in its place.

The simulator, the filter, the PID and the reference each run in a process of their own
(``quadsim run``); the position loop is either ``quadsim run quad_controller position_node``
or this test's own 30-line controller, which uses only the documented topics: odom and
command/trajectory in, setpoint out, stamped with the state it answers.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rclpy.context import Context
from rclpy.node import Node
from rosharness import RosHarness, wait_for

from quad_msgs_bridge import contract, conversions
from quad_msgs_bridge.paths import default_vehicle
from quad_msgs_bridge.rotations import euler_to_quaternion
from quad_msgs_bridge.vehicle import load_vehicle

pytestmark = pytest.mark.integration

VEHICLE = load_vehicle(default_vehicle())
QUADSIM = str(Path(sys.executable).with_name("quadsim"))
GOAL = (0.6, -0.4, 1.5)


def run(log: Path, package: str, node: str, *params: str) -> subprocess.Popen[bytes]:
    args = [QUADSIM, "run", package, node, "--ros-args", "-p", "use_sim_time:=true"]
    for p in params:
        args += ["-p", p]
    return subprocess.Popen(
        args, stdout=log.open("wb"), stderr=subprocess.STDOUT, start_new_session=True, env=dict(os.environ)
    )


class Track(Node):
    """Keeps the vehicle's positions (and, as a user's controller would, answers with setpoints if asked to)."""

    def __init__(self, context: Context, *, control: bool) -> None:
        super().__init__("test_position_controller", context=context)
        self.positions: dict[int, tuple[float, float, float]] = {}
        self.reference: conversions.TrajectoryValues | None = None
        self.control = control
        self.pub = self.create_publisher(contract.SETPOINT.msg_type, contract.SETPOINT.name, contract.SETPOINT.qos)
        # Transient local, as an observer: the simulator may see this reader before it takes data,
        # and a volatile one could miss step 0 when the other nodes answer it at once.
        self.create_subscription(contract.ODOM.msg_type, contract.ODOM.name, self._on_odom, contract.OBSERVER)
        self.create_subscription(
            contract.TRAJECTORY.msg_type, contract.TRAJECTORY.name, self._on_reference, contract.TRAJECTORY.qos
        )
        self.pending: conversions.OdometryValues | None = None

    def _on_reference(self, msg: object) -> None:
        self.reference = conversions.trajectory_values(msg)  # type: ignore[arg-type]
        self._answer()

    def _on_odom(self, msg: object) -> None:
        odom = conversions.odometry_values(msg)  # type: ignore[arg-type]
        self.positions.setdefault(odom.stamp_ns, odom.position)
        self.pending = odom
        self._answer()

    def _answer(self) -> None:
        odom, ref = self.pending, self.reference
        if not self.control or odom is None or ref is None or ref.stamp_ns != odom.stamp_ns:
            return
        # A PD on position straight to tilt (yaw stays 0): small angles, a = g tilt.
        (x, y, _), (rx, ry, rz) = odom.position, ref.position
        vx, vy, _ = odom.linear_velocity  # base_link; at yaw 0 and small tilt, close to the world's
        ax, ay = 1.0 * (rx - x) - 1.6 * vx, 1.0 * (ry - y) - 1.6 * vy
        g = VEHICLE.gravity
        pitch, roll = max(-0.3, min(0.3, ax / g)), max(-0.3, min(0.3, -ay / g))
        self.pub.publish(
            conversions.setpoint_msg(
                stamp_ns=odom.stamp_ns, altitude=rz, orientation=euler_to_quaternion(roll, pitch, 0.0), x=rx, y=ry
            )
        )


@pytest.mark.parametrize("position_loop", ["position_node", "outside"])
def test_a_waypoint_is_reached_over_the_documented_topics(
    ros: RosHarness, procs: list[subprocess.Popen[bytes]], tmp_path: Path, position_loop: str
) -> None:
    waypoints = tmp_path / "goal.txt"
    waypoints.write_text("6.0 {} {} {} 0\n".format(*GOAL))
    track = ros.add(lambda ctx: Track(ctx, control=position_loop == "outside"))
    odom_readers = 2  # pid_node and this test (whose node is the position loop in the outside case)
    if position_loop == "position_node":
        odom_readers += 1
        procs.append(run(tmp_path / "position.log", "quad_controller", "position_node"))
    procs.append(run(tmp_path / "filter.log", "quad_controller", "filter_node"))
    procs.append(run(tmp_path / "pid.log", "quad_controller", "pid_node"))
    procs.append(run(tmp_path / "trajectory.log", "quad_controller", "trajectory_node", f"waypoints:={waypoints}"))
    procs.append(
        sim := run(
            tmp_path / "sim.log",
            "quad_sim",
            "sim_node",
            "initial_position:=[0.0, 0.0, 1.5]",
            f"initial_rotor_speed:={VEHICLE.hover_speed!r}",
            "duration:=6.0",
            f"wait_for_subscribers:={odom_readers}",
            "lockstep_timeout:=60.0",
        )
    )
    wait_for(lambda: sim.poll() is not None, timeout=600, what="the simulator to reach 6 s")
    logs = {p.name: p.read_text() for p in tmp_path.glob("*.log")}
    assert sim.returncode == 0, logs
    stamps = sorted(track.positions)  # type: ignore[attr-defined]
    assert stamps[0] == 0 and stamps[-1] == 6_000_000_000
    assert np.array_equal(np.diff(stamps), np.full(len(stamps) - 1, 2_000_000))  # lockstep: every step
    final = np.array(track.positions[stamps[-1]])  # type: ignore[attr-defined]
    assert math.dist(final, GOAL) < 0.1, f"{position_loop}: ended at {final}, {math.dist(final, GOAL):.3f} m off"
