"""A camera that casts one ray per pixel through the scene's boxes, cylinders and ground: numpy, no PyBullet.

TinyRenderer spends about half a microsecond per pixel it fills (the ground fills most of them),
so a 320x240 frame costs tens of milliseconds. Every shape here is a box, a cylinder or a
plane (raycast_scene.py), whose ray intersections are closed-form, so this camera computes
each pixel in a few vectorised operations, over the screen rectangle each shape can cover.

It reproduces TinyRenderer's pixels, not an idealised camera's, so that either renderer can
stand for the other (test/quad_sim/sensors/test_raycast.py measures how many pixels differ):

- pixel (u, v) is sampled where TinyRenderer samples it (camera.Renderer: the pixel's
  corner), so the intrinsics are TinyRenderer's;
- the colour is TinyRenderer's fragment shader in float32: ambient a c + (d max(n.l, 0) +
  s max(r_z, 0)^2) c, truncated to 8 bits, where l is the fixed light (camera.LIGHT),
  r the light reflected about the normal n, and 2 the exponent PyBullet uses without a
  specular map; flat faces for boxes and meshes, smooth normals for cylinders;
- textures repeat the way TinyRenderer's do: the fraction of (u, v) times the size, truncated;
- depth is the distance along the optical axis to the first surface within [near, far],
  +inf where there is none, like the depth pybullet_camera linearises; where nothing is hit
  the colour is TinyRenderer's clear colour, white.

What differs: a few pixels on silhouettes and texel edges, where the two round differently,
and a cylinder's outline (TinyRenderer draws the hull PyBullet tessellates it into).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence

import numpy as np

from quad_sim.state import rotation_matrix

from .camera import LIGHT, CameraInfo, Frame, Intrinsics, OpticalPose, Renderer, camera_info, intrinsics, optical_pose
from .camera_config import CameraParams
from .raycast_scene import Cylinder, Ground, Scene, Slab
from .render_backend import RenderError, RenderJob, View

__all__ = ["RaycastCamera", "RaycastRenderer", "packed", "shade_lut", "shaded"]

_F = np.float32
_L = np.asarray(LIGHT.direction, dtype=np.float64)
_L = (_L / np.linalg.norm(_L)).astype(_F)
_AMBIENT = _F(LIGHT.ambient)
_DIFFUSE = _F(LIGHT.diffuse)
_SPECULAR = _F(LIGHT.specular)
_LEVELS = np.arange(256, dtype=_F)
# A slab's faces in the order face_index gives them: -x, +x, -y, +y, -z, +z.
_FACE_NORMALS = np.array([[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0], [0, 0, -1], [0, 0, 1]], dtype=float)
_TOP = 5

Vector = Sequence[float] | np.ndarray
Bodies = Sequence[tuple[Vector, Vector]]  # per vehicle: position (m), orientation (x, y, z, w)


def _light_factor(nx: np.ndarray, ny: np.ndarray, nz: np.ndarray) -> np.ndarray:
    """d max(n.l, 0) + s max(r_z, 0)^2 for unit normals (float32), r = 2 (n.l) n - l normalised."""
    nl = nx * _L[0] + ny * _L[1] + nz * _L[2]
    twice = nl * _F(2.0)
    rx, ry, rz = nx * twice - _L[0], ny * twice - _L[1], nz * twice - _L[2]
    rz = rz / np.sqrt(rx * rx + ry * ry + rz * rz)
    spec = np.maximum(rz, _F(0.0)) ** 2
    return _DIFFUSE * np.maximum(nl, _F(0.0)) + _SPECULAR * spec


def shade_lut(normal: Sequence[float] | np.ndarray) -> np.ndarray:
    """(256,) uint8: what TinyRenderer makes of each 8-bit level on a flat face of world ``normal``."""
    n = np.asarray(normal, dtype=np.float64)
    n = (n / np.linalg.norm(n)).astype(_F)
    k = _light_factor(n[0:1], n[1:2], n[2:3])[0]
    return np.minimum(_AMBIENT * _LEVELS + k * _LEVELS, _F(255.0)).astype(np.uint8)


def shaded(colour: np.ndarray, nx: np.ndarray, ny: np.ndarray, nz: np.ndarray) -> np.ndarray:
    """(N, 3) uint8: the start colour (3,) uint8 under per-pixel unit normals (smooth shading)."""
    k = _light_factor(nx.astype(_F), ny.astype(_F), nz.astype(_F))[:, None]
    c = colour.astype(_F)[None, :]
    return np.minimum(_AMBIENT * c + k * c, _F(255.0)).astype(np.uint8)


def packed(rgb: np.ndarray) -> np.ndarray:
    """(..., 3) uint8 -> (...) uint32 with the bytes r, g, b, 0 in memory order: one store per pixel."""
    rgba = np.zeros((*rgb.shape[:-1], 4), dtype=np.uint8)
    rgba[..., :3] = rgb
    return rgba.view(np.uint32)[..., 0]


_WHITE = packed(np.array([255, 255, 255], dtype=np.uint8))


def unpacked(rgbx: np.ndarray) -> np.ndarray:
    """(H, W) packed -> (H, W, 3) uint8, contiguous.

    Copying 3 bytes of every 4 is slow in numpy (a strided byte copy); on a little-endian machine
    every 4 pixels are 3 words instead, shifted together, when the pixel count divides by 4.
    """
    h, w = rgbx.shape
    if sys.byteorder != "little" or (h * w) % 4:
        return np.ascontiguousarray(rgbx.view(np.uint8).reshape(h, w, 4)[:, :, :3])
    q = rgbx.reshape(-1, 4)
    out = np.empty((q.shape[0], 3), dtype=np.uint32)
    p0, p1, p2, p3 = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    np.bitwise_or(p0, p1 << 24, out=out[:, 0])
    np.bitwise_or(p1 >> 8, p2 << 16, out=out[:, 1])
    np.bitwise_or(p2 >> 16, p3 << 8, out=out[:, 2])
    return out.view(np.uint8).reshape(h, w, 3)


def _texel_index(u: np.ndarray, n: int) -> np.ndarray:
    """TinyRenderer's repeat: the fraction of u (modf, plus 1 below 0) times n, truncated, at most n - 1.

    u - floor(u) is that fraction to the bit: below 0 both are u - trunc(u) + 1 exactly, rounded once.
    """
    f = u - np.floor(u)
    f *= _F(n)
    index = f.astype(np.intp)
    np.minimum(index, n - 1, out=index)
    return index


def _flat_texture(lut: np.ndarray, texture: np.ndarray) -> tuple[np.ndarray, tuple[int, int]]:
    """A texture shaded by ``lut`` and packed, one row after the other from the bottom (TinyRenderer
    flips a texture as it loads it and counts rows from there), and its (rows, columns)."""
    rows, columns, _ = texture.shape
    return packed(lut[texture[::-1]]).ravel(), (rows, columns)


class _Placed:
    """A shape where it is in this frame: centre and rotation in the world, its face colours shaded."""

    __slots__ = ("centre", "corners", "face_rgb", "rotation", "shape", "top_rgb", "top_size")

    def __init__(self, shape: Slab | Cylinder, centre: np.ndarray, rotation: np.ndarray) -> None:
        self.shape = shape
        self.centre = centre
        self.rotation = rotation
        extent = shape.half if isinstance(shape, Slab) else np.array([shape.radius, shape.radius, shape.half_length])
        self.corners = _CORNERS * extent @ rotation.T + centre  # (8, 3): its bounding box, world
        self.face_rgb: np.ndarray | None = None  # (6,) packed, in _FACE_NORMALS' order
        self.top_rgb: np.ndarray | None = None  # the +z face's texture, shaded and packed, flat
        self.top_size = (0, 0)
        if isinstance(shape, Slab):
            n = (_FACE_NORMALS @ rotation.T).T
            self.face_rgb = packed(shaded(shape.colour, n[0], n[1], n[2]))
            if shape.top_texture is not None:
                self.top_rgb, self.top_size = _flat_texture(shade_lut(n[:, _TOP]), shape.top_texture)


class RaycastCamera:
    """Renders frames of one camera (its params fixed) in a Scene; a FrameSource like PyBulletCamera."""

    def __init__(self, params: CameraParams, scene: Scene) -> None:
        self._params = params
        self._scene = scene
        self._intrinsics = intrinsics(params, Renderer.RAYCAST)
        self._info = camera_info(params, Renderer.RAYCAST)
        k = self._intrinsics
        # The optical ray of pixel (u, v) is (du[u], dv[v], 1): its length along the optical axis is 1,
        # so the distance t along it to a surface is the surface's depth.
        self._du = ((np.arange(params.width) - k.cx) / k.fx).astype(_F)
        self._dv = ((np.arange(params.height) - k.cy) / k.fy).astype(_F)
        self._ground: Ground | None = scene.ground
        self._ground_rgb: np.ndarray | None
        self._ground_size: tuple[int, int]
        self._ground_rgb, self._ground_size = (
            (None, (0, 0)) if scene.ground is None else _flat_texture(shade_lut((0.0, 0.0, 1.0)), scene.ground.texture)
        )
        self._static = [_Placed(s, s.centre, s.rotation) for s in scene.shapes]

    @property
    def renderer(self) -> Renderer:
        return Renderer.RAYCAST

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
        """The frame of a lone vehicle at ``position`` (m, world) with ``orientation`` (x, y, z, w)."""
        return self.render_among([(position, orientation)], 0)

    def render_among(self, bodies: Bodies, index: int) -> Frame:
        """The frame of vehicle ``index`` among ``bodies`` (every vehicle's pose; each is in the scene)."""
        position, orientation = bodies[index]
        pose = optical_pose(position, orientation, self._params)
        placed = list(self._static)
        for p, q in bodies:
            qa = np.asarray(q, dtype=float)
            world_r_base = rotation_matrix(qa / np.linalg.norm(qa))
            origin = np.asarray(p, dtype=float)
            for shape in self._scene.vehicle:
                placed.append(_Placed(shape, origin + world_r_base @ shape.centre, world_r_base @ shape.rotation))
        return self._render(pose, placed)

    def _render(self, pose: OpticalPose, placed: list[_Placed]) -> Frame:
        h, w = self._params.height, self._params.width
        depth = np.full((h, w), np.inf, dtype=_F)
        rgb = np.full((h, w), _WHITE, dtype=np.uint32)  # packed: one store per pixel
        r = pose.rotation.astype(_F)
        if self._ground is not None:
            self._draw_ground(pose, r, rgb, depth)
        rects, corners = self._rects(placed, pose)
        for item, rect, box in zip(placed, rects, corners, strict=True):
            if rect is None:
                continue
            if isinstance(item.shape, Slab):
                self._draw_slab(item, item.shape, pose, box, rgb, depth)
            else:
                self._draw_cylinder(item, item.shape, pose, rect, rgb, depth)
        return Frame(unpacked(rgb), depth, pose)

    def _world_dir(self, r: np.ndarray, row: int) -> np.ndarray:
        """Component ``row`` of every pixel's world ray: (H, W)."""
        return r[row, 0] * self._du[None, :] + (r[row, 1] * self._dv[:, None] + r[row, 2])

    def _draw_ground(self, pose: OpticalPose, r: np.ndarray, rgb: np.ndarray, depth: np.ndarray) -> None:
        ground, texture = self._ground, self._ground_rgb
        assert ground is not None and texture is not None
        near, far = _F(self._params.near), _F(self._params.far)
        o = pose.position
        with np.errstate(divide="ignore", invalid="ignore"):
            t = _F(-o[2]) / self._world_dir(r, 2)
        hit = (t >= near) & (t <= far)
        # Where the ray misses, t may be inf or NaN: 0 instead keeps x and y finite, so every
        # texel index below is in range, and those pixels are not drawn.
        t_hit = np.where(hit, t, _F(0.0))
        half, scale = _F(ground.half_side), _F(1.0 / ground.tile)
        x = self._world_dir(r, 0)
        x *= t_hit
        x += _F(o[0])
        y = self._world_dir(r, 1)
        y *= t_hit
        y += _F(o[1])
        hit &= (np.abs(x) <= half) & (np.abs(y) <= half)
        x *= scale
        y *= scale
        th, tw = self._ground_size
        index = _texel_index(y, th)
        index *= tw
        index += _texel_index(x, tw)
        np.copyto(rgb, texture[index], where=hit)
        np.copyto(depth, t_hit, where=hit)

    def _rects(self, placed: list[_Placed], pose: OpticalPose) -> tuple[list[tuple[slice, slice] | None], np.ndarray]:
        """The pixels each shape's bounding box can cover (None: none), all boxes projected at once,
        and the boxes' corners in the camera frame (N, 8, 3).

        A box reaching behind the near plane (the camera's own vehicle) is cut at it first, so it
        costs only what it can show."""
        p = (np.stack([item.corners for item in placed]) - pose.position) @ pose.rotation
        near = self._params.near
        ahead = p[:, :, 2] >= near
        k = self._intrinsics
        with np.errstate(divide="ignore", invalid="ignore"):
            u = k.fx * p[:, :, 0] / p[:, :, 2] + k.cx
            v = k.fy * p[:, :, 1] / p[:, :, 2] + k.cy
        bounds = np.stack([u.min(axis=1), u.max(axis=1), v.min(axis=1), v.max(axis=1)], axis=1)
        whole = ahead.all(axis=1)
        rects: list[tuple[slice, slice] | None] = []
        for i in range(len(placed)):
            if whole[i]:
                rects.append(self._clipped(*bounds[i]))
            elif ahead[i].any():
                rects.append(self._cut_at_near(p[i], _EDGES))
            else:
                rects.append(None)
        return rects, p

    def _cut_at_near(self, p: np.ndarray, edges: np.ndarray) -> tuple[slice, slice] | None:
        """The rect of a polyhedron's points (n, 3 in the camera frame) with ``edges`` (m, 2) cut at
        the near plane: its points ahead and the points where its edges cross the plane."""
        near = self._params.near
        ahead = p[:, 2] >= near
        if not ahead.any():
            return None
        if not ahead.all():
            a, b = p[edges[:, 0]], p[edges[:, 1]]
            crossing = (a[:, 2] >= near) != (b[:, 2] >= near)
            a, b = a[crossing], b[crossing]
            s = (near - a[:, 2]) / (b[:, 2] - a[:, 2])
            p = np.vstack([p[ahead], a + s[:, None] * (b - a)])
        k = self._intrinsics
        u = k.fx * p[:, 0] / p[:, 2] + k.cx
        v = k.fy * p[:, 1] / p[:, 2] + k.cy
        return self._clipped(u.min(), u.max(), v.min(), v.max())

    def _clipped(self, u0: float, u1: float, v0: float, v1: float) -> tuple[slice, slice] | None:
        h, w = self._params.height, self._params.width
        c0, c1 = max(math.floor(u0), 0), min(math.ceil(u1) + 1, w)
        r0, r1 = max(math.floor(v0), 0), min(math.ceil(v1) + 1, h)
        if c0 >= c1 or r0 >= r1:
            return None
        return slice(r0, r1), slice(c0, c1)

    @staticmethod
    def _local_frame(item: _Placed, pose: OpticalPose) -> tuple[np.ndarray, np.ndarray]:
        """The camera's origin in the shape's frame, and the rotation from the optical frame to it."""
        origin = (item.rotation.T @ (pose.position - item.centre)).astype(_F)
        return origin, (pose.rotation.T @ item.rotation).astype(_F)

    def _rays(self, a: np.ndarray, rect: tuple[slice, slice]) -> list[np.ndarray]:
        """The rect's ray directions (each component (rows, columns)) rotated by ``a``."""
        du, dv = self._du[None, rect[1]], self._dv[rect[0], None]
        return [a[0, j] * du + (a[1, j] * dv + a[2, j]) for j in range(3)]

    def _draw_slab(
        self,
        item: _Placed,
        slab: Slab,
        pose: OpticalPose,
        box: np.ndarray,
        rgb: np.ndarray,
        depth: np.ndarray,
    ) -> None:
        """Face by face: a box seen from outside shows at most the three faces whose outward side
        the camera is on, and they do not overlap on screen, so each is drawn over its own rect
        with its own colour, and a ray's t is that face's plane's."""
        origin, a = self._local_frame(item, pose)
        near, far = _F(self._params.near), _F(self._params.far)
        half = slab.half.astype(_F)
        assert item.face_rgb is not None
        for axis in range(3):
            if abs(float(origin[axis])) <= float(half[axis]):
                continue  # the camera is between this pair of faces' planes: it sees neither
            side = 1 if origin[axis] > 0 else 0
            face = 2 * axis + side
            rect = self._cut_at_near(box[_FACE_CORNERS[face]], _FACE_EDGES)
            if rect is None:
                continue
            d = self._rays(a, rect)
            plane = half[axis] if side else -half[axis]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (plane - origin[axis]) * (_F(1.0) / d[axis])
            sub_depth = depth[rect]
            hit = (t >= near) & (t <= far) & (t < sub_depth)
            across = [j for j in range(3) if j != axis]
            points = []
            for j in across:
                x = d[j] * t
                x += origin[j]
                with np.errstate(invalid="ignore"):
                    hit &= np.abs(x) <= half[j]
                points.append(x)
            if not hit.any():
                continue
            sub_rgb = rgb[rect]
            if face == _TOP and item.top_rgb is not None:
                u = (points[0][hit] + half[0]) * _F(0.5 / slab.half[0])
                v = (points[1][hit] + half[1]) * _F(0.5 / slab.half[1])
                th, tw = item.top_size
                sub_rgb[hit] = item.top_rgb[_texel_index(v, th) * tw + _texel_index(u, tw)]
            else:
                sub_rgb[hit] = item.face_rgb[face]
            np.copyto(sub_depth, t, where=hit)

    def _draw_cylinder(
        self,
        item: _Placed,
        cylinder: Cylinder,
        pose: OpticalPose,
        rect: tuple[slice, slice],
        rgb: np.ndarray,
        depth: np.ndarray,
    ) -> None:
        o, turn = self._local_frame(item, pose)
        d = self._rays(turn, rect)
        radius2, half = _F(cylinder.radius**2), _F(cylinder.half_length)
        near, far = _F(self._params.near), _F(self._params.far)
        with np.errstate(divide="ignore", invalid="ignore"):
            a = d[0] * d[0] + d[1] * d[1]
            b = o[0] * d[0] + o[1] * d[1]  # half the linear coefficient
            c = o[0] * o[0] + o[1] * o[1] - radius2
            root = np.sqrt(np.maximum(b * b - a * c, _F(0.0)))
            t_side = (-b - root) / a
            on_side = (b * b - a * c >= 0) & (np.abs(o[2] + t_side * d[2]) <= half) & (t_side >= near)
            t = np.where(on_side, t_side, _F(np.inf))
            if abs(float(o[2])) > half:  # a cap can be seen only from beyond its plane
                cap = half if o[2] > 0 else -half
                t_cap = (cap - o[2]) / d[2]
                x, y = o[0] + t_cap * d[0], o[1] + t_cap * d[1]
                on_cap = (x * x + y * y <= radius2) & (t_cap >= near)
                t = np.where(on_cap & (t_cap < t), t_cap, t)
        sub_depth = depth[rect]
        hit = (t <= far) & (t < sub_depth)
        if not hit.any():
            return
        th = t[hit]
        local = [o[j] + th * d[j][hit] for j in range(3)]
        norm = np.sqrt(local[0] ** 2 + local[1] ** 2 + local[2] ** 2)
        n = item.rotation @ np.stack([local[0] / norm, local[1] / norm, local[2] / norm])
        sub_rgb = rgb[rect]
        sub_rgb[hit] = packed(shaded(cylinder.colour, n[0], n[1], n[2]))
        sub_depth[hit] = th


_CORNERS = np.array([[x, y, z] for x in (-1.0, 1.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)])
# The box's 12 edges: the corner pairs that differ in one coordinate.
_EDGES = np.array([(i, j) for i in range(8) for j in range(i + 1, 8) if np.sum(_CORNERS[i] != _CORNERS[j]) == 1])
# Each face's 4 corners (in _FACE_NORMALS' order) and, in those 4, its edges.
_FACE_CORNERS = [np.flatnonzero(_CORNERS[:, f // 2] == (1.0 if f % 2 else -1.0)) for f in range(6)]
_FACE_EDGES = np.array([(0, 1), (1, 3), (3, 2), (2, 0)])


class RaycastRenderer:
    """ViewRenderer of RaycastCameras: draws a job's views at ``begin`` from the job's own poses.

    ``cameras[i]`` is vehicle i's camera (None: it has none). Unlike the in-process PyBullet
    reference it reads every body's pose from the job, so it needs no physics client: in this
    process or in a render worker (world/render_worker.py) it draws the same pixels.
    """

    def __init__(self, cameras: Sequence[RaycastCamera | None]) -> None:
        if not any(c is not None for c in cameras):
            raise RenderError("raycast renderer: no vehicle has a camera")
        self._cameras = list(cameras)
        self._done: list[View] | None = None

    @property
    def renderer(self) -> Renderer:
        return Renderer.RAYCAST

    @property
    def busy(self) -> bool:
        return self._done is not None

    def begin(self, job: RenderJob) -> None:
        if self._done is not None:
            raise RenderError("render job begun while the previous one was not ended")
        bodies = [(b.position, b.orientation) for b in job.bodies]
        views = []
        for i in job.cameras:
            camera = self._cameras[i] if i < len(self._cameras) else None
            if camera is None:
                raise RenderError(f"render job: vehicle {i} has no camera")
            frame = camera.render_among(bodies, i)
            views.append(View(frame.rgb, frame.depth))
        self._done = views

    def end(self) -> list[View]:
        if self._done is None:
            raise RenderError("render job ended that was never begun")
        views, self._done = self._done, None
        return views

    def close(self) -> None:
        self._done = None
