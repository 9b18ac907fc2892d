"""``quadsim view RUN``: a run that fly wrote (or its bag) replayed into the live view, served until Ctrl-C.

RUN/view.rrd is written when absent (the Rerun viewer opens it later: ``rerun RUN/view.rrd``).
"""

from __future__ import annotations

import argparse
import time
import uuid
from pathlib import Path

from quad_tools.errors import CliError
from quad_tools.flight.interrupt import CtrlC
from quad_tools.netports import LOOPBACK, port_number
from quad_tools.view.plan import GRPC_PORT, WEB_PORT

HELP = "replay a run's bag into the live 3D view (Rerun) in the browser, until Ctrl-C"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("run", type=Path, metavar="RUN", help="a run directory that fly wrote (RUN/bag), or a bag")
    parser.add_argument("--web-port", type=port_number, default=WEB_PORT, help=f"the page's port (default {WEB_PORT})")
    parser.add_argument(
        "--grpc-port", type=port_number, default=GRPC_PORT, help=f"the recording's gRPC port (default {GRPC_PORT})"
    )
    parser.add_argument(
        "--linger",
        type=float,
        default=None,
        metavar="S",
        help="serve S wall s, then exit (default: until Ctrl-C)",
    )


def find_bag(run: Path) -> Path:
    """RUN/bag, or RUN itself when it is a bag; one line naming RUN otherwise."""
    from quad_tools.bag.bagfile import bag_dir

    if not run.exists():
        raise CliError(f"{run}: no such run directory")
    bag = bag_dir(run)
    if (bag / "metadata.yaml").is_file():
        return bag
    raise CliError(f"{run}: holds no bag (neither {run / 'bag'}/metadata.yaml nor {run}/metadata.yaml)")


def main(args: argparse.Namespace) -> int:
    import rerun as rr

    from quad_msgs_bridge.paths import default_vehicle
    from quad_msgs_bridge.vehicle import load_vehicle
    from quad_tools.view.log import FlightLog
    from quad_tools.view.replay import bag_namespaces, replay
    from quad_tools.view.server import check_ports, page_url, serve_recording

    bag = find_bag(args.run)
    check_ports(args.web_port, args.grpc_port)
    rrd = bag.parent / "view.rrd"
    rec = rr.RecordingStream("quadsim", recording_id=uuid.uuid4())
    rec.set_log_time_enabled(False)
    rec.set_log_tick_enabled(False)
    web = serve_recording(
        rec, None if rrd.exists() else rrd, host=LOOPBACK, web_port=args.web_port, grpc_port=args.grpc_port
    )
    try:
        log = FlightLog(rec, bag_namespaces(bag), load_vehicle(default_vehicle()), frame_wait=True)
        fed = replay(bag, log)
        log.close()
        rec.flush()
        print(f"{fed} messages of {bag} in the view", flush=True)
        print(f"live view: {page_url(LOOPBACK, args.web_port, args.grpc_port)} (Ctrl-C to stop)", flush=True)
        with CtrlC() as ctrl_c:
            deadline = None if args.linger is None else time.monotonic() + args.linger
            while not ctrl_c.requested and (deadline is None or time.monotonic() < deadline):
                time.sleep(0.1)
    finally:
        rec.disconnect()
        web.stop()
    return 0
