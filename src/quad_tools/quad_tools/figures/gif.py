"""What every animated GIF of ``quadsim render`` shares: its frame times in sim time, and writing the file."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from PIL import Image

from quad_tools.errors import CliError

GIF_COLOURS = 256  # a GIF frame's palette holds 256 colours at most


def frame_times(t0: float, t1: float, fps: float, speed: float) -> np.ndarray:
    """Sim times of the frames: one every speed/fps sim seconds, from t0 through t1 inclusive."""
    if fps <= 0:
        raise CliError(f"--fps must be positive, got {fps:g}")
    if speed <= 0:
        raise CliError(f"--speed must be positive, got {speed:g}")
    step = speed / fps
    count = int(np.floor((t1 - t0) / step + 1e-9)) + 1
    return t0 + step * np.arange(count)


def frame_ms(fps: float) -> int:
    """The delay of one frame: GIF delays are in 10 ms units, and browsers clamp anything below 20 ms."""
    return max(20, round(1000.0 / fps))


def palette_frame(rgb: np.ndarray, colours: int = GIF_COLOURS) -> Image.Image:
    """An (H, W, 3) uint8 picture as a GIF frame: an adaptive palette of its own keeps its colours right."""
    return Image.fromarray(rgb).quantize(colors=colours, method=Image.Quantize.FASTOCTREE)


def save_gif(frames: Sequence[Image.Image], path: Path, durations_ms: int | Sequence[int]) -> None:
    """Write the frames as a looping GIF; ``durations_ms`` for every frame, or one per frame."""
    if not frames:
        raise CliError(f"cannot write {path}: no frames to write")
    duration = durations_ms if isinstance(durations_ms, int) else list(durations_ms)
    try:
        frames[0].save(path, save_all=True, append_images=frames[1:], duration=duration, loop=0, optimize=False)
    except OSError as exc:
        raise CliError(f"cannot write {path}: {exc.strerror or exc}") from None
