"""quadsim topic verbs against a running, free-running sim_node (500 Hz), and their bad-input errors.

The simulator runs once for this module, in a DDS domain of its own; each CLI
call is a real ``quadsim`` process. Results that depend on discovery are retried
a few times (a fresh process needs a moment to see the graph).
"""

from __future__ import annotations

import re
from collections.abc import Callable

import pytest
import yaml
from clisim import Result, quadsim
from rclpy.context import Context
from rclpy.node import Node
from rosharness import RosHarness, wait_for
from sensor_msgs.msg import Image, JointState

from quad_msgs_bridge import contract

pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("own_domain")]


def until(run: Callable[[], Result], ok: Callable[[Result], bool], tries: int = 4) -> Result:
    """Run again while discovery may not have completed; return the last result."""
    for _ in range(tries):
        result = run()
        if ok(result):
            break
    return result


def test_list_shows_the_contract_topics_with_types(sim_env: dict[str, str]) -> None:
    expected = [
        "/clock [rosgraph_msgs/msg/Clock]",
        "/command/motor_speed [sensor_msgs/msg/JointState]",
        "/imu/data_raw [sensor_msgs/msg/Imu]",
        "/motor_speeds [sensor_msgs/msg/JointState]",
        "/odom [nav_msgs/msg/Odometry]",
    ]
    result = until(
        lambda: quadsim("topic", "list", "-t", env=sim_env), lambda r: set(expected) <= set(r.stdout.split("\n"))
    )
    assert result.code == 0, result.stderr
    lines = result.stdout.splitlines()
    assert set(expected) <= set(lines)
    assert lines == sorted(lines)
    plain = quadsim("topic", "list", env=sim_env).stdout.splitlines()
    assert "/odom" in plain and all("[" not in line for line in plain)
    count = quadsim("topic", "list", "-c", env=sim_env)
    assert int(count.stdout.strip()) >= 5


def test_list_verbose_counts_publishers_and_subscribers(sim_env: dict[str, str]) -> None:
    want = " * /command/motor_speed [sensor_msgs/msg/JointState] 1 subscriber"
    result = until(lambda: quadsim("topic", "list", "-v", env=sim_env), lambda r: want in r.stdout)
    published, subscribed = result.stdout.split("Subscribed topics:")
    assert published.startswith("Published topics:\n")
    assert " * /imu/data_raw [sensor_msgs/msg/Imu] 1 publisher\n" in published
    assert " * /odom [nav_msgs/msg/Odometry] 1 publisher\n" in published
    assert want in subscribed


def test_info_verbose(sim_env: dict[str, str]) -> None:
    result = until(
        lambda: quadsim("topic", "info", "/odom", "-v", env=sim_env), lambda r: "Publisher count: 1" in r.stdout
    )
    assert result.code == 0, result.stderr
    out = result.stdout
    assert out.startswith("Type: nav_msgs/msg/Odometry\n\nPublisher count: 1\n\n")
    for line in (
        "Node name: sim_node",
        "Node namespace: /",
        "Endpoint type: PUBLISHER",
        "  Reliability: RELIABLE",
        "  Durability: TRANSIENT_LOCAL",
        "  Liveliness: AUTOMATIC",
    ):
        assert line in out.splitlines()
    assert re.search(r"^GID: [0-9a-f]{2}(\.[0-9a-f]{2})+$", out, re.MULTILINE)
    assert "Subscription count: " in out
    short = quadsim("topic", "info", "command/motor_speed", env=sim_env)
    assert short.stdout.splitlines()[0] == "Type: sensor_msgs/msg/JointState"
    assert "Subscription count: 1" in short.stdout


def test_echo_once_prints_an_odometry(sim_env: dict[str, str]) -> None:
    result = quadsim("topic", "echo", "/odom", "--once", "--timeout", "30", env=sim_env)
    assert result.code == 0, result.stderr
    text, rest = result.stdout.split("---\n")
    assert rest == ""
    data = yaml.safe_load(text)
    assert list(data) == ["header", "child_frame_id", "pose", "twist"]
    assert data["header"]["frame_id"] == "odom"
    assert data["child_frame_id"] == "base_link"
    assert len(data["pose"]["covariance"]) == 36
    assert data["pose"]["pose"]["position"]["z"] > 0.5  # started at 1 m, hovering speed


def test_echo_field_csv_no_arr_with_type(sim_env: dict[str, str]) -> None:
    field = quadsim(
        "topic", "echo", "odom", "nav_msgs/msg/Odometry", "--once", "--field", "header.frame_id", env=sim_env
    )
    assert field.stdout == "odom\n---\n", field.stderr
    csv = quadsim("topic", "echo", "/clock", "--once", "--csv", env=sim_env)
    assert re.fullmatch(r"\d+,\d+\n", csv.stdout), csv.stdout + csv.stderr
    no_arr = quadsim("topic", "echo", "/imu/data_raw", "--once", "--no-arr", env=sim_env)
    assert "orientation_covariance: '<array type: double[9]>'" in no_arr.stdout
    assert "frame_id: imu_link" in no_arr.stdout


def test_hz_reports_the_sensor_rate(sim_env: dict[str, str]) -> None:
    # 2000 messages (4 s), timed on ROS time (following /clock): on wall time a free-running
    # simulator that fell behind on a loaded machine catches up in a burst, and the window's
    # rate measures the machine, not the publisher (measured once: 539.7 Hz under load).
    result = quadsim(
        "topic", "hz", "/imu/data_raw", "--window", "2000", "--count", "2000", "--use-sim-time", env=sim_env
    )
    assert result.code == 0, result.stderr
    reports = re.findall(
        r"average rate: (\d+\.\d{3})\n\tmin: \d+\.\d{3}s max: \d+\.\d{3}s std dev: \d+\.\d{5}s window: (\d+)",
        result.stdout,
    )
    assert reports, result.stdout
    rate, window = float(reports[-1][0]), int(reports[-1][1])
    print(f"topic hz /imu/data_raw: {rate:.3f} Hz over {window} messages")
    assert window == 2000
    assert abs(rate - 500.0) <= 0.05 * 500.0


