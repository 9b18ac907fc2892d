"""``quadsim export RUN --format tum|euroc``: a run's ground truth and sensors in the files localisation tools read.

The formats are in quad_tools/export/tum.py and euroc.py, and docs/localisation.md.
"""

from __future__ import annotations

import argparse
import enum
from pathlib import Path

from quad_tools.bag.bagdata import topic_name
from quad_tools.bag.bagfile import bag_dir
from quad_tools.errors import CliError
from quad_tools.export.euroc import export_euroc
from quad_tools.export.run_sensors import run_sensors
from quad_tools.export.tum import export_tum

HELP = "export a run's ground truth (TUM) or its camera, IMU and ground truth (EuRoC mav0/) for localisation tools"


class Format(enum.Enum):
    TUM = "tum"
    EUROC = "euroc"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("run", metavar="RUN", help="a run directory (quadsim fly --out) or its bag directory")
    parser.add_argument(
        "--format", required=True, choices=[f.value for f in Format], help="tum: trajectories; euroc: mav0/"
    )
    parser.add_argument("-o", "--out", metavar="DIR", help="where the files go (default: RUN/export/<format>)")
    parser.add_argument("--namespace", default="", metavar="NS", help="vehicle namespace, e.g. quad0")
    parser.add_argument(
        "--estimate",
        action="append",
        default=[],
        metavar="TOPIC",
        help="tum: also export this estimate topic (PoseStamped, PoseWithCovarianceStamped or Odometry); repeatable",
    )
    parser.add_argument(
        "--sensors", metavar="NAME|PATH", help="euroc: the run's sensor suite, when RUN has no params.yaml to name it"
    )


def main(args: argparse.Namespace) -> int:
    fmt = Format(args.format)
    bag = bag_dir(Path(args.run))
    run = bag.resolve().parent
    out = Path(args.out) if args.out else run / "export" / fmt.value
    if fmt is Format.EUROC and args.estimate:
        raise CliError("--estimate is for --format tum; EuRoC has no place for an estimate")
    if fmt is Format.TUM and args.sensors:
        raise CliError("--sensors is for --format euroc")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CliError(f"cannot create {out}: {exc.strerror}") from None
    if fmt is Format.TUM:
        estimates = [topic_name(args.namespace, t) for t in args.estimate]
        for path in export_tum(bag, out, namespace=args.namespace, estimates=estimates):
            print(path)
        return 0
    result = export_euroc(
        bag, out, run_sensors(bag, sensors=args.sensors, namespace=args.namespace), namespace=args.namespace
    )
    for warning in result.warnings:
        print(f"warning: {warning}")
    print(f"{result.root}: {result.frames} camera frames, {result.imu_samples} IMU samples, {result.states} states")
    return 0
