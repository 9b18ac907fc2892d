"""Fiducial tags in world files: the fiducials world loads, every bad tag entry names file and
key, and a rendered tag is where its entry says, the way OpenCV's detector reads it.

The last point is what the fiducial estimator rests on: the corners cv2.aruco finds in a
TinyRenderer frame, in the order it returns them, must be the projections of the corners of
the declared tag frame (x right, y up as printed, z out of the face) in OpenCV's marker order.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pybullet as p
import pytest
import yaml

from quad_msgs_bridge.errors import ConfigError
from quad_msgs_bridge.paths import resolve
from quad_msgs_bridge.vehicle import VehicleParams
from quad_sim.errors import SimConfigError
from quad_sim.physics.pybullet_backend import open_world
from quad_sim.physics.pybullet_scenery import TAG_CELL_TEXELS, add_scenery, tag_texture
from quad_sim.physics.scenery import (
    TAG_THICKNESS,
    Box,
    CheckerboardGround,
    LandingPad,
    Scenery,
    Tag,
    distance_to,
    in_the_way,
    load_scenery,
    object_name,
)
from quad_sim.sensors.camera import OpticalPose, project
from quad_sim.sensors.camera_config import CameraParams
from quad_sim.sensors.pybullet_camera import PyBulletCamera

FIDUCIALS = yaml.safe_load(resolve("worlds", "fiducials").read_text(encoding="utf-8"))
TAG = 1  # objects[1] of fiducials.yaml: the pad's tag
CAMERA = CameraParams(enabled=True)  # the default 320x240, 60 deg
DICTIONARY = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
GROUND = CheckerboardGround(20.0, 0.5, ((0.92, 0.92, 0.92), (0.12, 0.12, 0.12)))


@pytest.fixture
def world(params: VehicleParams) -> Iterator[int]:
    cid, _ = open_world(params, dt=1e-3, gui=False)
    yield cid
    p.disconnect(physicsClientId=cid)


def write(tmp_path: Path, data: Any) -> Path:
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def with_tag(**changes: Any) -> dict[str, Any]:
    data = copy.deepcopy(FIDUCIALS)
    data["objects"][TAG].update(changes)
    return data


def without(key: str) -> dict[str, Any]:
    data = copy.deepcopy(FIDUCIALS)
    del data["objects"][TAG][key]
    return data


def test_the_fiducials_world_loads() -> None:
    world = load_scenery("fiducials")
    assert [type(obj) for obj in world.objects] == [LandingPad, Tag, Box, Tag, Box, Tag, Box, Tag]
    assert sorted(world.tags) == [0, 1, 2, 3]
    pad, on_pad = world.objects[0], world.tags[0]
    assert isinstance(pad, LandingPad)
    assert on_pad.size == 0.6 and on_pad.rpy == (0.0, 0.0, 0.0)
    # Flat on the pad's centre, its face TAG_THICKNESS above the pad's top.
    assert on_pad.position[:2] == pad.position[:2]
    assert on_pad.position[2] == pytest.approx(pad.thickness + TAG_THICKNESS)
    upright = world.tags[1]
    assert upright.rpy == pytest.approx((math.pi / 2, 0.0, -math.pi / 2))
    np.testing.assert_allclose(upright.rotation[:, 2], [-1.0, 0.0, 0.0], atol=1e-12)  # faces -x
    np.testing.assert_allclose(upright.rotation[:, 1], [0.0, 0.0, 1.0], atol=1e-12)  # its top is up
    assert object_name(1, on_pad) == "tag 1"


def test_the_fiducials_world_leaves_the_usual_starts_free() -> None:
    world = load_scenery("fiducials")
    for start in ((0.0, 0.0, 0.03), (0.0, 0.0, 1.0), (1.0, 0.0, 1.0), (2.0, 0.0, 1.0), (0.0, 1.0, 1.0)):
        assert in_the_way(world, start, radius=0.09) is None, start


BAD_TAGS = [
    pytest.param(without("id"), r"bad\.yaml: objects\[1\]: missing key 'id'", id="no-id"),
    pytest.param(
        with_tag(id="3"), r"bad\.yaml: objects\[1\]\.id: expected a whole number \(a 36h11 tag id\), got '3'", id="str"
    ),
    pytest.param(with_tag(id=3.0), r"bad\.yaml: objects\[1\]\.id: expected a whole number", id="float"),
    pytest.param(with_tag(id=True), r"bad\.yaml: objects\[1\]\.id: expected a whole number", id="bool"),
    pytest.param(
        with_tag(id=587),
        r"bad\.yaml: objects\[1\]\.id = 587 is out of range \(allowed: an integer in \[0, 586\], the AprilTag 36h11",
        id="id-high",
    ),
    pytest.param(with_tag(id=-1), r"bad\.yaml: objects\[1\]\.id = -1 is out of range", id="id-negative"),
    pytest.param(
        with_tag(id=2),
        r"bad\.yaml: objects\[5\]\.id = 2 is out of range \(allowed: an id no other tag of the world has; "
        r"objects\[1\] has it\)",
        id="id-twice",
    ),
    pytest.param(
        with_tag(size={"value": 0.0, "unit": "m"}),
        r"bad\.yaml: objects\[1\]\.size = 0\.0 is out of range \(allowed: finite, > 0 m\)",
        id="size-zero",
    ),
    pytest.param(
        with_tag(size={"value": 0.6, "unit": "deg"}),
        r"bad\.yaml: objects\[1\]\.size: unit 'deg' is not a length unit",
        id="size-unit",
    ),
    pytest.param(
        with_tag(size={"value": [0.6, 0.6], "unit": "m"}),
        r"bad\.yaml: objects\[1\]\.size: expected a single number",
        id="size-list",
    ),
    pytest.param(without("size"), r"bad\.yaml: objects\[1\]: missing key 'size'", id="no-size"),
    pytest.param(
        with_tag(position={"value": [1.6, 0.0], "unit": "m"}),
        r"bad\.yaml: objects\[1\]\.position: expected a list of 3 numbers",
        id="position",
    ),
    pytest.param(without("position"), r"bad\.yaml: objects\[1\]: missing key 'position'", id="no-position"),
    pytest.param(
        with_tag(rpy={"value": [0.0, 0.0], "unit": "deg"}),
        r"bad\.yaml: objects\[1\]\.rpy: expected a list of 3 numbers",
        id="rpy-short",
    ),
    pytest.param(
        with_tag(rpy={"value": [0.0, 0.0, 0.0], "unit": "m"}),
        r"bad\.yaml: objects\[1\]\.rpy: unit 'm' is not a angle unit \(allowed: deg, rad\)",
        id="rpy-unit",
    ),
    pytest.param(
        with_tag(rpy={"value": [0.0, 1e400, 0.0], "unit": "deg"}),
        r"bad\.yaml: objects\[1\]\.rpy: expected a finite number, got inf",
        id="rpy-infinite",
    ),
    pytest.param(without("rpy"), r"bad\.yaml: objects\[1\]: missing key 'rpy'", id="no-rpy"),
    pytest.param(
        with_tag(yaw={"value": 0.0, "unit": "deg"}),
        r"bad\.yaml: objects\[1\]: unknown key 'yaw' \(allowed: id, position, rpy, size, type\)",
        id="yaw",
    ),
    pytest.param(
        with_tag(colour=[0.0, 0.0, 0.0]),
        r"bad\.yaml: objects\[1\]: unknown key 'colour' \(allowed: id, position, rpy, size, type\)",
        id="colour",
    ),
]


@pytest.mark.parametrize(("data", "message"), BAD_TAGS)
def test_bad_tag_entries_name_file_and_key(tmp_path: Path, data: Any, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        load_scenery(write(tmp_path, data))


def test_tag_records_check_themselves() -> None:
    with pytest.raises(SimConfigError, match=r"^id = 600 is out of range \(allowed: an integer in \[0, 586\]"):
        Tag(600, 0.5, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    with pytest.raises(SimConfigError, match=r"^id = True is out of range"):
        Tag(True, 0.5, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    with pytest.raises(SimConfigError, match=r"^size = -0\.5 is out of range \(allowed: finite, > 0 m\)"):
        Tag(1, -0.5, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    with pytest.raises(SimConfigError, match=r"^rpy = \[0\.0, nan, 0\.0\] is out of range"):
        Tag(1, 0.5, (0.0, 0.0, 0.0), (0.0, math.nan, 0.0))
    twice = (Tag(4, 0.5, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)), Tag(4, 0.5, (1.0, 0.0, 0.0), (0.0, 0.0, 0.0)))
    with pytest.raises(SimConfigError, match=r"^objects\[1\]\.id = 4 is out of range .*objects\[0\] has it"):
        Scenery("twice", GROUND, twice)


def test_distance_to_a_tag_is_to_its_plate() -> None:
    upright = Tag(1, 0.8, (4.0, 0.0, 1.0), (math.pi / 2, 0.0, -math.pi / 2))  # faces -x, printed 1 m across
    assert distance_to(upright, (3.0, 0.0, 1.0)) == pytest.approx(1.0)  # in front of its face
    assert distance_to(upright, (4.0 + TAG_THICKNESS + 0.5, 0.0, 1.0)) == pytest.approx(0.5)  # behind the plate
    assert distance_to(upright, (4.0, 0.0, 1.0 + 0.5 + 0.25)) == pytest.approx(0.25)  # above its printed edge
    assert distance_to(upright, (4.001, 0.2, 1.2)) == 0.0  # inside the plate


def test_the_texture_is_opencvs_marker_in_a_white_quiet_zone() -> None:
    texture = tag_texture(7)
    n = TAG_CELL_TEXELS
    assert texture.shape == (10 * n, 10 * n, 3) and texture.dtype == np.uint8
    grey = texture[:, :, 0]
    assert (texture == grey[:, :, None]).all()
    quiet = np.ones(grey.shape, dtype=bool)
    quiet[n:-n, n:-n] = False
    assert (grey[quiet] == 255).all()
    assert (grey[n : 2 * n, n:-n] == 0).all()  # the black border's top row of cells
    np.testing.assert_array_equal(grey[n:-n, n:-n], cv2.aruco.generateImageMarker(DICTIONARY, 7, 8 * n, borderBits=1))
    np.testing.assert_array_equal(tag_texture(7), texture)  # the same texels every time


def test_a_tag_has_no_collision_shape(world: int) -> None:
    bodies = add_scenery(world, Scenery("one tag", GROUND, (Tag(0, 0.5, (0.0, 0.0, 0.002), (0.0, 0.0, 0.0)),)))
    assert p.getCollisionShapeData(bodies[1], -1, physicsClientId=world) == ()


def _look_at(eye: np.ndarray, target: np.ndarray, up: tuple[float, float, float] = (0.0, 0.0, 1.0)) -> OpticalPose:
    """camera_optical at ``eye`` with its z axis at ``target`` and its y axis (down) away from ``up``."""
    z = (target - eye) / np.linalg.norm(target - eye)
    x = np.cross(z, np.asarray(up))
    x /= np.linalg.norm(x)
    return OpticalPose(eye, np.column_stack([x, np.cross(z, x), z]))


def _corners(tag: Tag) -> np.ndarray:
    """The tag's black-border corners in the world, in OpenCV's marker order (top-left first, clockwise)."""
    s = 0.5 * tag.size
    local = np.array([[-s, s, 0.0], [s, s, 0.0], [s, -s, 0.0], [-s, -s, 0.0]])
    return local @ tag.rotation.T + np.asarray(tag.position)


# (tag, where the camera is): flat from above and obliquely, upright facing -x, and one turned
# every way, so that a texture flipped or turned on its face, or a wrong rpy, cannot pass.
VIEWS = [
    pytest.param(Tag(0, 0.6, (1.6, 0.0, 0.022), (0.0, 0.0, 0.0)), (1.6, 0.0, 1.5), (0.0, 1.0, 0.0), id="flat-above"),
    pytest.param(Tag(5, 0.6, (1.6, 0.0, 0.022), (0.0, 0.0, 0.6)), (0.1, 0.3, 0.98), (0.0, 0.0, 1.0), id="flat-oblique"),
    pytest.param(
        Tag(11, 0.5, (3.998, 1.6, 0.5), (math.pi / 2, 0.0, -math.pi / 2)),
        (1.0, 1.0, 1.0),
        (0.0, 0.0, 1.0),
        id="upright",
    ),
    pytest.param(Tag(586, 0.5, (2.0, 0.5, 1.0), (0.7, -0.4, 2.5)), None, (0.0, 0.0, 1.0), id="turned"),
]


@pytest.mark.parametrize(("tag", "eye", "up"), VIEWS)
def test_a_rendered_tag_is_detected_where_its_entry_says(
    world: int, tag: Tag, eye: tuple[float, float, float] | None, up: tuple[float, float, float]
) -> None:
    add_scenery(world, Scenery("one tag", GROUND, (tag,)))
    camera = PyBulletCamera(world, CAMERA)
    centre = np.asarray(tag.position)
    where = centre + 1.5 * tag.rotation[:, 2] if eye is None else np.asarray(eye)  # in front of its face
    pose = _look_at(where, centre, up)
    frame = camera.render_pose(pose)
    parameters = cv2.aruco.DetectorParameters()
    parameters.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    corners, ids, _ = cv2.aruco.ArucoDetector(DICTIONARY, parameters).detectMarkers(
        cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2GRAY)
    )
    assert ids is not None and ids.ravel().tolist() == [tag.id]
    expected = project(_corners(tag), pose, camera.intrinsics)
    # Nearest-texel rendering puts an edge anywhere within its pixel: half a pixel, plus the
    # refinement's own few tenths.
    np.testing.assert_allclose(corners[0][0], expected, atol=0.8)
