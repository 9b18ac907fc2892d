"""The simulator on its own, started the way ``ros2 run`` starts it, closed by this test's controller.

Only the documented topics are used: odom in, command/motor_speed out.
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from rclpy.context import Context
from rclpy.node import Node
from rosharness import RosHarness, wait_for

from quad_msgs_bridge import contract, conversions
from quad_msgs_bridge.paths import default_vehicle, resolve
from quad_msgs_bridge.vehicle import load_vehicle

pytestmark = pytest.mark.integration

VEHICLE = load_vehicle(default_vehicle())
QUADSIM = str(Path(sys.executable).with_name("quadsim"))


class HoverController(Node):
    """A PD altitude hold written from the contract alone, as a user's client would be."""

    def __init__(self, context: Context, *, target: float = 1.0, bad: dict[int, str] | None = None) -> None:
        super().__init__("test_hover_controller", context=context)
        self.target = target
        self.bad = bad or {}
        self.z: list[tuple[int, float]] = []
        self.answered = 0
        self.pub = self.create_publisher(
            contract.MOTOR_COMMAND.msg_type, contract.MOTOR_COMMAND.name, contract.MOTOR_COMMAND.qos
        )
        self.create_subscription(contract.ODOM.msg_type, contract.ODOM.name, self._on_odom, contract.ODOM.qos)

    def _on_odom(self, msg: object) -> None:
        odom = conversions.read_odometry(msg)  # type: ignore[arg-type]
        step = odom.stamp_ns // 2_000_000
        if not self.z or odom.stamp_ns > self.z[-1][0]:
            self.z.append((odom.stamp_ns, float(odom.position[2])))
        accel = 4.0 * (self.target - odom.position[2]) - 3.0 * odom.linear_velocity[2]
        speed = VEHICLE.hover_speed * math.sqrt(max(0.1, 1.0 + accel / VEHICLE.gravity))
        speeds = [speed] * 4
        names = list(VEHICLE.rotor_names)
        kind = self.bad.get(step)
        if kind == "nan":
            speeds[1] = float("nan")
        elif kind == "three":
            speeds = speeds[:3]
        elif kind == "negative":
            speeds[2] = -100.0
        elif kind == "names":
            names = names[::-1]
        msg_out = conversions.speeds_msg(stamp_ns=odom.stamp_ns, names=names, speeds=[0.0] * len(speeds))
        msg_out.velocity = speeds  # bypass the encoder's float() so NaN goes out as is
        self.pub.publish(msg_out)
        self.answered += 1


def start_sim(log: Path, *params: str, env: dict[str, str] | None = None) -> subprocess.Popen[bytes]:
    args = [QUADSIM, "run", "quad_sim", "sim_node", "--ros-args"]
    for p in params:
        args += ["-p", p]
    return subprocess.Popen(
        args, stdout=log.open("wb"), stderr=subprocess.STDOUT, start_new_session=True, env=env or dict(os.environ)
    )


@pytest.fixture
def sim_log(tmp_path: Path) -> Path:
    return tmp_path / "sim_node.log"


HOVER = [
    "initial_position:=[0.0, 0.0, 1.0]",
    f"initial_rotor_speed:={VEHICLE.hover_speed!r}",
    "duration:=1.0",
    "lockstep_timeout:=60.0",
]


def test_quadsim_run_sim_alone_closed_by_a_late_client(ros: RosHarness, procs: list, sim_log: Path) -> None:
    procs.append(sim := start_sim(sim_log, *HOVER))
    # The client joins well after the simulator is up: the re-sent first step lets it connect.
    time.sleep(1.0)
    assert sim.poll() is None, sim_log.read_text()
    ctl = ros.add(lambda ctx: HoverController(ctx))
    wait_for(lambda: sim.poll() is not None, timeout=300, what="the simulator to reach 1 s")
    assert sim.returncode == 0, sim_log.read_text()
    z = np.array([v for _, v in ctl.z])  # type: ignore[attr-defined]
    stamps = np.array([s for s, _ in ctl.z])  # type: ignore[attr-defined]
    assert stamps[0] == 0 and stamps[-1] == 1_000_000_000
    assert (np.diff(stamps) == 2_000_000).all()
    assert np.abs(z - 1.0).max() < 0.01
    assert "reached 1.000 s" in sim_log.read_text()


