"""``quadsim render DIR``: an animated GIF of the flight, drawn from the bag's ground-truth odometry;
with ``--topic``, of a camera topic's recorded frames (quad_tools/figures/camera_gif.py)."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from quad_tools.bag.bagdata import output_dir, read_flight, topic_name
from quad_tools.bag.bagfile import bag_dir
from quad_tools.errors import CliError
from quad_tools.figures.camera_gif import gif_name, load_clip, write_clip
from quad_tools.figures.camera_view import depth_scale
from quad_tools.figures.flight_gif import GIF, render_gif
from quad_tools.figures.gif import frame_times

HELP = "render a bag's flight (ground-truth odometry) as an animated 3D GIF, or a camera topic's frames"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", metavar="DIR", help="rosbag2 directory (metadata.yaml and an .mcap file)")
    parser.add_argument("-o", "--out", metavar="OUTDIR", help="where the GIF goes (default: beside the bag directory)")
    parser.add_argument("--fps", type=float, default=20.0, metavar="N", help="GIF frames per second (default 20)")
    parser.add_argument(
        "--speed", type=float, default=1.0, metavar="X", help="sim seconds per GIF second (default 1: real time)"
    )
    parser.add_argument("--namespace", default="", metavar="NS", help="vehicle namespace, e.g. quad0 for /quad0/odom")
    parser.add_argument(
        "--topic",
        metavar="TOPIC",
        help="a sensor_msgs/msg/Image topic under --namespace, e.g. camera/image_raw or camera/depth/image_raw: "
        "its recorded frames go to <topic>.gif (slashes as _) instead of the flight",
    )
    parser.add_argument(
        "--depth-range",
        nargs=2,
        type=float,
        metavar=("NEAR", "FAR"),
        help="with a depth --topic: the metres the colour scale spans (default: fitted to the frames)",
    )


def main(args: argparse.Namespace) -> int:
    bag = bag_dir(Path(args.bag))  # the run directory fly prints, or a bag
    frame_times(0.0, 0.0, args.fps, args.speed)  # reject bad options before reading anything
    if args.topic is not None:
        return _render_topic(bag, args)
    if args.depth_range is not None:
        raise CliError("--depth-range is for a depth --topic (e.g. --topic camera/depth/image_raw)")
    data = read_flight(bag, args.namespace)
    out = output_dir(bag, args.out) / GIF
    print(f"read {bag}: {len(data.odom.t)} odometry steps, {data.duration:.3f} s of sim time")
    start = time.monotonic()
    count = render_gif(data, out, fps=args.fps, speed=args.speed)
    print(f"{count} frames in {time.monotonic() - start:.1f} s")
    print(out)
    return 0


def _render_topic(bag: Path, args: argparse.Namespace) -> int:
    if not args.topic.strip("/"):
        raise CliError("--topic needs a topic name, e.g. camera/image_raw")
    depth_range = depth_scale(*args.depth_range) if args.depth_range is not None else None
    topic = topic_name(args.namespace, args.topic)
    clip = load_clip(bag, topic, fps=args.fps, speed=args.speed, depth_range=depth_range)
    out = output_dir(bag, args.out) / gif_name(topic)
    start = time.monotonic()
    width, height = write_clip(clip, out, fps=args.fps)
    print(f"{len(clip.frames)} frames of {width}x{height} in {time.monotonic() - start:.1f} s")
    print(out)
    return 0
