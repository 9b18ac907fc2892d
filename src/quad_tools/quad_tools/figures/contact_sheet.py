"""``quadsim plot``'s camera contact sheet: a few colour frames spread over the flight, depth below each.

Written only when the bag has the vehicle's colour camera topic (``camera/image_raw``); a bag
without a camera gets nothing and no line of output. The frames are the newest at or before
FRAMES times evenly spread from the first frame to the last, each titled with its stamp. When
the bag also has ``camera/depth/image_raw``, the depth frame of the same moment (the newest at
or before the colour frame's stamp) is drawn below it in false colour (camera_view.py), over a
range fitted to the frames shown and stated on the colour bar. Only the frames shown are
converted (images.py reads the others' headers alone), so a long flight costs little memory.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from quad_tools.bag.bagdata import hold, topic_name
from quad_tools.bag.images import COLOUR, DEPTH, ImageFrame, image_stamps, image_topics, read_images
from quad_tools.errors import CliError

from .camera_view import DEPTH_MAP, NO_DEPTH_LABEL, DepthScale, auto_depth_scale, frame_rgb
from .paper import new_figure, paper_style, save

SHEET = "camera_contact_sheet.png"
FRAMES = 6
COLUMNS = 3
WIDTH_IN = 9.0
TITLE_IN = 0.3  # the height of a frame's title


def spread(stamps: np.ndarray, count: int = FRAMES) -> np.ndarray:
    """Indices of up to ``count`` frames evenly spread over ``stamps`` (ascending), first and last included."""
    targets = np.linspace(stamps[0], stamps[-1], min(count, len(stamps))).round().astype(np.int64)
    return np.unique(hold(targets, stamps, np.arange(len(stamps))))


def figure_contact_sheet(
    colour: Sequence[ImageFrame], depth: Sequence[ImageFrame] | None, title: str
) -> tuple[Figure, DepthScale | None]:
    """Colour frames in rows of COLUMNS, each with its depth frame (if any) in the row below."""
    scale = auto_depth_scale(depth) if depth and any(f.is_depth for f in depth) else None
    pairs = 2 if depth else 1
    rows = math.ceil(len(colour) / COLUMNS)
    aspect = colour[0].height / colour[0].width
    with paper_style():
        fig = new_figure(WIDTH_IN, rows * pairs * (WIDTH_IN / COLUMNS * aspect + TITLE_IN) + 0.8)
        axes = fig.subplots(rows * pairs, COLUMNS, squeeze=False)
        for ax in axes.ravel():
            ax.set_axis_off()
        depth_axes: list[Axes] = []
        for i, frame in enumerate(colour):
            row, col = divmod(i, COLUMNS)
            ax = axes[row * pairs, col]
            ax.imshow(frame_rgb(frame), interpolation="nearest")
            ax.set_title(f"t = {frame.t:.3f} s")
            if depth:
                ax = axes[row * pairs + 1, col]
                ax.imshow(frame_rgb(depth[i], scale), interpolation="nearest")
                ax.set_title(f"depth, t = {depth[i].t:.3f} s")
                depth_axes.append(ax)
        if scale is not None:
            mappable = ScalarMappable(Normalize(scale.near, scale.far), colormaps[DEPTH_MAP])
            bar = fig.colorbar(mappable, ax=depth_axes, location="bottom", shrink=0.5, aspect=40)
            bar.set_label(f"depth (m), {scale.label}; grey: {NO_DEPTH_LABEL}")
        fig.suptitle(title, fontsize=10)
    return fig, scale


def _depth_frames(bag: Path, topic: str, stamps: np.ndarray) -> list[ImageFrame]:
    """The depth frame for each colour stamp: the newest at or before it."""
    depth_stamps = image_stamps(bag, topic)
    chosen = hold(stamps, depth_stamps, depth_stamps)
    by_stamp = {f.stamp_ns: f for f in read_images(bag, topic, chosen.tolist())}
    return [by_stamp[int(s)] for s in chosen]


def write_contact_sheet(
    bag: Path, namespace: str, out: Path, *, progress: Callable[[str], None] = print
) -> Path | None:
    """Write SHEET into ``out`` if the bag has the colour camera of ``namespace``; None (and no line) if not.

    A camera topic that cannot be read is a line saying why, as for the other figures, and no
    sheet; a depth topic that cannot be read leaves the depth out, with a line.
    """
    colour_topic, depth_topic = topic_name(namespace, COLOUR), topic_name(namespace, DEPTH)
    topics = image_topics(bag)
    if colour_topic not in topics:
        return None
    path = out / SHEET
    with_depth = depth_topic in topics
    progress(f"[camera] contact sheet of {colour_topic}{' and ' + depth_topic if with_depth else ''} -> {path}")
    try:
        stamps = image_stamps(bag, colour_topic)
        colour = read_images(bag, colour_topic, stamps[spread(stamps)].tolist())
    except CliError as exc:
        progress(f"      skipped: {exc}")
        return None
    depth = None
    if with_depth:
        try:
            depth = _depth_frames(bag, depth_topic, np.array([f.stamp_ns for f in colour], dtype=np.int64))
        except CliError as exc:
            progress(f"      depth left out: {exc}")
    title = f"{colour_topic}" + (f" and {depth_topic}" if depth else "") + f": {len(colour)} frames"
    fig, _ = figure_contact_sheet(colour, depth, title)
    return save(fig, path)
