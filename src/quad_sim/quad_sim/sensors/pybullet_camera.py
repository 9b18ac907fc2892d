"""One camera's frames from a PyBullet client: rgb8 colour and REP-118 depth, on TinyRenderer or EGL.

The renderer is chosen once, at construction. TinyRenderer is PyBullet's CPU rasteriser: it
works everywhere and is deterministic (no shadows, a fixed light). EGL is PyBullet's OpenGL
plugin, on whatever the machine has (Mesa's llvmpipe in software, or a GPU); asking for it
where it cannot load is an error, not a silent fall back, so a benchmark says which one ran.

EGL caveats, measured with pybullet 3.2.7: once the plugin is loaded on a client every render
of that client goes through it, whatever renderer flag is passed; it draws only bodies created
after it was loaded; and creating a collision-only GEOM_PLANE body after it crashes the
process. So load it (construct the EGL camera) after the ground plane and before the vehicles
and the scenery, and give the world a visual ground (pybullet_scenery's checkerboard).
"""

from __future__ import annotations

import ctypes.util
import importlib.util
from collections.abc import Sequence

import numpy as np
import pybullet as p

from quad_sim.errors import SimConfigError

from .camera import (
    LIGHT,
    CameraInfo,
    Frame,
    Intrinsics,
    OpticalPose,
    Renderer,
    camera_info,
    intrinsics,
    linear_depth,
    optical_pose,
    projection_matrix,
    view_matrix,
)
from .camera_config import CameraParams

__all__ = ["Frame", "PyBulletCamera", "Renderer", "egl_available", "load_egl"]

# Every frame under the same light (camera.LIGHT: the ray caster shades with it too).
_LIGHT = LIGHT.keywords()
_FLAGS = {Renderer.TINY: p.ER_TINY_RENDERER, Renderer.EGL: p.ER_BULLET_HARDWARE_OPENGL}
_EGL_MODULE = "eglRenderer"


def egl_available() -> bool:
    """Whether PyBullet ships the EGL plugin here and the system has an EGL library for it.

    Without libEGL the plugin is never loaded: what PyBullet does then is not ours to find out
    inside a running world. A driver that still fails to load is refused by load_egl.
    """
    return importlib.util.find_spec(_EGL_MODULE) is not None and ctypes.util.find_library("EGL") is not None


def load_egl(cid: int) -> int:
    """Load the EGL plugin on client ``cid``; SimConfigError if it cannot.

    Loading it again is harmless: PyBullet returns the id it already has.
    """
    spec = importlib.util.find_spec(_EGL_MODULE)
    if ctypes.util.find_library("EGL") is None:
        raise SimConfigError("camera renderer = 'egl' is not available: no libEGL on this system (allowed: 'tiny')")
    if spec is None or spec.origin is None:
        raise SimConfigError(
            "camera renderer = 'egl' is not available: pybullet has no eglRenderer plugin here (allowed: 'tiny')"
        )
    plugin = p.loadPlugin(spec.origin, "_eglRendererPlugin", physicsClientId=cid)
    if plugin < 0:
        raise SimConfigError(
            f"camera renderer = 'egl' is not available: {spec.origin} did not load on client {cid} "
            "(no EGL driver or device?) (allowed: 'tiny')"
        )
    return int(plugin)


class PyBulletCamera:
    """Renders frames of one camera (its params and renderer fixed) on the client ``cid``."""

    def __init__(self, cid: int, params: CameraParams, *, renderer: Renderer = Renderer.TINY) -> None:
        if renderer is Renderer.EGL:
            load_egl(cid)
        self._cid = cid
        self._params = params
        self._renderer = renderer
        self._flag = _FLAGS[renderer]
        self._projection = projection_matrix(params)
        self._intrinsics = intrinsics(params, renderer)
        self._info = camera_info(params, renderer)

    @property
    def renderer(self) -> Renderer:
        """The renderer every frame of this camera comes from."""
        return self._renderer

    @property
    def params(self) -> CameraParams:
        return self._params

    @property
    def intrinsics(self) -> Intrinsics:
        return self._intrinsics

    @property
    def info(self) -> CameraInfo:
        return self._info

    def render(self, position: Sequence[float] | np.ndarray, orientation: Sequence[float] | np.ndarray) -> Frame:
        """The frame of a vehicle at ``position`` (m, world) with ``orientation`` (x, y, z, w)."""
        return self.render_pose(optical_pose(position, orientation, self._params))

    def render_pose(self, pose: OpticalPose) -> Frame:
        """The frame seen from camera_optical at ``pose``."""
        w, h = self._params.width, self._params.height
        _, _, rgba, depth, _ = p.getCameraImage(
            w,
            h,
            viewMatrix=view_matrix(pose),
            projectionMatrix=self._projection,
            renderer=self._flag,
            flags=p.ER_NO_SEGMENTATION_MASK,
            physicsClientId=self._cid,
            **_LIGHT,
        )
        # Without numpy support PyBullet returns flat tuples; asarray covers both.
        rgb = np.ascontiguousarray(np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)[:, :, :3])
        buffer = np.asarray(depth, dtype=np.float32).reshape(h, w)
        return Frame(rgb, linear_depth(buffer, self._params.near, self._params.far), pose)