def test_bad_commands_are_rejected_and_the_last_valid_one_held(ros: RosHarness, procs: list, sim_log: Path) -> None:
    bad = {10: "nan", 20: "three", 30: "negative", 40: "names"}
    ctl = ros.add(lambda ctx: HoverController(ctx, bad=bad))
    speeds: list[list[float]] = []

    class Speeds(Node):
        def __init__(self, context: Context) -> None:
            super().__init__("test_speed_listener", context=context)
            self.create_subscription(
                contract.MOTOR_SPEEDS.msg_type,
                contract.MOTOR_SPEEDS.name,
                lambda m: speeds.append(list(m.velocity)),
                contract.OBSERVER,
            )
            # The simulator's wait_for_subscribers counts odom readers: be one.
            self.create_subscription(contract.ODOM.msg_type, contract.ODOM.name, lambda m: None, contract.ODOM.qos)

    ros.add(Speeds)
    procs.append(sim := start_sim(sim_log, *HOVER, "duration:=0.2", "wait_for_subscribers:=2"))
    wait_for(lambda: sim.poll() is not None, timeout=300, what="the simulator to reach 0.2 s")
    assert sim.returncode == 0, sim_log.read_text()
    log = sim_log.read_text()
    assert "command rejected" in log
    for text in ("NaN or Inf", "expected 4 rotor speeds, got 3", "must be >= 0 rad/s", "rotor names must be"):
        assert text in log, f"{text!r} not logged:\n{log}"
    values = np.array(speeds)
    assert np.isfinite(values).all()
    # Held: the controller's valid commands stay within a hair of hover, so must every measured speed.
    assert np.abs(values - VEHICLE.hover_speed).max() < 0.02 * VEHICLE.hover_speed
    assert ctl.answered >= 100  # type: ignore[attr-defined]


def test_silent_controller_gives_a_clear_error_not_a_hang(procs: list, sim_log: Path) -> None:
    procs.append(sim := start_sim(sim_log, *HOVER[:2], "lockstep_timeout:=1.0"))
    wait_for(lambda: sim.poll() is not None, timeout=60, what="the simulator to give up")
    assert sim.returncode == 3
    assert "lockstep: no command/motor_speed stamped 0.000 s within 1 s wall time" in sim_log.read_text()


def test_malformed_params_file_names_the_bad_key(procs: list, sim_log: Path, tmp_path: Path) -> None:
    text = default_vehicle().read_text().replace("arm_length:", "arm_lenght:")
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    procs.append(sim := start_sim(sim_log, f"params_file:={bad}"))
    wait_for(lambda: sim.poll() is not None, timeout=60, what="the simulator to refuse the file")
    assert sim.returncode == 2
    log = sim_log.read_text()
    assert f"{bad}: unknown key 'arm_lenght'" in log
    assert "Traceback" not in log


@pytest.mark.parametrize(
    ("key", "value", "match"),
    [
        ("width", {"value": 0, "unit": "pixels"}, r"camera\.width = 0 pixels is out of range"),
        ("height", {"value": -240, "unit": "pixels"}, r"camera\.height = -240 pixels is out of range"),
        ("horizontal_fov", {"value": 180.0, "unit": "deg"}, r"camera\.horizontal_fov = 180 deg .*\(0, 180\) deg"),
        (
            "near",
            {"value": 60.0, "unit": "m"},
            r"camera\.far = 50 m is out of range .*> near = 60 m\)",
        ),
        ("rate", {"value": 501.0, "unit": "Hz"}, r"camera\.rate = 501 Hz .*<= the sensor rate 500 Hz"),
    ],
)
def test_bad_camera_parameters_are_refused_at_start_up_naming_them(
    procs: list, sim_log: Path, tmp_path: Path, key: str, value: object, match: str
) -> None:
    suite = yaml.safe_load(resolve("sensors", "camera").read_text())
    suite["camera"][key] = value
    bad = tmp_path / "bad_camera.yaml"
    bad.write_text(yaml.safe_dump(suite))
    procs.append(sim := start_sim(sim_log, f"sensors:={bad}"))
    wait_for(lambda: sim.poll() is not None, timeout=60, what="the simulator to refuse the camera")
    log = sim_log.read_text()
    assert sim.returncode == 2, log
    errors = [line for line in log.splitlines() if "bad_camera.yaml" in line]
    assert len(errors) == 1 and re.search(match, errors[0]), log
    assert "Traceback" not in log


