from __future__ import annotations

import argparse
import socket
from pathlib import Path

import pytest

from quad_tools.cli.view import add_arguments, find_bag
from quad_tools.errors import CliError
from quad_tools.flight.options import add_arguments as fly_arguments
from quad_tools.netports import LOOPBACK
from quad_tools.view.server import check_ports, page_url


def _parser(add: object) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(exit_on_error=False)
    add(parser)  # type: ignore[operator]
    return parser


def test_fly_takes_the_view_and_its_ports() -> None:
    args = _parser(fly_arguments).parse_args(["--view", "--web-port", "9100", "--grpc-port", "9101"])
    assert (args.view, args.web_port, args.grpc_port, args.view_linger) == (True, 9100, 9101, None)
    plain = _parser(fly_arguments).parse_args([])
    assert (plain.view, plain.web_port, plain.grpc_port) == (False, 9090, 9876)


def test_a_port_out_of_range_is_one_line_before_anything_starts() -> None:
    # Not the parser's: its error would print fly's whole usage above it.
    assert _parser(add_arguments).parse_args(["run", "--web-port", "70000"]).web_port == 70000
    with pytest.raises(
        CliError, match=r"^--web-port \(the live view's page\): port 70000 is out of range \[1, 65535\]$"
    ):
        check_ports(70000, 9876)
    with pytest.raises(argparse.ArgumentError, match="'x' is not a port number"):
        _parser(add_arguments).parse_args(["run", "--web-port", "x"])


def test_one_port_for_both_servers_is_refused() -> None:
    with pytest.raises(CliError, match="both asked for port 9100"):
        check_ports(9100, 9100)


def test_a_taken_port_is_refused_before_anything_starts() -> None:
    with socket.socket() as taken:
        taken.bind((LOOPBACK, 0))
        taken.listen(1)
        port = taken.getsockname()[1]
        with pytest.raises(CliError, match=f"--grpc-port .*port {port} on 127.0.0.1 is in use"):
            check_ports(port + 1 if port < 65535 else port - 1, port)


def test_the_page_url_points_the_viewer_at_the_grpc_server() -> None:
    assert (
        page_url("127.0.0.1", 9090, 9876) == "http://127.0.0.1:9090/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A9876%2Fproxy"
    )


def test_a_run_without_a_bag_is_named(tmp_path: Path) -> None:
    with pytest.raises(CliError, match="no such run directory"):
        find_bag(tmp_path / "missing")
    with pytest.raises(CliError, match="holds no bag"):
        find_bag(tmp_path)
    (tmp_path / "bag").mkdir()
    (tmp_path / "bag" / "metadata.yaml").write_text("")
    assert find_bag(tmp_path) == tmp_path / "bag"
    assert find_bag(tmp_path / "bag") == tmp_path / "bag"
