"""Argument parsing of topic/node/param verbs, and the errors caught before any ROS set-up. No rclpy, no process."""

from __future__ import annotations

import subprocess

import pytest
import rclpy

from quad_tools.cli.main import build_parser, main
from quad_tools.cli.node import list as node_list
from quad_tools.cli.param import common as param_module
from quad_tools.cli.param import dump as param_dump
from quad_tools.cli.param import get as param_get
from quad_tools.cli.param import list as param_list
from quad_tools.cli.param import set as param_set
from quad_tools.cli.topic import echo, hz, info, pub
from quad_tools.cli.topic import list as list_verb
from quad_tools.errors import CliError


@pytest.fixture
def no_ros(monkeypatch: pytest.MonkeyPatch) -> None:
    def forbidden(*args: object, **kwargs: object) -> None:
        raise AssertionError("must fail before rclpy or a process starts")

    monkeypatch.setattr(rclpy, "init", forbidden)
    monkeypatch.setattr(subprocess, "Popen", forbidden)


def parse(*argv: str) -> object:
    return build_parser().parse_args(list(argv))


def test_topic_list() -> None:
    args = parse("topic", "list")
    assert args.func is list_verb.main
    assert (args.show_types, args.count_topics, args.verbose, args.include_hidden_topics) == (False,) * 4
    args = parse("topic", "list", "-t", "-v", "-c", "--include-hidden-topics", "--spin-time", "1")
    assert (args.show_types, args.count_topics, args.verbose, args.include_hidden_topics, args.spin_time) == (
        True,
        True,
        True,
        True,
        1.0,
    )


def test_topic_info() -> None:
    args = parse("topic", "info", "/odom")
    assert (args.func, args.topic_name, args.verbose, args.timeout) == (info.main, "/odom", False, 3.0)
    assert parse("topic", "info", "odom", "-v", "--timeout", "0.5").verbose


def test_topic_echo() -> None:
    args = parse("topic", "echo", "/odom")
    assert args.func is echo.main
    assert (args.message_type, args.once, args.field, args.csv, args.no_arr, args.timeout) == (
        None,
        False,
        None,
        False,
        False,
        None,
    )
    assert (args.qos_reliability, args.qos_durability, args.qos_depth, args.qos_default_depth) == (None, None, None, 5)
    assert (args.truncate_length, args.full_length) == (128, False)  # ros2 topic echo's defaults
    assert echo.truncate_length(args) == 128
    args = parse(
        "topic",
        "echo",
        "/odom",
        "nav_msgs/msg/Odometry",
        "--once",
        "--field",
        "pose.pose",
        "--csv",
        "--no-arr",
        "--qos-reliability",
        "best_effort",
        "--qos-durability",
        "transient_local",
        "--qos-depth",
        "7",
        "--timeout",
        "2",
    )
    assert (args.message_type, args.once, args.field, args.csv, args.no_arr) == (
        "nav_msgs/msg/Odometry",
        True,
        "pose.pose",
        True,
        True,
    )
    assert (args.qos_reliability, args.qos_durability, args.qos_depth, args.timeout) == (
        "best_effort",
        "transient_local",
        7,
        2.0,
    )


def test_topic_echo_truncation() -> None:
    args = parse("topic", "echo", "camera/image_raw", "-l", "16")
    assert (args.truncate_length, args.full_length, echo.truncate_length(args)) == (16, False, 16)
    args = parse("topic", "echo", "camera/image_raw", "--truncate-length", "0", "--full-length")
    assert (args.truncate_length, args.full_length, echo.truncate_length(args)) == (0, True, None)
    args = parse("topic", "echo", "camera/image_raw", "-f", "--no-arr", "--csv")
    assert (args.full_length, args.no_arr, args.csv, echo.truncate_length(args)) == (True, True, True, None)
    assert parse("topic", "echo", "/t", "--truncate-length=5").truncate_length == 5
    for argv in (["-l", "-1"], ["--truncate-length=-3"], ["-f", "-l", "-2"]):
        with pytest.raises(CliError, match=r"--truncate-length must be >= 0, got -\d") as exc:
            echo.truncate_length(parse("topic", "echo", "/t", *argv))
        assert exc.value.code == 2


