"""``quadsim bridge [--port PORT] [--host HOST] [TOPIC ...]``: what foxglove_bridge does, on foxglove-sdk.

Serves every topic of the graph (or the TOPICs given) to Foxglove or Lichtblick on a WebSocket
until Ctrl-C or SIGTERM. The port is checked before rclpy starts, so a bad one costs one line
and exit code 2, not a traceback from a server thread.
"""

from __future__ import annotations

import argparse
import sys

from quad_tools.bridge import DEFAULT_PORT, WHAT
from quad_tools.netports import LOOPBACK, check_free, port_number

HELP = "serve topics to Foxglove or Lichtblick over a WebSocket, like foxglove_bridge, until Ctrl-C"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "topics", nargs="*", metavar="TOPIC", help="topics to serve (default: every topic but /rosout, ...)"
    )
    parser.add_argument(
        "--port", type=port_number, default=DEFAULT_PORT, help=f"TCP port to listen on (default {DEFAULT_PORT})"
    )
    parser.add_argument(
        "--host",
        default=LOOPBACK,
        help=f"address to listen on (default {LOOPBACK}: this machine only; 0.0.0.0 opens it to the network)",
    )


def main(args: argparse.Namespace) -> int:
    check_free(args.port, WHAT, host=args.host)  # before rclpy: a taken port is one line

    from quad_tools.bridge.foxglove import FoxgloveBridge

    from .bag.record import close_shielded, sigterm_as_interrupt
    from .nodehelper import cli_node

    with sigterm_as_interrupt(), cli_node("quadsim_bridge") as cli:
        bridge = FoxgloveBridge(cli.node, port=args.port, host=args.host, topics=args.topics or None)
        try:
            print(f"Foxglove bridge on {bridge.url}. Press Ctrl-C to stop.", file=sys.stderr, flush=True)
            while cli.context.ok():
                cli.spin_once(0.1)
        except KeyboardInterrupt:
            pass
        finally:
            close_shielded(bridge.close)  # not a server left half stopped
        print(
            f"Served {bridge.message_count} messages on {len(bridge.counts)} topics",
            file=sys.stderr,
            flush=True,
        )
    return 0
