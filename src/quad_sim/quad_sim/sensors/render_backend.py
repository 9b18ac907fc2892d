"""Where a step's camera views are rendered: the small interface, and the in-process reference.

A job is the pose of every vehicle body at one step (each vehicle may be in another's view)
and which vehicles' cameras to render. ``begin`` starts it, ``end`` waits for its frames; at
most one job is in flight per renderer, and the caller (world/cameras.py) decides at which step
``end`` is called, so that a frame's publication never depends on how fast it was drawn.

InProcessRenderer draws on the physics client itself, at ``begin``, so it must be called while
the bodies are at the job's poses (right after the step): it is the reference the render worker
(world/render_worker.py) is tested against, frame by frame, for identical bytes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from quad_sim.errors import SimError

from .camera import Renderer
from .camera_config import CameraParams

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


class RenderError(SimError):
    """A renderer that cannot deliver a frame (its worker gone, a job begun twice)."""


@dataclass(frozen=True)
class BodyPose:
    """One vehicle body: position (m, world) and orientation (x, y, z, w, body -> world)."""

    position: Vec3
    orientation: Quat


@dataclass(frozen=True)
class RenderJob:
    """Every vehicle body at one step, and the vehicles (indices) whose camera views to draw."""

    bodies: tuple[BodyPose, ...]
    cameras: tuple[int, ...]

    def __post_init__(self) -> None:
        bad = [i for i in self.cameras if not 0 <= i < len(self.bodies)]
        if bad:
            raise RenderError(f"render job: cameras {bad} name no vehicle (there are {len(self.bodies)})")


@dataclass(frozen=True, eq=False)
class View:
    """A rendered view: rgb (H, W, 3) uint8 and depth (H, W) float32 m, REP-118."""

    rgb: np.ndarray
    depth: np.ndarray


class ViewRenderer(Protocol):
    """Renders jobs; ``end`` returns one View per camera of the job begun last, in its order."""

    @property
    def renderer(self) -> Renderer: ...

    @property
    def busy(self) -> bool: ...

    def begin(self, job: RenderJob) -> None: ...

    def end(self) -> list[View]: ...

    def close(self) -> None: ...


class _Pixels(Protocol):
    @property
    def rgb(self) -> np.ndarray: ...

    @property
    def depth(self) -> np.ndarray: ...


class _Camera(Protocol):
    @property
    def renderer(self) -> Renderer: ...

    @property
    def params(self) -> CameraParams: ...

    def render(self, position: Sequence[float], orientation: Sequence[float]) -> _Pixels: ...


class InProcessRenderer:
    """The reference: each vehicle's own camera (pybullet_camera.PyBulletCamera) on the physics client.

    ``cameras[i]`` is vehicle i's camera (None: it has none). The bodies are where the physics
    left them, so ``job.bodies`` is not applied, only read for each camera's pose.
    """

    def __init__(self, cameras: Sequence[_Camera | None]) -> None:
        present = [c for c in cameras if c is not None]
        if not present:
            raise RenderError("in-process renderer: no vehicle has a camera")
        self._cameras = list(cameras)
        self._renderer = present[0].renderer
        self._done: list[View] | None = None

    @property
    def renderer(self) -> Renderer:
        return self._renderer

    @property
    def busy(self) -> bool:
        return self._done is not None

    def begin(self, job: RenderJob) -> None:
        if self._done is not None:
            raise RenderError("render job begun while the previous one was not ended")
        views = []
        for i in job.cameras:
            camera = self._cameras[i]
            if camera is None:
                raise RenderError(f"render job: vehicle {i} has no camera")
            body = job.bodies[i]
            frame = camera.render(body.position, body.orientation)
            views.append(View(frame.rgb, frame.depth))
        self._done = views

    def end(self) -> list[View]:
        if self._done is None:
            raise RenderError("render job ended that was never begun")
        views, self._done = self._done, None
        return views

    def close(self) -> None:
        self._done = None
