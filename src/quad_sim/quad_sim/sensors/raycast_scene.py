"""What the ray caster draws: the world's scenery and the vehicles as a few primitive shapes.

Every shape of this bench is a box, a cylinder or the ground plane, so the scene is a list of
those, built once from the world file (physics/scenery.py) and the vehicle record, with the
geometry, colours and textures PyBullet is given (physics/pybullet_scenery.py and
physics/urdf.py), so that the ray caster (raycast.py) sees what TinyRenderer sees:

- the ground: the checkerboard's textured square, or, for the plain ground, the plane PyBullet
  draws from its collision shape (256 m across, 1 m squares of (173, 199, 255) and white,
  measured against TinyRenderer);
- a slab: a box with flat faces in one colour, or with a texture on its +z face and the
  texel at (margin, margin) on the others (the landing pad's and a tag's OBJ meshes);
- a cylinder: TinyRenderer shades it with smooth normals (each vertex's is its direction from
  the centre), so the raycaster does too.

A colour is what TinyRenderer's fragment starts from: the texel, or 255 times the float
colour truncated to 8 bits (the 8-bit channel it is stored back into).

The vehicles' shapes are in base_link; the ray caster moves them to each body's pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from quad_sim.physics.scenery import (
    TAG_THICKNESS,
    Box,
    CheckerboardGround,
    LandingPad,
    Pole,
    SceneObject,
    Scenery,
    Tag,
)
from quad_sim.physics.scenery_textures import PAD_SIDE_UV, TAG_SIDE_UV, checker_tile, pad_texture, tag_texture
from quad_sim.physics.urdf import MATERIAL_COLOURS, ROTOR_DISC_THICKNESS

if TYPE_CHECKING:
    from quad_msgs_bridge.vehicle import VehicleParams

Colour = tuple[float, float, float]

# PyBullet draws a cylinder as the hull of 32-gons at its ends with a collision margin of 1 mm
# around it (TinyRendererVisualShapeConverter): the ray caster's cylinder is that much larger.
HULL_MARGIN = 0.001  # m

# The plane PyBullet draws for the bare ground (a collision-only GEOM_PLANE): its 128 m half
# side and its texture, 1 m squares with (173, 199, 255) on [0, 1] x [0, 1] m (measured).
PLANE_HALF_SIDE = 128.0
PLANE_SQUARE = 1.0
_PLANE_BLUE = (173, 199, 255)


@dataclass(frozen=True, eq=False)
class Ground:
    """The plane z = 0 within |x|, |y| <= half_side, textured: world (x, y) / tile is the texture's (u, v)."""

    half_side: float  # m
    tile: float  # m of ground per repeat of the texture
    texture: np.ndarray  # (H, W, 3) uint8, row 0 at the top


@dataclass(frozen=True, eq=False)
class Slab:
    """A box with flat faces: centre and rotation (frame -> parent), half extents, all in m."""

    centre: np.ndarray
    rotation: np.ndarray
    half: np.ndarray
    colour: np.ndarray  # (3,) uint8: every face, or every face but the textured one
    top_texture: np.ndarray | None = None  # on the +z face: (u, v) = (0, 0) at (-hx, -hy), (1, 1) at (hx, hy)


@dataclass(frozen=True, eq=False)
class Cylinder:
    """A cylinder along its frame's z axis, smooth-shaded; centre and rotation frame -> parent."""

    centre: np.ndarray
    rotation: np.ndarray
    radius: float
    half_length: float
    colour: np.ndarray  # (3,) uint8


Shape = Slab | Cylinder


@dataclass(frozen=True, eq=False)
class Scene:
    """The static shapes (in the world) and one vehicle's shapes (in its base_link)."""

    ground: Ground | None
    shapes: tuple[Shape, ...]
    vehicle: tuple[Shape, ...]


def solid(colour: Colour) -> np.ndarray:
    """TinyRenderer's 8-bit start colour of an untextured shape: 255 times the float colour, truncated."""
    return (np.float32(255.0) * np.asarray(colour, dtype=np.float32)).astype(np.uint8)


