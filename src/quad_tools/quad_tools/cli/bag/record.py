"""``quadsim bag record [-a | TOPIC ...] [-o DIR] [--use-sim-time]``: what ``ros2 bag record`` does.

Records until Ctrl-C or SIGTERM, then closes the bag properly (MCAP summary
with Statistics, metadata.yaml), so ``ros2 bag info`` and our tools can read it.
"""

from __future__ import annotations

import argparse
import signal
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType

from quad_tools.errors import CliError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("topics", nargs="*", metavar="TOPIC", help="topics to record")
    parser.add_argument("-a", "--all", action="store_true", help="record every topic (except /rosout, ...)")
    parser.add_argument("-o", "--output", type=Path, metavar="DIR", help="bag directory (default rosbag2_<time>)")
    parser.add_argument(
        "--use-sim-time", action="store_true", help="stamp messages with the newest /clock, not wall time"
    )
    parser.add_argument(
        "--compress", action="store_true", help="zstd-compress the MCAP chunks (camera bags shrink several times)"
    )
    parser.add_argument("-x", "--exclude", nargs="+", default=[], metavar="TOPIC", help="topics not to record with -a")


def default_output(now: float | None = None) -> Path:
    """``rosbag2_YYYY_MM_DD-HH_MM_SS`` in the local time zone, as ros2 bag record names it."""
    return Path(time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S", time.localtime(now)))


@contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM and SIGINT both raise KeyboardInterrupt, so the bag is closed, not cut off.

    SIGINT is set explicitly too: a shell starts background jobs with SIGINT
    ignored, and Python keeps it so, which would make ``kill -INT`` do nothing.
    """

    def handler(signum: int, frame: FrameType | None) -> None:
        raise KeyboardInterrupt

    previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGTERM, signal.SIGINT)}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


def close_shielded(close: Callable[[], None]) -> None:
    """``close()`` with SIGINT and SIGTERM ignored: a second Ctrl-C while a bag or a server is
    closing would cut it off half done."""
    previous = {s: signal.signal(s, signal.SIG_IGN) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        close()
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


DRAIN_QUIET = 0.3  # s without a new message: nothing more is waiting
DRAIN_MAX = 5.0  # s at most, however much keeps coming


def drain(
    spin_once: Callable[[float], None],
    count: Callable[[], int],
    *,
    ok: Callable[[], bool] = lambda: True,
    clock: Callable[[], float] = time.monotonic,
) -> None:
    """Spin until no message has come for DRAIN_QUIET s (at most DRAIN_MAX s)."""
    start = last = clock()
    seen = count()
    while ok() and clock() - last < DRAIN_QUIET and clock() - start < DRAIN_MAX:
        spin_once(0.05)
        if count() != seen:
            seen, last = count(), clock()


def main(args: argparse.Namespace) -> int:
    if args.all == bool(args.topics):
        raise CliError("give either -a/--all or at least one TOPIC")
    out: Path = args.output if args.output is not None else default_output()
    if out.exists():
        raise CliError(f"output directory {out} exists already; choose another with -o")
    if not out.parent.is_dir():
        raise CliError(f"cannot create {out}: {out.parent} is not a directory")

    from quad_tools.bag.recorder import DEFAULT_EXCLUDE, LogTime, Recorder

    from ..nodehelper import cli_node

    with sigterm_as_interrupt(), cli_node("quadsim_bag_record", use_sim_time=args.use_sim_time) as cli:
        recorder = Recorder(
            cli.node,
            out,
            topics=None if args.all else args.topics,
            exclude=(*DEFAULT_EXCLUDE, *args.exclude),
            log_time=LogTime.SIM if args.use_sim_time else LogTime.RECEIPT,
            compress=args.compress,
        )
        try:
            print(f"Recording to '{out}'. Press Ctrl-C to stop.", file=sys.stderr, flush=True)
            while cli.context.ok():
                cli.spin_once(0.1)
        except KeyboardInterrupt:
            # DDS acknowledges what reached this process's readers, not what the bag holds: take
            # what is waiting before closing (measured: with a CPU-bound process beside, a Ctrl-C
            # right after the writers' acknowledgements left 149 of 200 messages out). A second
            # Ctrl-C leaves at once.
            try:
                # cli.spin_once would raise again for the Ctrl-C already taken: the executor's own.
                drain(
                    lambda t: cli.executor.spin_once(timeout_sec=t), lambda: recorder.message_count, ok=cli.context.ok
                )
            except KeyboardInterrupt:
                pass
        finally:
            close_shielded(recorder.close)  # until the summary and metadata.yaml are on disk
        total = recorder.message_count
        print(f"Recorded {total} messages on {len(recorder.counts)} topics to '{out}'", file=sys.stderr, flush=True)
    return 0
