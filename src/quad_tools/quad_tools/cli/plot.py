"""``quadsim plot DIR``: from a bag, the paper's Fig. 7 and Fig. 8 and the filter against ground truth
(and a contact sheet of the camera, if it has one); from a sweep or tune directory, the campaign's
figures (quad_tools/figures/campaign.py)."""

from __future__ import annotations

import argparse
from pathlib import Path

from quad_tools.bag.bagdata import output_dir, read_flight
from quad_tools.errors import CliError
from quad_tools.figures.campaign import campaign_kind, write_campaign_figures
from quad_tools.figures.contact_sheet import write_contact_sheet
from quad_tools.figures.paper import write_figures

HELP = (
    "plot a bag (the paper's Fig. 7 and Fig. 8, the filter against ground truth, the camera's contact sheet), "
    "or a sweep or tune directory (figures against the gains, heat maps, the tuning history)"
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "dir",
        metavar="DIR",
        help="a rosbag2 directory (metadata.yaml and an .mcap file), "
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
        data = read_flight(directory, args.namespace)
        out = output_dir(directory, args.out)
        print(f"read {directory}: {len(data.odom.t)} odometry steps, {data.duration:.3f} s of sim time")
        written = write_figures(data, out)
        sheet = write_contact_sheet(directory, args.namespace, out)
        if sheet is not None:
            written.append(sheet)
    for path in written:
        print(path)
    return 0 if written else 1
