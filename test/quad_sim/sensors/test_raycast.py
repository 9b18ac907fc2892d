"""The ray caster against TinyRenderer, pixel by pixel, and against the pinhole model.

Each world is built twice: into a PyBullet client as the simulator builds it (the reference,
TinyRenderer) and as a raycast_scene.Scene. The same poses, some with a second vehicle in
view, must give the same pixels but for a few on edges, and the same depth.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence

import numpy as np
import pybullet as p
import pytest

from quad_msgs_bridge.rotations import euler_to_quaternion
from quad_msgs_bridge.vehicle import VehicleParams
from quad_sim.physics.pybullet_backend import load_vehicles, open_world
from quad_sim.physics.pybullet_scenery import add_scenery
from quad_sim.physics.scenery import EMPTY, load_scenery
from quad_sim.sensors.camera import Renderer, camera_info, project
from quad_sim.sensors.camera_config import CameraParams
from quad_sim.sensors.pybullet_camera import PyBulletCamera
from quad_sim.sensors.raycast import RaycastCamera, RaycastRenderer, packed, shade_lut, unpacked
from quad_sim.sensors.raycast_scene import scene_of
from quad_sim.sensors.render_backend import BodyPose, RenderError, RenderJob
from quad_sim.sensors.sensor_config import load_sensors

FORWARD = load_sensors("camera").camera  # 320x240, forward and 20 deg down
DOWN = load_sensors("camera_down").camera
Pose = tuple[tuple[float, float, float], tuple[float, float, float, float]]


def pose(x: float, y: float, z: float, roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0) -> Pose:
    q = euler_to_quaternion(math.radians(roll), math.radians(pitch), math.radians(yaw))
    return (x, y, z), (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


# The second vehicle, a little ahead of the first and turned: in view of several poses.
OTHER = pose(1.2, 0.3, 1.2, 5.0, 10.0, 30.0)
POSES = [
    pose(0.0, 0.0, 1.0),
    pose(0.5, 0.3, 1.4, 3.0, -6.0, 17.0),
    pose(-1.0, -0.5, 0.6, 0.0, 3.0, -23.0),
    pose(1.6, 0.0, 1.0),
    pose(3.0, 2.0, 2.0, 6.0, 11.0, -115.0),
]


class Reference:
    """A world in a PyBullet client with two vehicle bodies, its TinyRenderer camera, and the ray caster's."""

    def __init__(self, params: VehicleParams, world: str, camera: CameraParams) -> None:
        scenery = load_scenery(world)
        self.cid, _ = open_world(params, dt=1e-3, gui=False)
        add_scenery(self.cid, scenery)
        self.bodies = load_vehicles(self.cid, params, [(0.0, 0.0, 1.0), OTHER[0]])
        self.tiny = PyBulletCamera(self.cid, camera)
        self.raycast = RaycastCamera(camera, scene_of(scenery, params))

    def render(self, poses: Sequence[Pose]) -> tuple[np.ndarray, np.ndarray]:
        for body, (position, orientation) in zip(self.bodies, poses, strict=True):
            p.resetBasePositionAndOrientation(body, position, orientation, physicsClientId=self.cid)
        frame = self.tiny.render(*poses[0])
        return frame.rgb, frame.depth


@pytest.fixture
def reference(params: VehicleParams, request: pytest.FixtureRequest) -> Iterator[Reference]:
    world, camera = request.param
    ref = Reference(params, world, camera)
    yield ref
    p.disconnect(physicsClientId=ref.cid)


def depth_tolerance(z: np.ndarray, camera: CameraParams) -> np.ndarray:
    """m: what TinyRenderer's float32 depth buffer can be off by at depth z, four of its steps
    (2^-24 each near 1, times dz/dd = z^2 (f - n) / (f n)), plus 0.1 mm per metre."""
    n, f = camera.near, camera.far
    return 1e-4 * z + 4 * 2.0**-24 * z * z * (f - n) / (f * n)


