"""A world file (config/worlds/*.yaml): the ground's texture and the static objects, as frozen records.

Quantities carry units like every parameter file (units.read_section); colours are plain
lists [r, g, b] of numbers in [0, 1], since a colour is not a quantity. Every object stands on
its ``position``: the centre of its bottom face (m, world), so z = 0 puts it on the ground.
A fiducial tag is the exception: its ``position`` is the centre of its printed face, the point
its pose names (AprilTag's convention), and its ``rpy`` turns it any way (Tag says how).

The records validate themselves (SimConfigError) so that a world can be built in code; the
loader turns those errors into ConfigError naming the file and the key. pybullet_scenery.py
builds a world into a client. The empty world (config/worlds/empty.yaml) adds nothing, so a
flight in it is the flight the simulator always flew.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np

from quad_msgs_bridge.errors import ConfigError, excerpt
from quad_msgs_bridge.paths import resolve
from quad_msgs_bridge.rotations import euler_to_matrix
from quad_msgs_bridge.units import check_keys, file_name, read_yaml
from quad_sim.errors import SimConfigError
from quad_sim.param_files import read_record

Vec3 = tuple[float, float, float]
Colour = tuple[float, float, float]

# An AprilTag 36h11 marker is 6 x 6 data cells inside a one-cell black border: 8 cells across
# the border's outer side, which is the tag's ``size``. A one-cell white quiet zone around it
# (AprilTag's own printouts have it) makes the printed square 10 cells across.
TAG_FAMILY_SIZE = 587  # ids 0..586 of the 36h11 family (cv2.aruco.DICT_APRILTAG_36h11)
TAG_CELLS = 8
TAG_PRINTED_CELLS = 10
# A tag is a plate this thick behind its printed face: lie it on a surface with its face this
# far off it, or two surfaces in one plane fight over every pixel (config/worlds/fiducials.yaml).
TAG_THICKNESS = 0.002  # m

# A texture tile is two squares on a side; beyond this many squares across, float32 texture
# coordinates lose the edges (and at any sensible far plane the squares are below a pixel).
MAX_SQUARES_ACROSS = 10_000


def _check(key: str, value: object, ok: bool, allowed: str) -> None:
    if not ok:
        raise SimConfigError(f"{key} = {value!r} is out of range (allowed: {allowed})")


def _finite(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _positive(key: str, value: float, unit: str) -> None:
    _check(key, value, _finite(value) and value > 0.0, f"finite, > 0 {unit}")


def _vec(key: str, value: Vec3, unit: str, *, positive: bool = False) -> None:
    ok = len(value) == 3 and all(_finite(v) for v in value) and (not positive or all(v > 0.0 for v in value))
    _check(key, list(value), ok, f"three finite numbers{' > 0' if positive else ''}, {unit}")


def _colour(key: str, value: Colour) -> None:
    ok = len(value) == 3 and all(_finite(v) and 0.0 <= v <= 1.0 for v in value)
    _check(key, list(value), ok, "[r, g, b], three numbers in [0, 1]")


@dataclass(frozen=True)
class PlainGround:
    """The ground as the simulator has always drawn it: nothing is added."""


@dataclass(frozen=True)
class CheckerboardGround:
    """A square of side ``size`` (m) centred on the origin, in squares of ``square_size`` (m).

    The squares are aligned with the world axes and the origin: the square [0, s] x [0, s]
    has colours[0], its four neighbours colours[1]. High contrast, so visual odometry has
    corners to track; its corners sit at known world points, so a test can find them.
    """

    size: float
    square_size: float
    colours: tuple[Colour, Colour]

    def __post_init__(self) -> None:
        _positive("size", self.size, "m")
        _positive("square_size", self.square_size, "m")
        smallest = self.size / MAX_SQUARES_ACROSS
        _check(
            "square_size",
            self.square_size,
            self.square_size >= smallest,
            f">= size / {MAX_SQUARES_ACROSS} = {smallest} m",
        )
        _check("colours", self.colours, len(self.colours) == 2, "two colours [r, g, b]")
        for i, colour in enumerate(self.colours):
            _colour(f"colours[{i}]", colour)


@dataclass(frozen=True)
class Box:
    size: Vec3  # m, along the box's own x, y, z
    position: Vec3  # m, world: the centre of the bottom face
    yaw: float  # rad, about world z
    colour: Colour

    def __post_init__(self) -> None:
        _vec("size", self.size, "m", positive=True)
        _vec("position", self.position, "m")
        _check("yaw", self.yaw, _finite(self.yaw), "finite, rad")
        _colour("colour", self.colour)


@dataclass(frozen=True)
class Pole:
    """An upright cylinder."""

    radius: float  # m
    height: float  # m
    position: Vec3  # m, world: the centre of the bottom face
    colour: Colour

    def __post_init__(self) -> None:
        _positive("radius", self.radius, "m")
        _positive("height", self.height, "m")
        _vec("position", self.position, "m")
        _colour("colour", self.colour)


@dataclass(frozen=True)
class LandingPad:
    """A square slab with a fiducial-like pattern on top (pybullet_scenery.PAD_PATTERN).

    The pattern has no rotational symmetry, so a camera can tell the pad's heading from it.
    """

    size: float  # m, the side of the square
    thickness: float  # m
    position: Vec3  # m, world: the centre of the bottom face
    yaw: float  # rad, about world z

    def __post_init__(self) -> None:
        _positive("size", self.size, "m")
        _positive("thickness", self.thickness, "m")
        _vec("position", self.position, "m")
        _check("yaw", self.yaw, _finite(self.yaw), "finite, rad")


@dataclass(frozen=True)
class Tag:
    """An AprilTag 36h11 marker: a square plate, printed on one face, visual only (no collision).

    The tag frame has its origin at the centre of the printed face, x to the right and y up as
    the marker is printed (cv2.aruco.generateImageMarker's image, row 0 at the top), and z out
    of the face towards whoever reads it: OpenCV's marker frame, whose corners solvePnP's
    SOLVEPNP_IPPE_SQUARE takes. ``rpy`` (ZYX, like every attitude here) turns the tag frame into
    the world: (0, 0, 0) lies flat facing up with the marker's top towards +y; (90, 0, -90) deg
    stands upright facing -x (towards a camera at the origin looking along +x).

    It has no collision shape: it is paper on something that has one (a pad, a box's face).
    """

    id: int  # in the 36h11 family
    size: float  # m, the outer side of the black border (the printed square is 10/8 of it)
    position: Vec3  # m, world: the centre of the printed face
    rpy: Vec3  # rad, ZYX: tag frame -> world

    def __post_init__(self) -> None:
        whole = isinstance(self.id, int) and not isinstance(self.id, bool)
        _check(
            "id",
            self.id,
            whole and 0 <= self.id < TAG_FAMILY_SIZE,
            f"an integer in [0, {TAG_FAMILY_SIZE - 1}], the AprilTag 36h11 family",
        )
        _positive("size", self.size, "m")
        _vec("position", self.position, "m")
        _vec("rpy", self.rpy, "rad")

    @property
    def rotation(self) -> np.ndarray:
        """world_R_tag: its columns are the tag's x, y and z (the face normal) in the world."""
        return euler_to_matrix(*self.rpy)

    @property
    def printed_half_side(self) -> float:
        """Half the side of the printed square, quiet zone included (m)."""
        return 0.5 * self.size * TAG_PRINTED_CELLS / TAG_CELLS


Ground = PlainGround | CheckerboardGround
SceneObject = Box | Pole | LandingPad | Tag


@dataclass(frozen=True)
class Scenery:
    name: str
    ground: Ground
    objects: tuple[SceneObject, ...]
    source: str = field(default="<memory>", compare=False)

    def __post_init__(self) -> None:
        # A detected id must name one tag, or a pose estimate would jump between two places.
        first: dict[int, int] = {}
        for i, obj in enumerate(self.objects):
            if isinstance(obj, Tag):
                if obj.id in first:
                    raise SimConfigError(
                        f"objects[{i}].id = {obj.id} is out of range (allowed: an id no other tag of the world has; "
                        f"objects[{first[obj.id]}] has it)"
                    )
                first[obj.id] = i

    @property
    def tags(self) -> dict[int, Tag]:
        """The world's fiducial tags by id (each id once, Scenery checks)."""
        return {obj.id: obj for obj in self.objects if isinstance(obj, Tag)}

    @property
    def empty(self) -> bool:
        """Nothing to add: the world the simulator had before world files existed."""
        return isinstance(self.ground, PlainGround) and not self.objects


EMPTY = Scenery("empty", PlainGround(), ())


def object_name(i: int, obj: SceneObject) -> str:
    """How messages name object i of a world file: its type and place in the file (``box 2``)."""
    kind = {Box: "box", Pole: "pole", LandingPad: "landing_pad", Tag: "tag"}[type(obj)]
    return f"{kind} {i}"


def distance_to(obj: SceneObject, point: Vec3) -> float:
    """How far ``point`` (m, world) is from the object's solid: 0 on or inside it."""
    dx, dy, dz = (point[k] - obj.position[k] for k in range(3))
    if isinstance(obj, Tag):
        # The plate: the printed square and TAG_THICKNESS behind it, in the tag's own axes.
        x, y, z = obj.rotation.T @ np.array([dx, dy, dz])
        h = obj.printed_half_side
        out_tag = (max(abs(x) - h, 0.0), max(abs(y) - h, 0.0), max(-TAG_THICKNESS - z, z, 0.0))
        return math.sqrt(sum(v * v for v in out_tag))
    if isinstance(obj, Pole):
        radial = max(math.hypot(dx, dy) - obj.radius, 0.0)
        return math.hypot(radial, max(-dz, dz - obj.height, 0.0))
    if isinstance(obj, Box):
        half = (0.5 * obj.size[0], 0.5 * obj.size[1])
        height = obj.size[2]
    else:
        half = (0.5 * obj.size, 0.5 * obj.size)
        height = obj.thickness
    c, s = math.cos(obj.yaw), math.sin(obj.yaw)
    along, across = c * dx + s * dy, -s * dx + c * dy  # in the object's own axes
    out = (max(abs(along) - half[0], 0.0), max(abs(across) - half[1], 0.0), max(-dz, dz - height, 0.0))
    return math.sqrt(sum(v * v for v in out))


def in_the_way(scenery: Scenery, point: Vec3, radius: float) -> str | None:
    """The first object closer than ``radius`` to ``point`` (a body of that radius there would
    overlap it), named as object_name does; None when the place is free."""
    for i, obj in enumerate(scenery.objects):
        if distance_to(obj, point) < radius:
            return object_name(i, obj)
    return None


_Table = dict[str, tuple[str, int]]
# A key that is not a quantity (a colour, a tag's id): its reader takes the raw value and
# "<file>: <where>.<key>" for its errors.
_Plain = dict[str, Callable[[Any, str], Any]]
# Per ground kind and object type: the record, its quantities as key -> (dimension, length)
# the way units.read_section takes them, and its plain keys with their readers.
_Kinds = dict[str, tuple[Callable[..., Any], _Table, _Plain]]


def _colours(count: int) -> Callable[[Any, str], Any]:
    return lambda raw, where: _read_colours(raw, count, where)


def _read_id(raw: Any, where: str) -> int:
    """A tag's id: a plain whole number (the record checks the family's range)."""
    if isinstance(raw, bool) or not isinstance(raw, int):
        raise ConfigError(f"{where}: expected a whole number (a 36h11 tag id), got {excerpt(raw)}")
    return raw


_GROUND: _Kinds = {
    "plain": (PlainGround, {}, {}),
    "checkerboard": (
        CheckerboardGround,
        {"size": ("length", 1), "square_size": ("length", 1)},
        {"colours": _colours(2)},
    ),
}
_OBJECTS: _Kinds = {
    "box": (Box, {"size": ("length", 3), "position": ("length", 3), "yaw": ("angle", 1)}, {"colour": _colours(1)}),
    "pole": (
        Pole,
        {"radius": ("length", 1), "height": ("length", 1), "position": ("length", 3)},
        {"colour": _colours(1)},
    ),
    "landing_pad": (
        LandingPad,
        {"size": ("length", 1), "thickness": ("length", 1), "position": ("length", 3), "yaw": ("angle", 1)},
        {},
    ),
    "tag": (Tag, {"size": ("length", 1), "position": ("length", 3), "rpy": ("angle", 3)}, {"id": _read_id}),
}
_TOP_KEYS = {"name", "ground", "objects"}


def load_scenery(name_or_path: str | Path) -> Scenery:
    """A world file by name (``checkerboard`` -> config/worlds/checkerboard.yaml) or path."""
    path = resolve("worlds", str(name_or_path))
    return scenery_from_mapping(read_yaml(path, "world"), source=str(path))


def scenery_from_mapping(data: Any, *, source: str = "<memory>") -> Scenery:
    name = file_name(data, _TOP_KEYS, source)
    ground = _typed(data["ground"], "ground", "kind", _GROUND, source)
    objects = data["objects"]
    if not isinstance(objects, list):
        raise ConfigError(f"{source}: objects: expected a list (empty for none), got {excerpt(objects)}")
    parts = tuple(_typed(node, f"objects[{i}]", "type", _OBJECTS, source) for i, node in enumerate(objects))
    try:
        return Scenery(name=name, ground=ground, objects=parts, source=source)
    except SimConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from None


def _typed(node: Any, where: str, tag: str, kinds: _Kinds, source: str) -> Any:
    """One ground or object, its record picked by its ``tag`` key."""
    allowed = ", ".join(sorted(kinds))
    if not isinstance(node, Mapping) or tag not in node:
        raise ConfigError(
            f"{source}: {where}: expected a mapping with a {tag!r} (one of {allowed}), got {excerpt(node)}"
        )
    kind = node[tag]
    if not isinstance(kind, str) or kind not in kinds:
        raise ConfigError(f"{source}: {where}.{tag}: {kind!r} is not one of {allowed}")
    record, table, plain = kinds[kind]
    # Every key at once, so that a misspelt colour is reported among the allowed keys.
    check_keys(node, {tag, *table, *plain}, f"{source}: {where}:")
    values = {key: read(node[key], f"{source}: {where}.{key}") for key, read in plain.items()}
    # read_record calls the record with the quantities; the plain values go in beforehand.
    build: Callable[..., Any] = functools.partial(record, **values)
    quantities = {k: v for k, v in node.items() if k in table}
    return read_record(quantities, table, cast("type[Any]", build), section=where, source=source)


def _read_colours(raw: Any, count: int, where: str) -> Any:
    """[r, g, b] (count 1) or a list of ``count`` of them; the record checks the range."""

    def one(node: Any, here: str) -> Colour:
        if not isinstance(node, list) or len(node) != 3 or not all(_finite(v) for v in node):
            raise ConfigError(f"{here}: expected [r, g, b], three finite numbers in [0, 1], got {excerpt(node)}")
        r, g, b = (float(v) for v in node)
        return (r, g, b)

    if count == 1:
        return one(raw, where)
    if not isinstance(raw, list) or len(raw) != count:
        raise ConfigError(f"{where}: expected a list of {count} colours [r, g, b], got {excerpt(raw)}")
    return tuple(one(node, f"{where}[{i}]") for i, node in enumerate(raw))