def texel(texture: np.ndarray, u: float, v: float) -> np.ndarray:
    """The texel TinyRenderer samples at (u, v) in [0, 1): column u W, row v H from the bottom."""
    h, w, _ = texture.shape
    return np.array(texture[h - 1 - min(int(v * h), h - 1), min(int(u * w), w - 1)])


def _yaw(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def plane_ground() -> Ground:
    n = 32
    tile = np.full((2 * n, 2 * n, 3), 255, dtype=np.uint8)
    tile[n:, :n] = _PLANE_BLUE  # lower left: x and y in [0, 1) m
    tile[:n, n:] = _PLANE_BLUE
    return Ground(PLANE_HALF_SIDE, 2.0 * PLANE_SQUARE, tile)


def ground_of(scenery: Scenery) -> Ground:
    ground = scenery.ground
    if isinstance(ground, CheckerboardGround):
        return Ground(0.5 * ground.size, 2.0 * ground.square_size, checker_tile(ground))
    return plane_ground()


def shape_of(obj: SceneObject) -> Shape:
    """The shape PyBullet is given for one scenery object (pybullet_scenery._object)."""
    x, y, z = obj.position
    if isinstance(obj, Box):
        half = 0.5 * np.asarray(obj.size, dtype=float)
        return Slab(np.array([x, y, z + half[2]]), _yaw(obj.yaw), half, solid(obj.colour))
    if isinstance(obj, Pole):
        return Cylinder(
            np.array([x, y, z + 0.5 * obj.height]), np.eye(3), obj.radius, 0.5 * obj.height, solid(obj.colour)
        )
    if isinstance(obj, LandingPad):
        half = np.array([0.5 * obj.size, 0.5 * obj.size, 0.5 * obj.thickness])
        texture = pad_texture()
        side = texel(texture, PAD_SIDE_UV, PAD_SIDE_UV)
        return Slab(np.array([x, y, z + half[2]]), _yaw(obj.yaw), half, side, texture)
    if isinstance(obj, Tag):
        h = obj.printed_half_side
        rotation = obj.rotation
        # The printed face is the tag frame's z = 0; the plate lies behind it.
        centre = np.asarray(obj.position, dtype=float) - 0.5 * TAG_THICKNESS * rotation[:, 2]
        texture = tag_texture(obj.id)
        side = texel(texture, TAG_SIDE_UV, TAG_SIDE_UV)
        return Slab(centre, rotation, np.array([h, h, 0.5 * TAG_THICKNESS]), side, texture)
    raise TypeError(f"not a scenery object: {obj!r}")  # pragma: no cover - the loader builds only the four


def _cylinder(centre: np.ndarray, radius: float, half_length: float, colour: np.ndarray) -> Cylinder:
    """An upright cylinder as PyBullet draws it: grown by its hull's margin."""
    return Cylinder(centre, np.eye(3), radius + HULL_MARGIN, half_length + HULL_MARGIN, colour)


def vehicle_shapes(params: VehicleParams) -> tuple[Shape, ...]:
    """base_link's visuals (physics/urdf.py): the body box and a disc per rotor."""
    body = Slab(
        np.zeros(3), np.eye(3), 0.5 * np.asarray(params.body_size, dtype=float), solid(MATERIAL_COLOURS["body"])
    )
    discs = tuple(
        _cylinder(
            np.asarray(pos, dtype=float),
            params.rotor_radius,
            0.5 * ROTOR_DISC_THICKNESS,
            solid(MATERIAL_COLOURS["cw" if sign > 0 else "ccw"]),
        )
        for pos, sign in zip(params.rotor_positions, params.reaction_signs, strict=True)
    )
    return (body, *discs)


def scene_of(scenery: Scenery, vehicle: VehicleParams) -> Scene:
    """The scene of a world file and its vehicles, as PyBullet is given them."""
    return Scene(ground_of(scenery), tuple(shape_of(obj) for obj in scenery.objects), vehicle_shapes(vehicle))
