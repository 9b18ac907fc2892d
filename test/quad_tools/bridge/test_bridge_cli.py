"""``quadsim bridge`` parsing and bad ports, without ROS: a bad port is one line and exit 2 before rclpy starts."""

from __future__ import annotations

import re
import socket
from collections.abc import Iterator

import pytest
import rclpy

from quad_tools.cli import bridge, nodehelper
from quad_tools.cli.main import build_parser, main
from quad_tools.errors import CliError


@pytest.fixture
def no_ros(monkeypatch: pytest.MonkeyPatch) -> None:
    def forbidden(*args: object, **kwargs: object) -> None:
        raise AssertionError("must not start rclpy before the port is checked")

    monkeypatch.setattr(rclpy, "init", forbidden)
    monkeypatch.setattr(nodehelper, "cli_node", forbidden)


@pytest.fixture
def taken() -> Iterator[int]:
    """A port something listens on, on loopback."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        sock.listen(1)
        yield int(sock.getsockname()[1])


def test_defaults() -> None:
    args = build_parser().parse_args(["bridge"])
    assert args.func is bridge.main
    assert (args.port, args.host, args.topics) == (8765, "127.0.0.1", [])


def test_port_host_and_topics() -> None:
    args = build_parser().parse_args(["bridge", "--port", "9001", "--host", "0.0.0.0", "/odom", "imu/data"])
    assert (args.port, args.host, args.topics) == (9001, "0.0.0.0", ["/odom", "imu/data"])


def test_a_port_that_is_no_number_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args(["bridge", "--port=http"])
    assert exc.value.code == 2
    assert "'http' is not a port number" in capsys.readouterr().err


@pytest.mark.usefixtures("no_ros")
@pytest.mark.parametrize("port", ["0", "65536", "-1"])
def test_a_port_out_of_range_is_one_line_and_exit_2(port: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bridge", "--port", port]) == 2
    err = capsys.readouterr().err
    assert re.fullmatch(rf"quadsim bridge: error: Foxglove bridge: port {port} is out of range \[1, 65535\]\n", err)


@pytest.mark.usefixtures("no_ros")
def test_a_port_in_use_is_refused_before_rclpy(taken: int) -> None:
    args = build_parser().parse_args(["bridge", "--port", str(taken)])
    with pytest.raises(CliError, match=rf"^Foxglove bridge: port {taken} on 127\.0\.0\.1 is in use; choose another$"):
        bridge.main(args)


@pytest.mark.usefixtures("no_ros")
def test_a_port_in_use_is_one_line_and_exit_2(taken: int, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bridge", "--port", str(taken)]) == 2
    err = capsys.readouterr().err
    assert re.fullmatch(
        rf"quadsim bridge: error: Foxglove bridge: port {taken} on 127\.0\.0\.1 is in use; choose another\n", err
    )


@pytest.mark.usefixtures("no_ros")
def test_an_address_not_of_this_machine_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    # 192.0.2.1 (TEST-NET-1) is no interface here: nothing can listen on it.
    assert main(["bridge", "--host", "192.0.2.1", "--port", "8765"]) == 2
    assert "Foxglove bridge: port 8765 on 192.0.2.1 cannot be listened on" in capsys.readouterr().err
