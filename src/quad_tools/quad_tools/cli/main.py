"""Entry point of ``quadsim``: parse, dispatch to a verb, map errors to exit codes."""

from __future__ import annotations

import argparse
import os
import signal
import sys
from collections.abc import Callable, Sequence

from quad_msgs_bridge.errors import BridgeError
from quad_msgs_bridge.runtime import localhost_default
from quad_tools.errors import CliError

from .verbs import VERBS, add_verbs

Main = Callable[[argparse.Namespace], int]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="quadsim", description="ROS 2 quadrotor controller test bench")
    add_verbs(parser.add_subparsers(dest="verb", metavar="VERB", required=True), VERBS)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    localhost_default()
    func: Main = args.func
    try:
        return func(args)
    except CliError as exc:
        print(f"quadsim {args.verb}: error: {exc}", file=sys.stderr)
        return exc.code
    except BridgeError as exc:
        print(f"quadsim {args.verb}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        # The reader of our output is gone (quadsim eval ... | head): stop quietly, as a Unix tool
        # does on SIGPIPE, and keep Python from complaining again when it flushes stdout at exit.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE


if __name__ == "__main__":
    raise SystemExit(main())