def agreement(
    ref: tuple[np.ndarray, np.ndarray], ours: tuple[np.ndarray, np.ndarray], camera: CameraParams
) -> dict[str, float]:
    levels = np.abs(ref[0].astype(int) - ours[0].astype(int)).max(axis=2)
    both = np.isfinite(ref[1]) & np.isfinite(ours[1])
    error = np.abs(ref[1][both] - ours[1][both])
    return {
        "exact": float(np.mean(levels == 0)),
        "within_2": float(np.mean(levels <= 2)),
        "hit_agrees": float(np.mean(np.isfinite(ref[1]) == np.isfinite(ours[1]))),
        "depth_agrees": float(np.mean(error <= depth_tolerance(ref[1][both], camera))) if error.size else 1.0,
        "depth_within_1cm": float(np.mean(error <= depth_tolerance(ref[1][both], camera) + 0.01))
        if error.size
        else 1.0,
    }


# Far behind every camera of POSES: the scenery alone.
AWAY = pose(-40.0, -40.0, 1.0)


@pytest.mark.parametrize(
    "reference",
    [("checkerboard", FORWARD), ("fiducials", FORWARD), ("empty", FORWARD), ("fiducials", DOWN)],
    indirect=True,
    ids=["checkerboard", "fiducials", "empty", "fiducials-down"],
)
@pytest.mark.parametrize(
    ("other", "exact", "same_depth", "within_1cm"),
    # A vehicle's rotor discs differ most: TinyRenderer draws the hull PyBullet builds of each
    # (its vertices pushed out by a 1 mm margin), the ray caster the cylinder itself.
    [(AWAY, 0.995, 0.95, 0.999), (OTHER, 0.99, 0.9, 0.995)],
    ids=["scenery", "with-a-vehicle"],
)
def test_the_pixels_are_tinyrenderers_but_for_a_few_on_edges(
    reference: Reference, other: Pose, exact: float, same_depth: float, within_1cm: float
) -> None:
    for own in POSES:
        bodies = [own, other]
        ours = reference.raycast.render_among(bodies, 0)
        figures = agreement(reference.render(bodies), (ours.rgb, ours.depth), reference.tiny.params)
        assert figures["exact"] >= exact, (own, figures)
        assert figures["within_2"] >= 0.995, (own, figures)
        assert figures["hit_agrees"] >= 0.999, (own, figures)
        # TinyRenderer's poles and rotor discs are the few-sided hulls PyBullet builds, the ray
        # caster's true cylinders: their depths differ by up to the sagitta of a side (7 mm measured).
        assert figures["depth_agrees"] >= same_depth, (own, figures)
        assert figures["depth_within_1cm"] >= within_1cm, (own, figures)  # a close disc's outline is the rest


@pytest.mark.parametrize("reference", [("checkerboard", FORWARD)], indirect=True)
def test_culling_drops_no_pixel(reference: Reference, monkeypatch: pytest.MonkeyPatch) -> None:
    """Each shape drawn over the whole image gives the same frame: the rectangles lose nothing."""
    bodies = [POSES[1], OTHER]
    culled = reference.raycast.render_among(bodies, 0)
    h, w = FORWARD.height, FORWARD.width
    # Every rect (a shape's, a box face's) the whole image, wherever a part of it is ahead of the near plane.
    monkeypatch.setattr(RaycastCamera, "_clipped", lambda self, u0, u1, v0, v1: (slice(0, h), slice(0, w)))
    full = reference.raycast.render_among(bodies, 0)
    np.testing.assert_array_equal(culled.rgb, full.rgb)
    np.testing.assert_array_equal(culled.depth, full.depth)


def test_depth_looking_straight_down_is_the_height(params: VehicleParams) -> None:
    camera = RaycastCamera(DOWN, scene_of(load_scenery("checkerboard"), params))
    frame = camera.render((0.3, -0.2, 1.5), (0.0, 0.0, 0.0, 1.0))
    k = camera.intrinsics
    centre = frame.depth[round(k.cy), round(k.cx)]
    # The optical centre is mount_position below base_link; no pixel sees anything nearer than the ground.
    assert centre == pytest.approx(1.5 + DOWN.mount_position[2], abs=1e-4)
    assert np.all(frame.depth >= centre - 1e-4)


