"""The textures of a world's scenery as 8-bit RGB arrays: one source for every renderer.

PyBullet's TinyRenderer reads them as PNG files (pybullet_scenery.py writes them); the ray
caster (quad_sim.sensors.raycast) samples the arrays themselves. Row 0 is the top of the
image, as in the PNG. No PyBullet here, so the ray caster needs none.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np

from .scenery import TAG_CELLS, TAG_PRINTED_CELLS, CheckerboardGround, Colour

# The landing pad's pattern, as seen from above with the pad's x axis to the right and its y
# axis up: 1 is black. A white quiet zone, a black border and 4 x 4 cells inside, like an
# ArUco marker, but the cells are ours (no dictionary): chosen with no rotational symmetry,
# so that the pad's heading can be read from the image.
PAD_PATTERN = np.array(
    [
        [0, 0, 0, 0, 0, 0, 0, 0],
        [0, 1, 1, 1, 1, 1, 1, 0],
        [0, 1, 1, 1, 0, 1, 1, 0],
        [0, 1, 0, 1, 1, 0, 1, 0],
        [0, 1, 1, 0, 0, 0, 1, 0],
        [0, 1, 1, 1, 0, 1, 1, 0],
        [0, 1, 1, 1, 1, 1, 1, 0],
        [0, 0, 0, 0, 0, 0, 0, 0],
    ],
    dtype=np.uint8,
)
# Texels per checkerboard square and per pattern cell. TinyRenderer samples the nearest texel,
# so edges stay sharp at any count; EGL filters linearly, and more texels keep its edges thin.
_SQUARE_TEXELS = 32
_CELL_TEXELS = 16
# Texels per tag cell: 12 give a 120-texel texture, above the pixels a 320x240 camera gives a
# tag at any distance the detector can read (a 0.5 m tag fills 120 of them at 0.4 m).
TAG_CELL_TEXELS = 12


# Where the faces other than the printed one sample their texture (u = v = margin): the middle
# of the quiet zone's corner cell, which is white.
PAD_SIDE_UV = 0.5 / PAD_PATTERN.shape[0]
TAG_SIDE_UV = 0.5 / TAG_PRINTED_CELLS


def write_png(path: Path, rgb: np.ndarray) -> None:
    """An 8-bit RGB PNG of the (H, W, 3) uint8 array, row 0 at the top."""
    height, width, _ = rgb.shape
    raw = b"".join(b"\x00" + row.tobytes() for row in np.ascontiguousarray(rgb, dtype=np.uint8))

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)  # 8 bits, RGB, no interlace
    path.write_bytes(
        b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")
    )


def _rgb8(colour: Colour) -> np.ndarray:
    return np.array([round(255 * c) for c in colour], dtype=np.uint8)


def checker_tile(ground: CheckerboardGround) -> np.ndarray:
    """The texture that repeats: 2 x 2 squares, as seen from above (x right, y up, row 0 at +y)."""
    n = _SQUARE_TEXELS
    tile = np.empty((2 * n, 2 * n, 3), dtype=np.uint8)
    first, second = _rgb8(ground.colours[0]), _rgb8(ground.colours[1])
    tile[:, :] = second
    tile[n:, :n] = first  # lower left: x and y in [0, s)
    tile[:n, n:] = first  # upper right: both in [s, 2 s)
    return tile


def pad_texture() -> np.ndarray:
    cells = np.where(PAD_PATTERN[:, :, None] == 1, 0, 255).astype(np.uint8)
    return np.repeat(np.repeat(np.repeat(cells, 3, axis=2), _CELL_TEXELS, axis=0), _CELL_TEXELS, axis=1)


def tag_texture(tag_id: int) -> np.ndarray:
    """The printed tag as (H, W, 3) uint8 RGB, row 0 at the marker's top: OpenCV's 36h11 marker
    ``tag_id`` with its one-cell black border, in a one-cell white quiet zone."""
    import cv2  # here: only a world with tags needs OpenCV

    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
    marker = cv2.aruco.generateImageMarker(dictionary, tag_id, TAG_CELLS * TAG_CELL_TEXELS, borderBits=1)
    margin = (TAG_PRINTED_CELLS - TAG_CELLS) // 2 * TAG_CELL_TEXELS
    grey = np.pad(marker, margin, constant_values=255)
    return np.repeat(grey[:, :, None], 3, axis=2)