class EventListener(Node):
    """Reads sim/events as any diagnostics client would; also an odom reader for wait_for_subscribers."""

    def __init__(self, context: Context) -> None:
        super().__init__("test_event_listener", context=context)
        self.events: list[object] = []
        self.create_subscription(contract.EVENTS.msg_type, contract.EVENTS.name, self.events.append, contract.OBSERVER)
        self.create_subscription(contract.ODOM.msg_type, contract.ODOM.name, lambda m: None, contract.ODOM.qos)


def test_motors_off_without_a_controller_falls_and_crashes(ros: RosHarness, procs: list, sim_log: Path) -> None:
    from quad_msgs_bridge.events import read_event

    listener = ros.add(EventListener)
    params = (*HOVER[:2], "lockstep_timeout:=1.0", "on_timeout:=motors_off", "wait_for_subscribers:=1")
    procs.append(sim := start_sim(sim_log, *params))
    wait_for(lambda: sim.poll() is not None, timeout=120, what="the simulator to end the run")
    assert sim.returncode == 4, sim_log.read_text()
    wait_for(lambda: len(listener.events) >= 2, timeout=30, what="both events")  # type: ignore[attr-defined]
    timeout, crash = (read_event(m) for m in listener.events)  # type: ignore[attr-defined, arg-type]
    assert (timeout.name, crash.name) == ("controller_timeout", "crash")
    assert timeout.stamp_ns == 0 and timeout.values["policy"] == "motors_off"
    # Free fall from 1 m (box bottom 0.97 m) at a = g - idle thrust / m: sqrt(2 h / a) = 0.45 s, v = 4.3 m/s.
    assert 0.40e9 < crash.stamp_ns < 0.50e9, crash
    assert 4.0 < float(crash.values["speed"]) < 4.6, crash
    assert "run ended by end_on: crash at" in sim_log.read_text()


def test_end_on_none_lets_the_run_go_on_after_a_crash(ros: RosHarness, procs: list, sim_log: Path) -> None:
    ros.add(EventListener)
    params = (
        *HOVER[:2],
        "lockstep_timeout:=1.0",
        "on_timeout:=motors_off",
        "end_on:=none",
        "duration:=1.0",
        "wait_for_subscribers:=1",
    )
    procs.append(sim := start_sim(sim_log, *params))
    wait_for(lambda: sim.poll() is not None, timeout=120, what="the simulator to reach 1 s")
    log = sim_log.read_text()
    assert sim.returncode == 0, log
    assert "crash at" in log and "reached 1.000 s" in log