def test_hz_on_sim_time(sim_env: dict[str, str]) -> None:
    result = quadsim("topic", "hz", "/imu/data_raw", "--use-sim-time", "--count", "1000", env=sim_env)
    assert result.code == 0, result.stderr
    rate = float(re.findall(r"average rate: (\d+\.\d+)", result.stdout)[-1])
    assert rate > 0  # on sim time the rate is 500 per sim second; jitter of /clock vs data makes it coarse


def test_pub_reaches_a_subscriber(sim_env: dict[str, str], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("ROS_DOMAIN_ID", sim_env["ROS_DOMAIN_ID"])
    got: list[JointState] = []

    class Listener(Node):
        def __init__(self, context: Context) -> None:
            super().__init__("test_cli_listener", context=context)
            self.create_subscription(JointState, contract.MOTOR_COMMAND.name, got.append, contract.RELIABLE)

    ros = RosHarness()
    try:
        ros.add(Listener)
        result = quadsim(
            "topic",
            "pub",
            "command/motor_speed",
            "sensor_msgs/msg/JointState",
            "{velocity: [400.0, 400.0, 400.0, 400.0]}",
            "--once",
            "-w",
            "2",  # the simulator and our listener
            env=sim_env,
        )
        assert result.code == 0, result.stderr
        lines = result.stdout.splitlines()
        assert lines[0] == "Waiting for at least 2 matching subscription(s)..."
        assert lines[1] == "publisher: beginning loop"
        assert lines[2].startswith("publishing #1: sensor_msgs.msg.JointState(header=std_msgs.msg.Header(")
        assert "velocity=[400.0, 400.0, 400.0, 400.0]" in lines[2]
        wait_for(lambda: bool(got), timeout=30, what="the published command")
        assert list(got[0].velocity) == [400.0] * 4
    finally:
        ros.close()


def camera_frame() -> Image:
    """A 320x240 rgb8 frame as the simulator's camera publishes it: 230400 bytes of data."""
    msg = Image(height=240, width=320, encoding="rgb8", step=960)
    msg.header.frame_id = contract.CAMERA_FRAME
    msg.data = bytes(i % 251 for i in range(240 * 960))
    return msg


def test_echo_truncates_a_camera_image() -> None:
    """Echo cuts the image's data after 128 bytes by default, -l N after N, and -f prints it all."""
    frame = camera_frame()

    class Camera(Node):
        def __init__(self, context: Context) -> None:
            super().__init__("test_cli_camera", context=context)
            publisher = self.create_publisher(Image, contract.CAMERA_IMAGE.name, contract.CAMERA_PUBLISHED)
            publisher.publish(frame)  # transient local: a late echo still gets it

    ros = RosHarness()
    try:
        ros.add(Camera)
        result = quadsim("topic", "echo", contract.CAMERA_IMAGE.name, "--once", "--timeout", "30")
        assert result.code == 0, result.stderr
        text, rest = result.stdout.split("---\n")
        assert rest == "" and len(text) < 1500
        data = yaml.safe_load(text)
        assert (data["encoding"], data["width"], data["height"]) == ("rgb8", 320, 240)
        assert data["data"] == [*frame.data[:128], "..."]
        short = quadsim("topic", "echo", "camera/image_raw", "sensor_msgs/msg/Image", "--once", "-l", "4", "--csv")
        assert short.stdout == f"0,0,{contract.CAMERA_FRAME[:4]}...,240,320,rgb8,0,960,0,1,2,3,...\n", short.stderr
        full = quadsim("topic", "echo", "camera/image_raw", "--once", "--field", "data", "--csv", "-f")
        assert full.stdout.rstrip("\n").split(",") == [str(b) for b in frame.data], full.stderr
    finally:
        ros.close()


# --- bad input: one clear line on stderr, non-zero exit, no traceback ----------------------------


def one_line_error(result: Result, match: str) -> None:
    assert result.code != 0
    assert "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert re.search(match, result.stderr), result.stderr


def test_unknown_topic() -> None:
    one_line_error(quadsim("topic", "echo", "/no_such_topic", "--timeout", "1"), r"topic /no_such_topic not found")
    one_line_error(quadsim("topic", "hz", "/no_such_topic", "--timeout", "1"), r"topic /no_such_topic not found")
    one_line_error(quadsim("topic", "info", "/no_such_topic", "--timeout", "1"), r"Unknown topic '/no_such_topic'")


def test_unknown_type_and_bad_values() -> None:
    one_line_error(quadsim("topic", "echo", "/t", "sensor_msgs/msg/Nope", "--once"), r"unknown message type")
    one_line_error(quadsim("topic", "pub", "/t", "sensor_msgs/msg/JointState", "{velocity: [1.0"), r"not valid YAML")
    one_line_error(
        quadsim("topic", "pub", "/t", "sensor_msgs/msg/JointState", "{velocity: [abc]}"),
        r"velocity\[0\]: expected a number \(double\)",
    )


def test_pub_gives_up_without_subscribers() -> None:
    one_line_error(
        quadsim("topic", "pub", "/nobody", "std_msgs/msg/String", "{data: x}", "--once", "--max-wait-time-secs", "1"),
        r"timed out after 1 s waiting for 1 subscription",
    )
