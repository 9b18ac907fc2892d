"""``quadsim render DIR --topic T``: the frames of a camera topic as an animated GIF, in sim time.

GIF frame k stands for sim time t0 + k * speed / fps (gif.frame_times, as for the flight's GIF)
and shows the newest camera frame stamped at or before it. A banner above the picture states the
frame's stamp and the topic and, for depth, the colour scale with its range (camera_view.py).
When the GIF runs faster than the camera, one camera frame stands for several GIF frames: it is
written once with their delays added up, so the GIF plays at the same pace and holds every
camera frame it shows once. Everything is drawn with Pillow: 181 frames of 320x240 take 0.7 s here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import matplotlib
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from quad_tools.bag.bagdata import hold
from quad_tools.bag.images import ImageFrame, image_stamps, read_images
from quad_tools.errors import CliError

from .camera_view import NO_DEPTH, NO_DEPTH_LABEL, DepthScale, auto_depth_scale, depth_rgb, frame_rgb
from .gif import frame_ms, frame_times, palette_frame, save_gif

FONT_PX = 11
LINE_PX = 15  # one banner line
MIN_WIDTH = 320  # the banner's text needs this much; a narrower picture is centred under it
BAR_PX = (80, 9)  # the depth scale's colour bar
BACKGROUND, INK = (255, 255, 255), (0, 0, 0)

Font = ImageFont.FreeTypeFont | ImageFont.ImageFont


@dataclass(frozen=True)
class Clip:
    """The camera frames a GIF shows, read from the bag: load_clip, then write_clip."""

    topic: str
    frames: list[ImageFrame]  # distinct camera frames, in order of stamp
    repeats: list[int]  # how many GIF frame times each stands for
    topic_frames: int  # camera frames on the topic
    size: tuple[int, int]  # the frames' (width, height)
    scale: DepthScale | None  # the depth range to draw, for a depth topic

    @property
    def times(self) -> int:
        """GIF frame times: the frames and the repeats merged into them."""
        return sum(self.repeats)


def gif_name(topic: str) -> str:
    """``/quad0/camera/image_raw -> quad0_camera_image_raw.gif``."""
    return topic.strip("/").replace("/", "_") + ".gif"


def runs(indices: np.ndarray) -> list[tuple[int, int]]:
    """Consecutive repeats merged: ``[0, 0, 1, 2, 2, 2] -> [(0, 2), (1, 1), (2, 3)]``."""
    out: list[tuple[int, int]] = []
    for idx in indices.tolist():
        if out and out[-1][0] == idx:
            out[-1] = (idx, out[-1][1] + 1)
        else:
            out.append((idx, 1))
    return out


@cache
def font() -> Font:
    """DejaVu Sans Mono, which matplotlib ships; Pillow's own font where it is missing."""
    path = Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSansMono.ttf"
    try:
        return ImageFont.truetype(str(path), FONT_PX)
    except OSError:
        return ImageFont.load_default(FONT_PX)


