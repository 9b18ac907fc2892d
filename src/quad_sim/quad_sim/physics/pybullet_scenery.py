"""Builds a world file (scenery.py) into a PyBullet client: a textured ground and static bodies.

The simulator's collision plane at z = 0 stays what it is (pybullet_backend.open_world): the
checkerboard is a visual-only body lying on it, so nothing about contact changes. Each object
is a static body (mass 0) with a collision shape and a visual shape of the same geometry.
Meshes are generated here and textures in scenery_textures.py (numpy, PNG and OBJ written by
hand: no image library needed), into a temporary directory that lives only while PyBullet reads
them. A fiducial tag's
marker comes from OpenCV's own 36h11 dictionary (cv2.aruco.generateImageMarker), the one its
detector decodes, so the bits cannot drift from what a detector expects; it is made again for
each world (a few hundred microseconds), which needs no cache to go stale.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import pybullet as p

from quad_msgs_bridge.rotations import euler_to_quaternion

from .scenery import (
    TAG_THICKNESS,
    Box,
    CheckerboardGround,
    LandingPad,
    Pole,
    SceneObject,
    Scenery,
    Tag,
)
from .scenery_textures import (
    PAD_PATTERN,
    PAD_SIDE_UV,
    TAG_CELL_TEXELS,
    TAG_SIDE_UV,
    checker_tile,
    pad_texture,
    tag_texture,
    write_png,
)

__all__ = ["PAD_PATTERN", "TAG_CELL_TEXELS", "add_scenery", "checker_tile", "pad_texture", "tag_texture", "write_png"]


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
    return _box_mesh(hx, hy, -hz, hz, PAD_SIDE_UV)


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
    return _box_mesh(h, h, -TAG_THICKNESS, 0.0, TAG_SIDE_UV)