def test_a_flood_of_commands_does_not_stop_the_simulator(ros: RosHarness, procs: list, sim_log: Path) -> None:
    """20,000 commands as fast as one process can send them, into a free-running simulator."""
    clock: list[int] = []

    class Flood(Node):
        def __init__(self, context: Context) -> None:
            super().__init__("test_flood", context=context)
            self.pub = self.create_publisher(
                contract.MOTOR_COMMAND.msg_type, contract.MOTOR_COMMAND.name, contract.MOTOR_COMMAND.qos
            )
            self.create_subscription(
                contract.CLOCK.msg_type,
                contract.CLOCK.name,
                lambda m: clock.append(conversions.stamp_to_ns(m.clock)),
                contract.OBSERVER,
            )

    flood = ros.add(Flood)
    params = ("lockstep:=false", *HOVER[:2], "duration:=3.0")
    procs.append(sim := start_sim(sim_log, *params))
    wait_for(lambda: len(clock) > 50, timeout=60, what="the simulator to run")
    msg = conversions.speeds_msg(stamp_ns=0, names=VEHICLE.rotor_names, speeds=[VEHICLE.hover_speed] * 4)
    bad = conversions.speeds_msg(stamp_ns=0, names=VEHICLE.rotor_names, speeds=[0.0] * 3)
    for i in range(20_000):
        flood.pub.publish(bad if i % 2 else msg)  # type: ignore[attr-defined]
    wait_for(lambda: sim.poll() is not None, timeout=120, what="the simulator to reach 3 s")
    log = sim_log.read_text()
    assert sim.returncode == 0, log
    assert clock[-1] == 3_000_000_000 and len(set(clock)) == 1501
    rejected = [line for line in log.splitlines() if "command rejected" in line]
    assert 1 <= len(rejected) <= 10, rejected  # rate-limited: at most one line per wall second


def test_the_adis16448_suite_publishes_gps_and_pressure(ros: RosHarness, procs: list, sim_log: Path) -> None:
    from quad_sim.sensors.barometer import isa_pressure
    from quad_sim.sensors.sensor_config import load_sensors

    suite = load_sensors("adis16448")
    got: dict[str, list[object]] = {"gps/fix": [], "gps/vel": [], "air_pressure": []}

    class Listener(Node):
        def __init__(self, context: Context) -> None:
            super().__init__("test_sensor_listener", context=context)
            for topic in (contract.GPS_FIX, contract.GPS_VELOCITY, contract.AIR_PRESSURE):
                self.create_subscription(topic.msg_type, topic.name, got[topic.name].append, contract.OBSERVER)
            self.create_subscription(contract.ODOM.msg_type, contract.ODOM.name, lambda m: None, contract.ODOM.qos)

    ros.add(Listener)
    params = ("lockstep:=false", *HOVER[:2], "duration:=2.0", "sensors:=adis16448", "wait_for_subscribers:=1")
    procs.append(sim := start_sim(sim_log, *params))
    wait_for(lambda: sim.poll() is not None, timeout=120, what="the simulator to reach 2 s")
    assert sim.returncode == 0, sim_log.read_text()
    wait_for(lambda: len(got["air_pressure"]) >= 101, timeout=30, what="every pressure reading")
    # 5 Hz GPS and 50 Hz barometer over [0, 2] s, t = 0 included.
    assert (len(got["gps/fix"]), len(got["gps/vel"]), len(got["air_pressure"])) == (11, 11, 101)
    fixes = got["gps/fix"]
    lat = np.array([f.latitude for f in fixes])  # type: ignore[attr-defined]
    alt = np.array([f.altitude for f in fixes])  # type: ignore[attr-defined]
    # Free-running at hover speed, uncontrolled, the vehicle stays within centimetres of 1 m in 2 s.
    north_m = (lat - np.degrees(suite.gps.origin_latitude)) * 111_200.0
    assert np.abs(north_m).max() < 5 * suite.gps.horizontal_noise  # white noise of 3 m, no drift
    assert np.abs(alt - (suite.gps.origin_altitude + 1.0)).max() < 5 * suite.gps.vertical_noise
    assert np.std(north_m) > 0.3 * suite.gps.horizontal_noise  # the noise is really on
    assert all(f.position_covariance_type == 2 for f in fixes)  # type: ignore[attr-defined]
    pressure = np.array([m.fluid_pressure for m in got["air_pressure"]])  # type: ignore[attr-defined]
    expected = isa_pressure(suite.baro.ground_altitude + 1.0, suite.baro.sea_level_pressure)
    spread = 5 * math.hypot(suite.baro.pressure_noise, suite.baro.drift_sigma)
    assert np.abs(pressure - expected).max() < spread
    assert 0.5 * suite.baro.pressure_noise < np.std(np.diff(pressure)) / math.sqrt(2) < 2 * suite.baro.pressure_noise
