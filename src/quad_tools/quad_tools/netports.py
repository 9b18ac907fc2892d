"""TCP ports the viewers serve on: parsed and checked before anything starts.

The live view (Rerun) and the Foxglove bridge each listen on a port of their own. A port out of
range or already taken is refused with one line while nothing is running yet, rather than a
traceback from a server thread halfway through a flight. Loopback only unless a user asks:
the rest of the project keeps DDS on 127.0.0.1 too.
"""

from __future__ import annotations

import argparse
import errno
import socket
from collections.abc import Sequence

from quad_tools.errors import CliError

LOOPBACK = "127.0.0.1"
MIN_PORT, MAX_PORT = 1, 65535


def port_number(text: str) -> int:
    """argparse ``type=``: a whole number. Its range is check_free's to refuse, in one line of the
    verb's own (argparse would print the whole usage of ``fly`` above its error)."""
    try:
        return int(text, 10)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text[:40]!r} is not a port number") from None


def check_free(port: int, what: str, *, host: str = LOOPBACK) -> None:
    """Raise CliError naming ``what`` when ``port`` cannot be listened on at ``host``.

    A test bind, closed at once: the server binds it again moments later. SO_REUSEADDR as the
    servers set it, so a port in TIME_WAIT after an earlier run is not refused.
    """
    if not MIN_PORT <= port <= MAX_PORT:
        raise CliError(f"{what}: port {port} is out of range [{MIN_PORT}, {MAX_PORT}]")
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind((host, port))
            sock.listen(1)
        except OSError as exc:
            reason = "is in use" if exc.errno == errno.EADDRINUSE else f"cannot be listened on ({exc.strerror})"
            raise CliError(f"{what}: port {port} on {host} {reason}; choose another") from None


def check_distinct(ports: Sequence[tuple[str, int]]) -> None:
    """Two servers of one run on one port: refused with both names."""
    seen: dict[int, str] = {}
    for what, port in ports:
        if port in seen:
            raise CliError(f"{what} and {seen[port]} both asked for port {port}; give them different ports")
        seen[port] = what


def free_port(host: str = LOOPBACK) -> int:
    """A port the OS says is free now (tests, and a gRPC port nobody chose)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind((host, 0))
        return int(sock.getsockname()[1])
