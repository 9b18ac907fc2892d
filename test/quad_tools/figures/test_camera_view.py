"""camera_view: colour as recorded, mono as grey, depth in false colour over a stated range, no depth in grey."""

from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib import colormaps

from quad_tools.bag.images import ImageFrame
from quad_tools.errors import CliError
from quad_tools.figures.camera_view import (
    DEPTH_MAP,
    NO_DEPTH,
    DepthScale,
    auto_depth_scale,
    depth_rgb,
    depth_scale,
    frame_rgb,
)


def _rgb_of(unit: float) -> list[int]:
    """The colour map at ``unit`` in [0, 1], as uint8, the way depth_rgb samples it."""
    rgba = colormaps[DEPTH_MAP](round(unit * 255) / 255)
    return [round(c * 255) for c in rgba[:3]]


def _depth_frame(pixels: np.ndarray) -> ImageFrame:
    return ImageFrame(0, pixels.shape[1], pixels.shape[0], "32FC1", pixels.astype(np.float32))


def test_colour_and_mono() -> None:
    rgb = np.random.default_rng(0).integers(0, 256, (4, 6, 3), dtype=np.uint8)
    np.testing.assert_array_equal(frame_rgb(ImageFrame(0, 6, 4, "rgb8", rgb)), rgb)
    grey = rgb[..., 0].copy()
    out = frame_rgb(ImageFrame(0, 6, 4, "mono8", grey))
    assert out.shape == (4, 6, 3) and out.dtype == np.uint8
    for channel in range(3):
        np.testing.assert_array_equal(out[..., channel], grey)


def test_depth_false_colour_over_the_range() -> None:
    scale = DepthScale(1.0, 3.0)
    depth = np.array([[1.0, 2.0, 3.0, 0.2, 9.0, np.inf, np.nan, -np.inf]], dtype=np.float32)
    out = depth_rgb(depth, scale)
    assert out.shape == (1, 8, 3) and out.dtype == np.uint8
    assert out[0, 0].tolist() == _rgb_of(0.0)  # near
    assert out[0, 1].tolist() == _rgb_of(0.5)
    assert out[0, 2].tolist() == _rgb_of(1.0)  # far
    assert out[0, 3].tolist() == _rgb_of(0.0)  # nearer than the range: the near colour
    assert out[0, 4].tolist() == _rgb_of(1.0)  # farther than the range: the far colour
    assert out[0, 5].tolist() == list(NO_DEPTH)  # +inf: nothing within range
    assert out[0, 6].tolist() == list(NO_DEPTH)  # NaN: invalid
    assert out[0, 7].tolist() == _rgb_of(0.0)  # -inf: too close
    assert list(NO_DEPTH) not in [_rgb_of(u / 255) for u in range(256)]  # grey is outside the map
    np.testing.assert_array_equal(frame_rgb(_depth_frame(depth), scale), out)


def test_a_depth_frame_needs_a_scale() -> None:
    with pytest.raises(ValueError, match="a depth frame needs a DepthScale"):
        frame_rgb(_depth_frame(np.ones((2, 2))))


def test_depth_scale_from_the_command_line() -> None:
    assert depth_scale(0.0, 12.5) == DepthScale(0.0, 12.5)
    assert depth_scale(0.5, 12.0).label == "0.50 - 12.00 m"


@pytest.mark.parametrize("near, far", [(2.0, 1.0), (1.0, 1.0), (-1.0, 5.0), (math.nan, 5.0), (0.0, math.inf)])
def test_bad_depth_ranges(near: float, far: float) -> None:
    with pytest.raises(CliError, match=r"^--depth-range NEAR FAR needs 0 <= NEAR < FAR in metres, got "):
        depth_scale(near, far)


def test_auto_depth_scale_fits_the_finite_depths() -> None:
    ramp = np.linspace(1.0, 11.0, 101 * 4 * 4, dtype=np.float32).reshape(4 * 101, 4)
    ramp[0] = np.inf
    scale = auto_depth_scale([_depth_frame(ramp)])
    finite = ramp[::4, ::4][np.isfinite(ramp[::4, ::4])]
    assert scale.near == pytest.approx(float(np.percentile(finite, 2)))
    assert scale.far == pytest.approx(float(np.percentile(finite, 98)))
    assert 1.0 < scale.near < 1.5 and 10.5 < scale.far < 11.0


def test_auto_depth_scale_edge_cases() -> None:
    assert auto_depth_scale([_depth_frame(np.full((4, 4), np.inf))]) == DepthScale(0.0, 1.0)
    assert auto_depth_scale([]) == DepthScale(0.0, 1.0)
    assert auto_depth_scale([_depth_frame(np.full((8, 8), 2.0))]) == DepthScale(1.5, 2.5)  # a flat wall
    near_wall = auto_depth_scale([_depth_frame(np.full((8, 8), 0.25))])  # float32 0.25 is exact
    assert near_wall == DepthScale(0.0, 0.75)  # the range never goes below 0 m
    colour = ImageFrame(0, 4, 4, "rgb8", np.zeros((4, 4, 3), np.uint8))
    assert auto_depth_scale([colour]) == DepthScale(0.0, 1.0)  # colour frames have no depth
