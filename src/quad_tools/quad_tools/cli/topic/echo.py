"""``quadsim topic echo TOPIC [TYPE]``: messages as YAML separated by ``---``, like ros2 topic echo."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from quad_tools import msgyaml
from quad_tools.errors import CliError

from ..nodehelper import CliNode, cli_node, message_type, type_name
from .qos import add_qos_arguments, reader_qos

DEFAULT_TRUNCATE_LENGTH = 128  # as ros2 topic echo


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("topic_name", help="name of the ROS topic to listen to (e.g. '/chatter')")
    parser.add_argument(
        "message_type", nargs="?", help="type of the ROS message (e.g. 'std_msgs/msg/String'); default: discovered"
    )
    parser.add_argument("--once", action="store_true", help="print the first message received and then exit")
    parser.add_argument("--field", metavar="F", help="echo a selected field of the message ('a.b.c')")
    parser.add_argument("--csv", action="store_true", help="output all recursive fields separated by commas")
    parser.add_argument(
        "--full-length",
        "-f",
        action="store_true",
        help="output all elements for arrays, bytes, and string with a length > '--truncate-length'; by default "
        "they are truncated after '--truncate-length' elements with '...'",
    )
    parser.add_argument(
        "--truncate-length",
        "-l",
        type=int,
        default=DEFAULT_TRUNCATE_LENGTH,
        metavar="N",
        help=f"the length to truncate arrays, bytes, and string to (default: {DEFAULT_TRUNCATE_LENGTH})",
    )
    parser.add_argument("--no-arr", action="store_true", help="don't print array fields of messages")
    parser.add_argument("--flow-style", action="store_true", help="print collections in flow style (YAML only)")
    parser.add_argument(
        "--timeout",
        type=float,
        default=None,
        metavar="S",
        help="give up if the topic has not appeared after this many seconds (default: wait)",
    )
    add_qos_arguments(parser, depth=5)


def wait_for_type(cli: CliNode, topic: str, timeout: float | None) -> str:
    """The topic's type once discovery shows it; warn (as ros2 does) when it is not there at once."""
    first = 2.0 if timeout is None else min(2.0, timeout)
    try:
        return cli.wait_for_topic(topic, timeout=first)
    except CliError:
        if timeout is not None and timeout <= first:
            raise
    print(f"WARNING: topic [{topic}] does not appear to be published yet", file=sys.stderr, flush=True)
    return cli.wait_for_topic(topic, timeout=float("inf") if timeout is None else timeout - first)


def publishers_seen(cli: CliNode, topic: str, timeout: float) -> None:
    """Give discovery a moment to show the publishers, so the QoS can match them."""
    cli.spin_until(lambda: cli.node.count_publishers(topic) > 0, timeout=timeout)


def truncate_length(args: argparse.Namespace) -> int | None:
    """What msgyaml cuts to: None with --full-length; a negative --truncate-length is refused."""
    if args.truncate_length < 0:
        raise CliError(f"--truncate-length must be >= 0, got {args.truncate_length}")
    return None if args.full_length else int(args.truncate_length)


def main(args: argparse.Namespace) -> int:
    if args.csv and args.flow_style:
        raise CliError("--csv and --flow-style exclude each other")
    cut = truncate_length(args)
    given: Any = message_type(args.message_type) if args.message_type else None
    if given is not None and args.field:
        msgyaml.select_field(given(), args.field)  # a bad --field fails before any ROS set-up
    with cli_node("_quadsim_echo") as cli:
        topic = cli.node.resolve_topic_name(args.topic_name)
        if given is None:
            msg_type = message_type(wait_for_type(cli, topic, args.timeout))
            if args.field:
                msgyaml.select_field(msg_type(), args.field)
        else:
            msg_type = given
            publishers_seen(cli, topic, 1.0 if args.timeout is None else min(1.0, args.timeout))
            offered = cli.topic_types().get(topic, [])
            if offered and type_name(msg_type) not in offered:
                print(
                    f"WARNING: {topic} is published as {', '.join(offered)}, not {type_name(msg_type)}",
                    file=sys.stderr,
                )
        qos = reader_qos(cli.node, topic, args)
        received = 0

        def on_message(msg: Any) -> None:
            nonlocal received
            if args.once and received:
                return  # a second message can already be queued in this spin
            received += 1
            value, slot = msgyaml.select_field(msg, args.field) if args.field else (msg, None)
            text = msgyaml.render_value(
                value, slot, no_arr=args.no_arr, csv=args.csv, flow_style=args.flow_style, truncate_length=cut
            )
            sys.stdout.write(text + ("\n" if args.csv else "\n---\n"))
            sys.stdout.flush()

        cli.node.create_subscription(msg_type, topic, on_message, qos)
        cli.spin_until(lambda: args.once and received > 0)
    return 0
