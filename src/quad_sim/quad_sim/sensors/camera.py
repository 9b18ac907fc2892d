"""The pinhole camera in numpy: intrinsics, frames, PyBullet's matrices, projection and depth.

No renderer here (pybullet_camera.py renders), so the geometry is tested without one.

Frames (REP-103). base_link is FLU. mount_rpy (ZYX) turns it into the camera body frame,
whose x axis is the viewing direction (FLU again). The optical frame ``camera_optical`` has z
forward, x right, y down; OpenGL's eye frame, which PyBullet's view matrix maps the world
into, has x right, y up and looks along -z.

Pixels follow ROS and OpenCV: (u, v) = (column, row), the centre of pixel (0, 0) at (0, 0),
v down. PyBullet's two renderers sample their pixels at different points (measured, see
``Renderer``), so the principal point depends on the renderer; the focal length does not.

Depth follows REP-118: 32-bit float metres along the optical z axis, which is what OpenGL's
depth buffer holds once linearised. A pixel where nothing lies within [near, far] is +inf:
REP-117's "no return, out of range" (REP-118 defers to it), which tells it apart from NaN,
an invalid measurement that this camera never makes. depth_image_proc drops both the same way.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from quad_msgs_bridge.rotations import euler_to_matrix
from quad_sim.state import rotation_matrix

from .camera_config import CameraParams

OPTICAL_FRAME = "camera_optical"
# Columns: the optical axes x (right), y (down), z (forward) in the camera body frame (FLU).
BODY_TO_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
# Optical -> OpenGL eye axes: x stays, y and z turn round.
_OPTICAL_TO_GL = np.diag([1.0, -1.0, -1.0])


class Renderer(enum.Enum):
    """PyBullet's renderers, with where each samples pixel (column i, row j) in OpenGL window coordinates.

    Measured by moving an edge across a pixel until it flips (docs/sensors-and-aerodynamics.md):
    TinyRenderer samples at (i, H - 1 - j), the pixel's corner; EGL (OpenGL) at the pixel
    centre (i + 0.5, H - j - 0.5). Hence cx = W/2, cy = H/2 - 1 for TINY and the usual
    cx = (W - 1)/2, cy = (H - 1)/2 for EGL: half a pixel apart on each axis.
    """

    TINY = "tiny"
    EGL = "egl"
    # The ray caster (raycast.py): TinyRenderer's pixels, so its sampling points too.
    RAYCAST = "raycast"


# The camera's renderer when none is asked for: the one source WorldSpec, sim_node's parameter and
# fly's option read (issue 22: fast enough to test with; TinyRenderer stays its reference).
DEFAULT_RENDERER = Renderer.RAYCAST

# (cx - W/2, cy - H/2) per renderer, from the sampling points above.
_PRINCIPAL_OFFSET = {Renderer.TINY: (0.0, -1.0), Renderer.EGL: (-0.5, -0.5), Renderer.RAYCAST: (0.0, -1.0)}


@dataclass(frozen=True)
class Light:
    """A fixed light, so that nothing about a frame depends on anything but the scene and the pose:
    from above and a little from the south-west, so that a box's faces differ in shade. PyBullet
    takes it as keywords of getCameraImage; the ray caster shades with the same numbers."""

    direction: tuple[float, float, float] = (0.4, 0.3, 1.0)  # towards the light, world
    colour: tuple[float, float, float] = (1.0, 1.0, 1.0)
    distance: float = 100.0  # m, for PyBullet's shadow map (no shadows are drawn)
    ambient: float = 0.6
    diffuse: float = 0.35
    specular: float = 0.05

    def keywords(self) -> dict[str, object]:
        return {
            "lightDirection": list(self.direction),
            "lightColor": list(self.colour),
            "lightDistance": self.distance,
            "lightAmbientCoeff": self.ambient,
            "lightDiffuseCoeff": self.diffuse,
            "lightSpecularCoeff": self.specular,
            "shadow": 0,
        }


LIGHT = Light()


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics in pixels (ROS/OpenCV convention: pixel centres at integers)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @property
    def k(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


def intrinsics(params: CameraParams, renderer: Renderer = Renderer.TINY) -> Intrinsics:
    """K for the image PyBullet renders with projection_matrix(params) on ``renderer``.

    OpenGL maps the eye frame to [-1, 1] across the full image, so f = (W / 2) / tan(hfov / 2);
    with square pixels fy = fx, and (H / 2) / tan(vfov / 2) gives the same number.
    """
    fx = 0.5 * params.width / math.tan(0.5 * params.horizontal_fov)
    dx, dy = _PRINCIPAL_OFFSET[renderer]
    return Intrinsics(params.width, params.height, fx, fx, 0.5 * params.width + dx, 0.5 * params.height + dy)


@dataclass(frozen=True)
class CameraInfo:
    """What sensor_msgs/CameraInfo carries, as plain tuples in its row-major order.

    plumb_bob with zero distortion: the renderer is an ideal pinhole. r is the identity and p
    is [K | 0]: a monocular camera, already rectified.
    """

    width: int
    height: int
    k: tuple[float, ...]  # 9
    p: tuple[float, ...]  # 12
    d: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)
    r: tuple[float, ...] = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    distortion_model: str = "plumb_bob"
    frame_id: str = OPTICAL_FRAME

    @property
    def K(self) -> np.ndarray:  # capital, as in the message and the literature
        return np.array(self.k).reshape(3, 3)

    @property
    def P(self) -> np.ndarray:
        return np.array(self.p).reshape(3, 4)


def camera_info(params: CameraParams, renderer: Renderer = Renderer.TINY) -> CameraInfo:
    k = intrinsics(params, renderer).k
    p = np.hstack([k, np.zeros((3, 1))])
    return CameraInfo(params.width, params.height, tuple(k.ravel().tolist()), tuple(p.ravel().tolist()))


@dataclass(frozen=True, eq=False)
class OpticalPose:
    """camera_optical in the world: its origin (m) and world_R_optical (columns: its x, y, z axes)."""

    position: np.ndarray
    rotation: np.ndarray


@dataclass(frozen=True, eq=False)
class Frame:
    """One rendered frame: rgb (H, W, 3) uint8, depth (H, W) float32 m (+inf: nothing within far), and the pose."""

    rgb: np.ndarray
    depth: np.ndarray
    pose: OpticalPose


def mount_rotation(params: CameraParams) -> np.ndarray:
    """base_link_R_optical: the mount's ZYX angles, then the optical axes."""
    roll, pitch, yaw = params.mount_rpy
    return euler_to_matrix(roll, pitch, yaw) @ BODY_TO_OPTICAL