@pytest.mark.parametrize(
    "argv",
    [
        ["topic", "echo"],
        ["topic", "echo", "/odom", "--qos-reliability", "sometimes"],
        ["topic", "echo", "/odom", "--qos-durability", "forever"],
        ["topic", "echo", "/odom", "--qos-depth", "x"],
        ["topic", "echo", "/odom", "--truncate-length", "x"],
        ["topic", "echo", "/odom", "-l", "1.5"],
        ["topic", "echo", "/odom", "-l"],
        ["topic", "hz"],
        ["topic", "hz", "/imu/data_raw", "--wall-time", "--use-sim-time"],
        ["topic", "hz", "/imu/data_raw", "--qos-durability", "volatile"],  # hz is always volatile
        ["topic", "pub", "/t"],
        ["topic", "pub", "/t", "std_msgs/msg/String", "{}", "--once", "--times", "3"],
        ["topic", "info"],
        ["topic", "frobnicate"],
        ["node"],
        ["node", "list", "--bogus"],
        ["param", "get", "/sim_node"],
        ["param", "set", "/sim_node", "x"],
        ["param", "dump"],
    ],
)
def test_bad_command_lines_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        parse(*argv)
    assert exc.value.code == 2
    assert "usage:" in capsys.readouterr().err


def test_topic_hz() -> None:
    args = parse("topic", "hz", "/imu/data_raw")
    assert args.func is hz.main
    assert (args.window, args.wall_time, args.use_sim_time, args.count, args.duration, args.timeout) == (
        10000,
        False,
        False,
        None,
        None,
        None,
    )
    args = parse("topic", "hz", "/imu/data_raw", "-w", "500", "--use-sim-time", "--count", "600", "--duration", "9")
    assert (args.window, args.use_sim_time, args.count, args.duration) == (500, True, 600, 9.0)
    assert parse("topic", "hz", "/x", "--wall-time").wall_time


def test_hz_statistics() -> None:
    assert hz.statistics([1.0]) is None
    rate, low, high, std, window = hz.statistics([0.0, 0.002, 0.004, 0.006, 0.008])  # type: ignore[misc]
    assert (round(rate, 6), round(low, 9), round(high, 9), round(std, 9), window) == (500.0, 0.002, 0.002, 0.0, 5)
    assert hz.format_report((500.0, 0.002, 0.0021, 0.00001, 5)) == (
        "average rate: 500.000\n\tmin: 0.002s max: 0.002s std dev: 0.00001s window: 5"
    )


def test_topic_pub() -> None:
    args = parse("topic", "pub", "/t", "std_msgs/msg/String")
    assert args.func is pub.main
    assert (args.values, args.rate, args.print, args.once, args.times, args.wait_matching_subscriptions) == (
        "{}",
        1.0,
        1,
        False,
        None,
        None,
    )
    assert (args.keep_alive, args.max_wait_time_secs, args.qos_default_depth) == (0.1, None, 10)
    args = parse(
        "topic",
        "pub",
        "command/motor_speed",
        "sensor_msgs/msg/JointState",
        "{velocity: [400.0, 400.0, 400.0, 400.0]}",
        "-r",
        "50",
        "-t",
        "3",
        "-w",
        "2",
        "--qos-reliability",
        "reliable",
        "--max-wait-time-secs",
        "4",
    )
    assert (args.values, args.rate, args.times, args.wait_matching_subscriptions, args.max_wait_time_secs) == (
        "{velocity: [400.0, 400.0, 400.0, 400.0]}",
        50.0,
        3,
        2,
        4.0,
    )
    assert parse("topic", "pub", "/t", "std_msgs/msg/String", "--once").once
    assert parse("topic", "pub", "/t", "std_msgs/msg/String", "-1").once