class Canvas:
    """A frame of the GIF: the banner (its fixed parts drawn once) over the picture."""

    def __init__(self, topic: str, width: int, height: int, scale: DepthScale | None) -> None:
        self.topic = topic
        self.banner = LINE_PX * (2 if scale is not None else 1) + 4
        self.size = (max(width, MIN_WIDTH), self.banner + height)
        self.origin = ((self.size[0] - width) // 2, self.banner)
        self.base = Image.new("RGB", self.size, BACKGROUND)
        if scale is not None:
            self._scale_line(ImageDraw.Draw(self.base), scale)

    def _scale_line(self, draw: ImageDraw.ImageDraw, scale: DepthScale) -> None:
        y = 2 + LINE_PX
        x = 4
        draw.text((x, y), f"{scale.near:.2f} m", fill=INK, font=font())
        x += int(draw.textlength(f"{scale.near:.2f} m ", font=font()))
        bar_w, bar_h = BAR_PX
        ramp = depth_rgb(np.linspace(scale.near, scale.far, bar_w, dtype=np.float32)[None, :], scale)
        self.base.paste(Image.fromarray(np.repeat(ramp, bar_h, axis=0)), (x, y + 3))
        x += bar_w + 4
        draw.text((x, y), f"{scale.far:.2f} m", fill=INK, font=font())
        x += int(draw.textlength(f"{scale.far:.2f} m  ", font=font()))
        draw.rectangle((x, y + 3, x + bar_h, y + 3 + bar_h), fill=NO_DEPTH)
        draw.text((x + bar_h + 4, y), NO_DEPTH_LABEL, fill=INK, font=font())

    def draw(self, frame: ImageFrame, rgb: np.ndarray) -> Image.Image:
        image = self.base.copy()
        image.paste(Image.fromarray(rgb), self.origin)
        ImageDraw.Draw(image).text((4, 2), f"t = {frame.t:7.3f} s  {self.topic}", fill=INK, font=font())
        return palette_frame(np.asarray(image))


def _check_size(frames: list[ImageFrame], topic: str) -> tuple[int, int]:
    width, height = frames[0].width, frames[0].height
    for frame in frames:
        if (frame.width, frame.height) != (width, height):
            raise CliError(
                f"{topic}: the frames change size, from {width}x{height} to {frame.width}x{frame.height} "
                f"at {frame.t:.3f} s; a GIF needs one size"
            )
    return width, height


def load_clip(
    bag: Path,
    topic: str,
    *,
    fps: float = 20.0,
    speed: float = 1.0,
    depth_range: DepthScale | None = None,
    progress: Callable[[str], None] = print,
) -> Clip:
    """The frames of the image topic ``topic`` (a full name) a GIF at ``fps`` and ``speed`` shows.

    A depth topic gets ``depth_range``, or a range fitted to the frames shown. CliError for a
    missing or malformed topic, frames that change size, or a depth range for a topic without depth.
    """
    stamps = image_stamps(bag, topic)
    progress(f"read {bag}: {len(stamps)} frames on {topic}, {(stamps[-1] - stamps[0]) * 1e-9:.3f} s of sim time")
    offsets = frame_times(0.0, float(stamps[-1] - stamps[0]) * 1e-9, fps, speed)
    # The newest camera frame at or before each GIF frame's time, as its index into stamps.
    times = stamps[0] + np.round(offsets * 1e9).astype(np.int64)
    picked = runs(hold(times, stamps, np.arange(len(stamps))))
    by_stamp = {f.stamp_ns: f for f in read_images(bag, topic, {int(stamps[i]) for i, _ in picked})}
    frames = [by_stamp[int(stamps[i])] for i, _ in picked]
    size = _check_size(frames, topic)
    has_depth = any(f.is_depth for f in frames)
    if depth_range is not None and not has_depth:
        raise CliError(f"--depth-range is for a depth topic (32FC1); {topic} is {frames[0].encoding}")
    scale = (depth_range or auto_depth_scale(frames)) if has_depth else None
    if scale is not None:
        progress(f"depth drawn over {scale.label}; grey: {NO_DEPTH_LABEL}")
    return Clip(topic, frames, [count for _, count in picked], len(stamps), size, scale)


def write_clip(
    clip: Clip, path: Path, *, fps: float = 20.0, progress: Callable[[str], None] = print
) -> tuple[int, int]:
    """Write the clip as an animated GIF at ``path``; returns the GIF's (width, height)."""
    canvas = Canvas(clip.topic, *clip.size, clip.scale)
    images: list[Image.Image] = []
    every = max(1, len(clip.frames) // 10)  # about ten progress lines, whatever the length
    for i, frame in enumerate(clip.frames, start=1):
        images.append(canvas.draw(frame, frame_rgb(frame, clip.scale)))
        if i % every == 0 or i == len(clip.frames):
            progress(f"frame {i}/{len(clip.frames)}  (t = {frame.t:.2f} s)")
    save_gif(images, path, [count * frame_ms(fps) for count in clip.repeats])
    return canvas.size