def optical_pose(
    position: Sequence[float] | np.ndarray, orientation: Sequence[float] | np.ndarray, params: CameraParams
) -> OpticalPose:
    """camera_optical for a vehicle at ``position`` (m, world) with ``orientation`` (x, y, z, w, body -> world)."""
    q = np.asarray(orientation, dtype=float)
    world_r_base = rotation_matrix(q / np.linalg.norm(q))
    origin = np.asarray(position, dtype=float) + world_r_base @ np.asarray(params.mount_position)
    return OpticalPose(origin, world_r_base @ mount_rotation(params))


def view_matrix(pose: OpticalPose) -> tuple[float, ...]:
    """World -> OpenGL eye as PyBullet's getCameraImage takes it: 16 floats, column-major."""
    world_r_gl = pose.rotation @ _OPTICAL_TO_GL
    view = np.eye(4)
    view[:3, :3] = world_r_gl.T
    view[:3, 3] = -world_r_gl.T @ pose.position
    return tuple(view.T.ravel().tolist())


def projection_matrix(params: CameraParams) -> tuple[float, ...]:
    """gluPerspective as p.computeProjectionMatrixFOV builds it: 16 floats, column-major.

    PyBullet's function takes the VERTICAL fov (in deg) and the aspect ratio. Built here
    rather than asked of PyBullet so that the model needs no client; a test checks that the
    two agree.
    """
    n, f = params.near, params.far
    sy = 1.0 / math.tan(0.5 * params.vertical_fov)
    sx = sy * params.height / params.width
    proj = np.zeros((4, 4))
    proj[0, 0], proj[1, 1] = sx, sy
    proj[2, 2], proj[2, 3] = (f + n) / (n - f), 2.0 * f * n / (n - f)
    proj[3, 2] = -1.0
    return tuple(proj.T.ravel().tolist())


def to_optical(points_world: np.ndarray, pose: OpticalPose) -> np.ndarray:
    """(N, 3) world points in camera_optical."""
    pts = np.asarray(points_world, dtype=float).reshape(-1, 3)
    return (pts - pose.position) @ pose.rotation


def project(points_world: np.ndarray, pose: OpticalPose, camera: Intrinsics) -> np.ndarray:
    """(N, 2) pixel coordinates (u, v) of world points through K; NaN for points not in front (z <= 0).

    Points outside the image still get their (u, v): whether they fall on it is the caller's question.
    """
    xyz = to_optical(points_world, pose)
    z = xyz[:, 2]
    ahead = z > 0.0
    safe = np.where(ahead, z, 1.0)
    uv = np.column_stack([camera.fx * xyz[:, 0] / safe + camera.cx, camera.fy * xyz[:, 1] / safe + camera.cy])
    uv[~ahead] = np.nan
    return uv


# Where nothing is hit the buffer keeps its clear value, the far plane: 1.0 on EGL, but on
# TinyRenderer a value rounded to a float32 step or two below 1 (measured: 1 - 2**-23 with
# near 0.05 m, far 50 m; 1.0 with others). Values this close to 1 count as no hit; for those
# near and far planes that turns the last 2.4 cm before far into +inf too.
NO_HIT_BUFFER = 1.0 - 2.0**-21  # eight float32 steps below 1


def linear_depth(buffer: np.ndarray, near: float, far: float) -> np.ndarray:
    """OpenGL depth buffer values in [0, 1] -> float32 metres along the optical axis; +inf where nothing is hit.

    The buffer holds the window depth of z_ndc = (f + n)/(f - n) - 2 f n / ((f - n) z), which
    inverts to z = f n / (f - (f - n) d). Computed in float64: near the far plane the float32
    buffer's steps are coarse, and rounding them again would make them coarser.
    """
    d = np.asarray(buffer, dtype=np.float64)
    with np.errstate(divide="ignore"):
        depth = far * near / (far - (far - near) * d)
    depth[d >= NO_HIT_BUFFER] = np.inf
    return depth.astype(np.float32)


def depth_buffer(depth: np.ndarray, near: float, far: float) -> np.ndarray:
    """The inverse of linear_depth: what the renderer writes for a surface at ``depth`` m (+inf -> 1)."""
    z = np.asarray(depth, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        d = far * (z - near) / (z * (far - near))
    return np.where(np.isinf(z), 1.0, d)