def test_node_and_param() -> None:
    args = parse("node", "list")
    assert (args.func, args.all, args.count_nodes) == (node_list.main, False, False)
    args = parse("node", "list", "-a", "-c")
    assert (args.all, args.count_nodes) == (True, True)
    args = parse("param", "list", "/sim_node", "--param-type", "--filter", "rate$")
    assert (args.func, args.node_name, args.param_type, args.filter) == (
        param_list.main,
        "/sim_node",
        True,
        "rate$",
    )
    args = parse("param", "get", "sim_node", "sensor_rate", "--hide-type", "--timeout", "2")
    assert (args.func, args.parameter_name, args.hide_type, args.timeout) == (
        param_get.main,
        "sensor_rate",
        True,
        2.0,
    )
    args = parse("param", "set", "/sim_node", "real_time_factor", "2.0")
    assert (args.func, args.parameter_name, args.value) == (param_set.main, "real_time_factor", "2.0")
    assert parse("param", "dump", "/sim_node").func is param_dump.main


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["topic", "pub", "/t", "std_msgs/msg/String", "{data: [1"], "not valid YAML"),
        (["topic", "pub", "/t", "std_msgs/msg/String", "{dta: x}"], "has no field 'dta'"),
        (["topic", "pub", "/t", "std_msgs/msg/Strin", "{}"], "unknown message type std_msgs/msg/Strin"),
        (["topic", "pub", "/t", "no_such_pkg/msg/X", "{}"], "unknown message package 'no_such_pkg'"),
        (["topic", "pub", "/t", "not a type", "{}"], "is not a message type name"),
        (["topic", "pub", "/t", "std_msgs/msg/String", "--rate", "0"], "--rate must be > 0"),
        (["topic", "echo", "/t", "std_msgs/msg/Nope"], "unknown message type std_msgs/msg/Nope"),
        (["topic", "echo", "/t", "std_msgs/msg/String", "--field", "dat"], "has no field 'dat'"),
        (["topic", "echo", "/t", "--csv", "--flow-style"], "exclude each other"),
        (["topic", "echo", "/t", "-l", "-1"], "--truncate-length must be >= 0, got -1"),
        (["topic", "echo", "/t", "sensor_msgs/msg/Image", "--truncate-length=-5", "-f"], "must be >= 0, got -5"),
        (["topic", "hz", "/t", "--window", "1"], "--window must be >= 2"),
        (["param", "set", "/sim_node", "x", "[1.0,"], "is not valid YAML"),
        (["param", "set", "/sim_node", "x", "{a: 1}"], "is dict"),
        (["param", "set", "/sim_node", "x", "[1, 2.0]"], "elements of one type"),
        (["param", "set", "/sim_node", "x", ""], "is empty"),
        (["param", "list", "/sim_node", "--filter", "("], "not a regular expression"),
    ],
)
def test_errors_before_ros(no_ros: None, argv: list[str], match: str, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(argv)
    err = capsys.readouterr().err
    assert code != 0
    assert len(err.strip().splitlines()) == 1 and match in err and "Traceback" not in err


@pytest.mark.parametrize(
    ("text", "kind", "value"),
    [
        ("true", "bool_value", True),
        ("3", "integer_value", 3),
        ("2.0", "double_value", 2.0),
        ("pybullet", "string_value", "pybullet"),
        ("'1.5'", "string_value", "1.5"),
        ("[0.0, 0.0, 1.0]", "double_array_value", [0.0, 0.0, 1.0]),
        ("[1, 2]", "integer_array_value", [1, 2]),
        ("[true, false]", "bool_array_value", [True, False]),
        ("[a, b]", "string_array_value", ["a", "b"]),
    ],
)
def test_param_values(text: str, kind: str, value: object) -> None:
    parsed = param_module.from_text(text)
    assert param_module.KINDS[parsed.type][1] == kind
    assert param_module.to_python(parsed) == value


def test_param_nesting() -> None:
    assert param_module.nest({"a.b": 1, "a.c": 2, "d": 3}) == {"a": {"b": 1, "c": 2}, "d": 3}
    with pytest.raises(CliError):
        param_module.from_text("null")
