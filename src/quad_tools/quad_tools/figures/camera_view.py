"""A camera frame as an RGB picture: colour as recorded, mono as grey, depth in false colour.

Depth (REP-118, metres) is mapped linearly onto a colour map over a range ``DepthScale`` states:
nearer than its near end draws as the near colour, farther than its far end as the far colour.
A pixel with no depth (+inf: nothing within the camera's range; NaN: invalid) is drawn in one
fixed colour outside the map, so "nothing there" never reads as "far away". The camera GIF and
the contact sheet share this, so a depth frame looks the same in both.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np
from matplotlib import colormaps

from quad_tools.bag.images import ImageFrame
from quad_tools.errors import CliError

DEPTH_MAP = "viridis"  # near dark blue, far yellow; perceptually uniform
NO_DEPTH = (128, 128, 128)  # grey: not in viridis, so a missing return stands out
NO_DEPTH_LABEL = "no depth (+inf)"
AUTO_PERCENTILES = (2.0, 98.0)  # an automatic range ignores the outermost few pixels
SAMPLE_STRIDE = 4  # an automatic range looks at every 4th pixel of every 4th row


@dataclass(frozen=True)
class DepthScale:
    """Depths from ``near`` to ``far`` metres span the colour map."""

    near: float
    far: float

    @property
    def label(self) -> str:
        return f"{self.near:.2f} - {self.far:.2f} m"


def depth_scale(near: float, far: float) -> DepthScale:
    """A range the user gave (``--depth-range NEAR FAR``); CliError unless 0 <= NEAR < FAR, both finite."""
    if not (math.isfinite(near) and math.isfinite(far) and 0.0 <= near < far):
        raise CliError(f"--depth-range NEAR FAR needs 0 <= NEAR < FAR in metres, got {near:g} {far:g}")
    return DepthScale(float(near), float(far))


def auto_depth_scale(frames: Sequence[ImageFrame]) -> DepthScale:
    """A range that fits the finite depths of ``frames`` (AUTO_PERCENTILES of them, sampled)."""
    samples = [f.pixels[::SAMPLE_STRIDE, ::SAMPLE_STRIDE].ravel() for f in frames if f.is_depth]
    values = np.concatenate(samples) if samples else np.zeros(0, dtype=np.float32)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return DepthScale(0.0, 1.0)  # nothing within range anywhere: every pixel is NO_DEPTH anyway
    near, far = (float(v) for v in np.percentile(values, AUTO_PERCENTILES))
    if far - near < 1e-3:  # a flat wall: give the one depth some room
        near, far = max(0.0, near - 0.5), near + 0.5
    return DepthScale(near, far)


@cache
def _lut() -> np.ndarray:
    """(256, 3) uint8: the colour map sampled evenly from near to far."""
    rgba = colormaps[DEPTH_MAP](np.linspace(0.0, 1.0, 256))
    lut: np.ndarray = np.round(rgba[:, :3] * 255).astype(np.uint8)
    return lut


def depth_rgb(depth: np.ndarray, scale: DepthScale) -> np.ndarray:
    """(H, W) metres -> (H, W, 3) uint8 false colour; +inf and NaN in NO_DEPTH, -inf (too close) as near."""
    values = np.asarray(depth, dtype=np.float32)
    missing = np.isnan(values) | np.isposinf(values)
    index = (values - np.float32(scale.near)) * np.float32(255.0 / (scale.far - scale.near))
    np.clip(index, 0.0, 255.0, out=index)  # -inf (nearer than the camera sees) lands on the near colour
    index[missing] = 0.0
    rgb = np.take(_lut(), (index + 0.5).astype(np.uint8), axis=0)  # 4x faster than _lut()[...]
    rgb[missing] = NO_DEPTH
    return rgb


def frame_rgb(frame: ImageFrame, scale: DepthScale | None = None) -> np.ndarray:
    """Any frame as (H, W, 3) uint8 RGB; a depth frame needs its ``scale``."""
    if frame.is_depth:
        if scale is None:
            raise ValueError("a depth frame needs a DepthScale")
        return depth_rgb(frame.pixels, scale)
    if frame.pixels.ndim == 2:  # mono8
        return np.repeat(frame.pixels[:, :, None], 3, axis=2)
    return frame.pixels
