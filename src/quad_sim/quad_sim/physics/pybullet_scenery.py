"""Builds a world file (scenery.py) into a PyBullet client: a textured ground and static bodies.

The simulator's collision plane at z = 0 stays what it is (pybullet_backend.open_world): the
checkerboard is a visual-only body lying on it, so nothing about contact changes. Each object
is a static body (mass 0) with a collision shape and a visual shape of the same geometry.
Textures and meshes are generated here (numpy, PNG and OBJ written by hand: no image library
needed) into a temporary directory that lives only while PyBullet reads them. A fiducial tag's
marker comes from OpenCV's own 36h11 dictionary (cv2.aruco.generateImageMarker), the one its
detector decodes, so the bits cannot drift from what a detector expects; it is made again for
each world (a few hundred microseconds), which needs no cache to go stale.
"""

from __future__ import annotations

import math
import struct
import tempfile
import zlib
from pathlib import Path

import numpy as np
import pybullet as p

from quad_msgs_bridge.rotations import euler_to_quaternion

from .scenery import (
    TAG_CELLS,
    TAG_PRINTED_CELLS,
    TAG_THICKNESS,
    Box,
    CheckerboardGround,
    Colour,
    LandingPad,
    Pole,
    SceneObject,
    Scenery,
    Tag,
)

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


def add_scenery(cid: int, scenery: Scenery) -> list[int]:
    """Add ``scenery`` to client ``cid``; the ids of the bodies added, in file order (the ground first).

    The empty world adds nothing (and calls no PyBullet function), so a world without scenery is
    the world the simulator always had.
    """
    if scenery.empty:
        return []
    bodies: list[int] = []
    with tempfile.TemporaryDirectory(prefix="quad_sim_world_") as tmp:
        folder = Path(tmp)
        if isinstance(scenery.ground, CheckerboardGround):
            bodies.append(_checkerboard(cid, scenery.ground, folder))
        for i, obj in enumerate(scenery.objects):
            bodies.append(_object(cid, obj, folder, i))
    return bodies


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


def _checkerboard(cid: int, ground: CheckerboardGround, folder: Path) -> int:
    _hide_plane_drawings(cid)
    half = 0.5 * ground.size
    tile = 2.0 * ground.square_size
    # Texture coordinates x / tile: both renderers repeat the texture (negative coordinates too),
    # so one tile of two squares by two draws the whole board, its edges on multiples of s.
    corners = [(-half, -half), (half, -half), (half, half), (-half, half)]
    lines = [f"v {x!r} {y!r} 0.0" for x, y in corners]
    lines += [f"vt {x / tile!r} {y / tile!r}" for x, y in corners]
    lines += ["vn 0.0 0.0 1.0", "f 1/1/1 2/2/1 3/3/1", "f 1/1/1 3/3/1 4/4/1"]
    mesh = folder / "ground.obj"
    mesh.write_text("\n".join(lines) + "\n", encoding="utf-8")
    texture = folder / "ground.png"
    write_png(texture, checker_tile(ground))
    visual = p.createVisualShape(p.GEOM_MESH, fileName=str(mesh), rgbaColor=[1, 1, 1, 1], physicsClientId=cid)
    body = p.createMultiBody(baseMass=0.0, baseVisualShapeIndex=visual, physicsClientId=cid)
    _texture(cid, body, texture)
    return int(body)


def _hide_plane_drawings(cid: int) -> None:
    """Stop drawing the collision plane, which lies where the textured ground lies.

    TinyRenderer draws a body without a visual shape from its collision shape; two surfaces at
    z = 0 would fight over every pixel. Alpha 0 hides it (its collision is untouched). EGL
    knows no visual data of bodies made before it was loaded, and does not draw them either.
    """
    for index in range(p.getNumBodies(physicsClientId=cid)):
        body = p.getBodyUniqueId(index, physicsClientId=cid)
        for shape in p.getVisualShapeData(body, physicsClientId=cid):
            if shape[2] == p.GEOM_PLANE:
                p.changeVisualShape(body, shape[1], rgbaColor=[1, 1, 1, 0], physicsClientId=cid)


def _texture(cid: int, body: int, png: Path) -> None:
    texture = p.loadTexture(str(png), physicsClientId=cid)
    p.changeVisualShape(body, -1, textureUniqueId=texture, physicsClientId=cid)


def _yaw_quaternion(yaw: float) -> list[float]:
    return [0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)]


