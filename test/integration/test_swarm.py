"""Two vehicles in one world, in lockstep over the real graph: each follows its own setpoints.

The check that no command was mixed up between namespaces is the motor model itself:
replaying vehicle i's own commands through MotorModel must give vehicle i's measured
rotor speeds to round-off, and vehicle j's commands must not.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from bagsupport import topic_digests
from flyprocs import FlyRun, tagged
from rosharness import fresh_domain

from quad_msgs_bridge.paths import default_vehicle
from quad_msgs_bridge.vehicle import load_vehicle
from quad_sim.physics.motors import MotorModel
from quad_tools.bag.bagdata import FlightData, read_flight

pytestmark = pytest.mark.integration

SWARM = ("--vehicles", "2", "--stagger", "0.5", "--duration", "2", "--no-plot")
STEPS = 2 * 500  # sensor steps in 2 s
STAGGER = 0.5  # m


@dataclass
class Swarm:
    out: Path
    summary: dict[str, Any]
    flights: dict[str, FlightData]


def fly(out: Path, *extra: str) -> Swarm:
    run = FlyRun(out, (*SWARM, *extra)).start()
    try:
        code = run.wait(600)
    finally:
        run.kill_all()
    assert code == 0, run.stderr[-3000:]
    assert not tagged(run.tag)
    return Swarm(out, run.summary(), {ns: read_flight(out / "bag", ns) for ns in ("quad0", "quad1")})


@pytest.fixture(scope="module")
def swarm(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Swarm]:
    fresh_domain()
    yield fly(tmp_path_factory.mktemp("swarm"), "--isolated")


def test_every_vehicle_has_its_own_chain_and_all_ended_cleanly(swarm: Swarm) -> None:
    codes = swarm.summary["node_exit_codes"]
    assert set(codes) == {"sim_node"} | {
        f"quad{i}/{n}" for i in range(2) for n in ("filter_node", "pid_node", "setpoint_node")
    }
    assert set(codes.values()) == {0}
    assert swarm.summary["status"] == "ok" and swarm.summary["events"] == []
    assert set(swarm.summary["vehicles"]) == {"quad0", "quad1"}


def test_lockstep_waited_for_every_vehicle_at_every_step(swarm: Swarm) -> None:
    step = np.arange(STEPS + 1) * 2e-3
    for ns, flight in swarm.flights.items():
        np.testing.assert_allclose(flight.odom.t, step, atol=1e-12, err_msg=ns)
        assert flight.command is not None
        # One answer per step, stamped with the step it answers (the last one, 2 s, the world
        # no longer needs, but the controller answers it before it is stopped).
        assert len(flight.command.t) in (STEPS, STEPS + 1), ns
        np.testing.assert_allclose(flight.command.t, step[: len(flight.command.t)], atol=1e-12, err_msg=ns)


def test_each_vehicle_started_in_its_place_and_followed_its_own_altitude(swarm: Swarm) -> None:
    for i, (ns, flight) in enumerate(sorted(swarm.flights.items())):
        assert flight.setpoint is not None
        np.testing.assert_allclose(flight.setpoint.altitude, 1.5 + i * STAGGER, err_msg=ns)
        np.testing.assert_allclose(flight.odom.position[0], [float(i), 0.0, 1.0], atol=1e-3, err_msg=ns)
        # Paper's altitude loop: rise time about 1 s, so at 2 s within a few cm of the setpoint.
        final = flight.odom.position[-50:, 2].mean()
        assert final == pytest.approx(1.5 + i * STAGGER, abs=0.05), ns
    climbs = [f.odom.position[-1, 2] - f.odom.position[0, 2] for _, f in sorted(swarm.flights.items())]
    assert climbs[1] - climbs[0] == pytest.approx(STAGGER, abs=0.05)


def replay(commands: np.ndarray, initial: np.ndarray) -> np.ndarray:
    """Rotor speeds after each step held at each command: 1 kHz physics, two substeps per step."""
    params = load_vehicle(default_vehicle())
    motors = MotorModel(params, dt=1e-3, initial_speed=initial)
    out = []
    for cmd in commands:
        motors.step(cmd)
        out.append(motors.step(cmd))
    return np.array(out)


def test_no_command_went_to_the_other_vehicle(swarm: Swarm) -> None:
    speeds = {ns: f.motor_speeds for ns, f in swarm.flights.items()}
    commands = {ns: f.command for ns, f in swarm.flights.items()}
    for ns, other in (("quad0", "quad1"), ("quad1", "quad0")):
        measured, own, theirs = speeds[ns], commands[ns], commands[other]
        assert measured is not None and own is not None and theirs is not None
        start, after = measured.speeds[0], measured.speeds[1:]  # after[k]: held at the command of step k
        np.testing.assert_allclose(replay(own.speeds[:STEPS], start), after, rtol=1e-12, err_msg=ns)
        # The vehicles fly different climbs, so the other's commands give other speeds.
        assert np.abs(replay(theirs.speeds[:STEPS], start) - after).max() > 5.0


def test_composed_gives_the_same_messages_for_every_vehicle(swarm: Swarm, tmp_path: Path) -> None:
    """The default layout (every node in fly's process, intra-process) against one process per node."""
    fresh_domain()  # not to meet the first run's endpoints while their leases last
    composed = fly(tmp_path / "composed")
    assert composed.summary["layout"] == "composed" and composed.summary["intra_process"] is True
    a, b = topic_digests(swarm.out / "bag"), topic_digests(composed.out / "bag")
    assert {"/quad0/odom", "/quad1/odom", "/quad0/command/motor_speed", "/quad1/command/motor_speed"} <= set(a)
    assert a == b


def test_each_vehicle_has_its_own_frames_under_one_odom(swarm: Swarm) -> None:
    """tf_prefix's way: quad<i>/base_link and its fixed frames, each tree hanging from the one odom."""
    import xml.etree.ElementTree as ET

    from rosbags.highlevel import AnyReader

    moving: dict[str, list[tuple[int, tuple[float, float, float]]]] = {}
    static: dict[str, str] = {}
    descriptions: dict[str, str] = {}
    odom_children: set[str] = set()
    with AnyReader([swarm.out / "bag"]) as reader:
        for conn, _, raw in reader.messages():
            if (
                conn.topic not in ("/tf", "/tf_static", "/quad0/odom", "/quad1/odom")
                and "robot_description" not in conn.topic
            ):
                continue
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic.endswith("/odom"):
                odom_children.add(f"{conn.topic.split('/')[1]} {msg.child_frame_id}")
            elif conn.topic.endswith("robot_description"):
                descriptions[conn.topic] = msg.data
            else:
                for t in msg.transforms:
                    if conn.topic == "/tf_static":
                        static[t.child_frame_id] = t.header.frame_id
                    else:
                        assert t.header.frame_id == "odom"
                        stamp = t.header.stamp.sec * 10**9 + t.header.stamp.nanosec
                        p = t.transform.translation
                        moving.setdefault(t.child_frame_id, []).append((stamp, (p.x, p.y, p.z)))
    assert set(moving) == {"quad0/base_link", "quad1/base_link"}
    assert odom_children == {"quad0 quad0/base_link", "quad1 quad1/base_link"}
    for ns in ("quad0", "quad1"):
        assert len({s for s, _ in moving[f"{ns}/base_link"]}) == STEPS + 1  # every step, re-sends aside
        assert static[f"{ns}/rotor_0"] == static[f"{ns}/imu_link"] == f"{ns}/base_link"
        links = {link.get("name") for link in ET.fromstring(descriptions[f"/{ns}/robot_description"]).findall("link")}
        assert {f"{ns}/base_link", f"{ns}/rotor_0", f"{ns}/imu_link"} <= links
    # The two start STAGGER apart along x: the frames are each vehicle's own.
    assert moving["quad1/base_link"][0][1][0] - moving["quad0/base_link"][0][1][0] == pytest.approx(1.0)