def test_a_pole_is_where_project_puts_it(params: VehicleParams) -> None:
    scenery = load_scenery("checkerboard")
    camera = RaycastCamera(FORWARD, scene_of(scenery, params))
    frame = camera.render((0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))
    pole = scenery.objects[3]  # the yellow pole at (3, -1) m, 3 m high
    u, v = project(np.array([[pole.position[0], pole.position[1], 0.5]]), frame.pose, camera.intrinsics)[0]
    assert 0 <= v < FORWARD.height and 0 <= u < FORWARD.width
    assert tuple(frame.rgb[round(v), round(u)]) != tuple(frame.rgb[round(v), round(u) + 12])  # the pole, not beside it
    yellow = frame.rgb[round(v), round(u)]
    assert yellow[0] > 120 and yellow[1] > 100 and yellow[2] < 40


def test_the_camera_info_is_tinyrenderers() -> None:
    assert camera_info(FORWARD, Renderer.RAYCAST) == camera_info(FORWARD, Renderer.TINY)


def test_shading_is_tinyrenderers_on_the_ground_and_on_a_face_turned_from_the_light() -> None:
    up = shade_lut((0.0, 0.0, 1.0))
    assert up[235] == 223 and up[31] == 29 and up[255] == 243  # measured on TinyRenderer's checkerboard and plane
    away = shade_lut((-1.0, 0.0, 0.0))  # no diffuse light, and the reflection points down: ambient alone
    assert away[216] == int(np.float32(0.6) * np.float32(216))


def test_packed_pixels_round_trip_at_any_size() -> None:
    rng = np.random.default_rng(4)
    for h, w in [(4, 8), (3, 5), (1, 1), (240, 320)]:
        rgb = rng.integers(0, 256, size=(h, w, 3), dtype=np.uint8)
        out = unpacked(packed(rgb))
        assert out.flags.c_contiguous
        np.testing.assert_array_equal(out, rgb)


def test_the_plain_ground_is_drawn_without_a_world_file(params: VehicleParams) -> None:
    frame = RaycastCamera(DOWN, scene_of(EMPTY, params)).render((0.0, 0.0, 2.0), (0.0, 0.0, 0.0, 1.0))
    assert set(map(tuple, frame.rgb.reshape(-1, 3).tolist())) == {(243, 243, 243), (164, 189, 243)}


def test_the_renderer_draws_each_vehicles_view_from_the_jobs_poses(params: VehicleParams) -> None:
    scene = scene_of(load_scenery("checkerboard"), params)
    cameras = [RaycastCamera(FORWARD, scene), None, RaycastCamera(FORWARD, scene)]
    renderer = RaycastRenderer(cameras)
    bodies = tuple(BodyPose(*pose(float(i), 0.0, 1.0)) for i in range(3))
    renderer.begin(RenderJob(bodies, (0, 2)))
    assert renderer.busy and renderer.renderer is Renderer.RAYCAST
    views = renderer.end()
    poses = [(b.position, b.orientation) for b in bodies]
    for view, i in zip(views, (0, 2), strict=True):
        np.testing.assert_array_equal(view.rgb, cameras[i].render_among(poses, i).rgb)  # type: ignore[union-attr]
    assert not np.array_equal(views[0].rgb, views[1].rgb)


def test_the_renderer_says_what_is_wrong(params: VehicleParams) -> None:
    scene = scene_of(EMPTY, params)
    with pytest.raises(RenderError, match="raycast renderer: no vehicle has a camera"):
        RaycastRenderer([None, None])
    renderer = RaycastRenderer([RaycastCamera(FORWARD, scene), None])
    bodies = (BodyPose(*pose(0.0, 0.0, 1.0)), BodyPose(*pose(1.0, 0.0, 1.0)))
    with pytest.raises(RenderError, match="ended that was never begun"):
        renderer.end()
    with pytest.raises(RenderError, match="vehicle 1 has no camera"):
        renderer.begin(RenderJob(bodies, (1,)))
    renderer.begin(RenderJob(bodies, (0,)))
    with pytest.raises(RenderError, match="begun while the previous one was not ended"):
        renderer.begin(RenderJob(bodies, (0,)))
    renderer.close()
    assert not renderer.busy
