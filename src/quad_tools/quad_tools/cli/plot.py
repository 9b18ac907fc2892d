"""``quadsim plot DIR``: from a bag, the paper's Fig. 7 and Fig. 8 and the filter against ground truth
(and a contact sheet of the camera, if it has one, and a mission's path and position error, if it
has a reference); from a sweep or tune directory, the campaign's figures (quad_tools/figures/campaign.py).
A run directory (``quadsim fly --out DIR``) stands for its bag, DIR/bag."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from quad_tools.bag.bagdata import output_dir, read_flight
from quad_tools.bag.bagfile import bag_dir
from quad_tools.errors import CliError
from quad_tools.figures.campaign import campaign_kind, write_campaign_figures
from quad_tools.figures.contact_sheet import write_contact_sheet
from quad_tools.figures.paper import write_figures
from quad_tools.figures.tracking import write_tracking_figures

HELP = (
    "plot a bag or a run directory (the paper's Fig. 7 and Fig. 8, the filter against ground truth, "
    "the camera's contact sheet, a mission's path and position error), "
    "or a sweep or tune directory (figures against the gains, heat maps, the tuning history)"
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "dir",
        metavar="DIR",
        help="a rosbag2 directory (metadata.yaml and an .mcap file), a run directory (its bag/ in it), "
        "or a sweep (results.csv) or tune (trials.csv) directory",
    )
    parser.add_argument(
        "-o",
        "--out",
        metavar="OUTDIR",
        help="where the PNGs go (default: beside a bag directory; inside a sweep or tune directory)",
    )
    parser.add_argument("--namespace", default="", metavar="NS", help="vehicle namespace of a bag, e.g. quad0")


def main(args: argparse.Namespace) -> int:
    directory = Path(args.dir)
    if campaign_kind(directory) is not None:
        if args.namespace:
            raise CliError(f"--namespace is for a bag; {directory} is a sweep or tune directory")
        written = write_campaign_figures(directory, output_dir(directory, args.out or str(directory)))
    else:
        bag = bag_dir(directory)
        data = read_flight(bag, args.namespace)
        out = output_dir(bag, args.out)
        print(f"read {bag}: {len(data.odom.t)} odometry steps, {data.duration:.3f} s of sim time")
        written = write_figures(data, out)
        sheet = write_contact_sheet(bag, args.namespace, out)
        if sheet is not None:
            written.append(sheet)
        written += write_tracking_figures(data, out, settle_time=settle_time(bag, args.namespace))
    for path in written:
        print(path)
    return 0 if written else 1


def settle_time(bag: Path, namespace: str = "") -> float | None:
    """The run's ``tracking_from_s`` from summary.json beside the bag (a vehicle's own under ``vehicles``), if any.

    It is not in the bag; a bag without its run directory, a summary without the key (an attitude
    flight) or a summary that cannot be read gives None: the error figure then marks no settle time.
    """
    try:
        summary = json.loads((bag.resolve().parent / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(summary, dict):
        return None
    vehicles = summary.get("vehicles")
    ns = namespace.strip("/")
    if ns and isinstance(vehicles, dict) and isinstance(vehicles.get(ns), dict):
        summary = vehicles[ns]
    value = summary.get("tracking_from_s")
    return float(value) if isinstance(value, int | float) and not isinstance(value, bool) else None