def _object(cid: int, obj: SceneObject, folder: Path, index: int) -> int:
    x, y, z = obj.position
    if isinstance(obj, Box):
        half = [0.5 * s for s in obj.size]
        collision = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid)
        visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=[*obj.colour, 1.0], physicsClientId=cid)
        centre, yaw = z + half[2], obj.yaw
    elif isinstance(obj, Pole):
        collision = p.createCollisionShape(p.GEOM_CYLINDER, radius=obj.radius, height=obj.height, physicsClientId=cid)
        visual = p.createVisualShape(
            p.GEOM_CYLINDER, radius=obj.radius, length=obj.height, rgbaColor=[*obj.colour, 1.0], physicsClientId=cid
        )
        centre, yaw = z + 0.5 * obj.height, 0.0
    elif isinstance(obj, Tag):
        return _tag(cid, obj, folder, index)
    elif isinstance(obj, LandingPad):
        half = [0.5 * obj.size, 0.5 * obj.size, 0.5 * obj.thickness]
        collision = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid)
        mesh = folder / f"pad{index}.obj"
        mesh.write_text(_pad_mesh(*half), encoding="utf-8")
        visual = p.createVisualShape(p.GEOM_MESH, fileName=str(mesh), rgbaColor=[1, 1, 1, 1], physicsClientId=cid)
        centre, yaw = z + half[2], obj.yaw
    else:  # pragma: no cover - the loader builds only the four
        raise TypeError(f"not a scenery object: {obj!r}")
    body = p.createMultiBody(
        baseMass=0.0,
        baseCollisionShapeIndex=collision,
        baseVisualShapeIndex=visual,
        basePosition=[x, y, centre],
        baseOrientation=_yaw_quaternion(yaw),
        physicsClientId=cid,
    )
    if isinstance(obj, LandingPad):
        png = folder / f"pad{index}.png"
        write_png(png, pad_texture())
        _texture(cid, body, png)
    return int(body)


def _pad_mesh(hx: float, hy: float, hz: float) -> str:
    """A box mesh (OBJ) whose top face carries the whole pattern; the other faces show its white margin."""
    return _box_mesh(hx, hy, -hz, hz, 0.5 / PAD_PATTERN.shape[0])  # the middle of the quiet zone's corner cell


def _box_mesh(hx: float, hy: float, bottom: float, top: float, margin: float) -> str:
    """A box mesh (OBJ) from z = bottom to top whose top face carries a whole texture, (u, v) =
    (0, 0) at (-hx, -hy) and (1, 1) at (hx, hy); the other faces show the texel at (margin, margin)."""
    # Per face: its outward normal and its four corners, counter-clockwise seen from outside.
    faces = [
        ((0, 0, 1), [(-hx, -hy, top), (hx, -hy, top), (hx, hy, top), (-hx, hy, top)]),
        ((0, 0, -1), [(-hx, hy, bottom), (hx, hy, bottom), (hx, -hy, bottom), (-hx, -hy, bottom)]),
        ((1, 0, 0), [(hx, -hy, bottom), (hx, hy, bottom), (hx, hy, top), (hx, -hy, top)]),
        ((-1, 0, 0), [(-hx, hy, bottom), (-hx, -hy, bottom), (-hx, -hy, top), (-hx, hy, top)]),
        ((0, 1, 0), [(hx, hy, bottom), (-hx, hy, bottom), (-hx, hy, top), (hx, hy, top)]),
        ((0, -1, 0), [(-hx, -hy, bottom), (hx, -hy, bottom), (hx, -hy, top), (-hx, -hy, top)]),
    ]
    top_uv = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
    lines = ["vt " + " ".join(f"{c!r}" for c in uv) for uv in [*top_uv, (margin, margin)]]
    for number, (normal, corners) in enumerate(faces):
        lines += [f"v {x!r} {y!r} {z!r}" for x, y, z in corners]
        lines.append("vn {} {} {}".format(*normal))
        v0, n = 4 * number + 1, number + 1
        uvs = [1, 2, 3, 4] if number == 0 else [5, 5, 5, 5]
        corner = [f"{v0 + i}/{uvs[i]}/{n}" for i in range(4)]
        lines += [f"f {corner[0]} {corner[1]} {corner[2]}", f"f {corner[0]} {corner[2]} {corner[3]}"]
    return "\n".join(lines) + "\n"


def _tag(cid: int, tag: Tag, folder: Path, index: int) -> int:
    """A visual-only plate: its printed face at z = 0 of the tag frame, TAG_THICKNESS behind it."""
    h = tag.printed_half_side
    mesh = folder / f"tag{index}.obj"
    mesh.write_text(_tag_mesh(h), encoding="utf-8")
    png = folder / f"tag{index}.png"
    write_png(png, tag_texture(tag.id))
    visual = p.createVisualShape(p.GEOM_MESH, fileName=str(mesh), rgbaColor=[1, 1, 1, 1], physicsClientId=cid)
    body = p.createMultiBody(
        baseMass=0.0,
        baseVisualShapeIndex=visual,
        basePosition=list(tag.position),
        baseOrientation=list(euler_to_quaternion(*tag.rpy)),
        physicsClientId=cid,
    )
    _texture(cid, body, png)
    return int(body)


def _tag_mesh(h: float) -> str:
    """The plate: its face at z = 0 carries the texture as printed (the PNG's row 0 at +y, as on
    the pad's top face; test_scenery reads both back through the camera), TAG_THICKNESS behind it."""
    return _box_mesh(h, h, -TAG_THICKNESS, 0.0, 0.5 / TAG_PRINTED_CELLS)  # the middle of a quiet-zone cell
