"""Every vehicle's camera frames over a run: which step renders each, and which step publishes it.

ROS-free, so the schedule is tested without a graph. A frame is due on its step (the
schedule of sensors/camera_sensor.py) and is rendered from the state of that step, every
vehicle body where it was then. It is published ``delay_steps`` steps later, stamped with its
own step: the delay is fixed by the configuration, never by how fast the frame was drawn, so
a run's messages stay the same, bit for bit, on a slow machine and a fast one. At the
publishing step the simulator waits for the renderer if it is not done.

- No worker (``camera_workers`` 0): the in-process renderer draws on the physics client at the
  frame's step and the delay is 0, as the camera always did: the reference.
- W workers: frames go to them in turn, and the delay is the fewest steps between a frame and
  the W-th after it (16 at 30 Hz on the 2 ms step with one worker), so each worker holds at
  most one frame and renders it while the simulator steps the physics. (Should a worker be
  needed again before its frame's step, as when a run's first frame is not on step 0, that
  frame is collected early and still published on its step.)

The end of a run publishes the frames still in flight (``drain``), at its last step. A camera
with image noise gets it as its frame is published (sensors/image_noise.py), in frame order, so
the noise too is the same whatever renders the frames.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from quad_msgs_bridge.frame_steps import publication_delay
from quad_sim.errors import SimConfigError
from quad_sim.sensors.camera import Renderer
from quad_sim.sensors.camera_sensor import CameraFrame, CameraSensor
from quad_sim.sensors.image_noise import ImageNoise, image_noises
from quad_sim.sensors.render_backend import BodyPose, InProcessRenderer, RenderJob, View, ViewRenderer
from quad_sim.state import RigidBodyState

from .factory import BuiltWorld, WorldSpec

MAX_WORKERS = 8


@dataclass
class _InFlight:
    publish_tick: int
    stamp_ns: int
    cameras: tuple[int, ...]
    renderer: ViewRenderer
    views: list[View] | None = None  # collected before its step when its renderer was needed again


def check_workers(value: object) -> int:
    """camera_workers: an integer in [0, MAX_WORKERS]; SimConfigError naming it otherwise."""
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= MAX_WORKERS:
        raise SimConfigError(f"camera_workers must be an integer in [0, {MAX_WORKERS}], got {value!r}")
    return value


def delay_steps(rate: float, sensor_period_ns: int, workers: int) -> int:
    """Steps from a frame's own step to its publication: the contract's
    (quad_msgs_bridge.frame_steps.publication_delay), which the nodes that wait for a frame's
    answer read too: 0 in process, with W workers the fewest steps between frame k and k + W."""
    return publication_delay(rate, sensor_period_ns, workers)


class CameraPipeline:
    """The frames of ``cameras`` (per vehicle, None: none), rendered by ``renderers`` in turn."""

    def __init__(
        self,
        cameras: Sequence[CameraSensor | None],
        renderers: Sequence[ViewRenderer],
        *,
        delay_steps: int,
        sensor_period_ns: int,
        noises: Sequence[ImageNoise | None] = (),
    ) -> None:
        if not renderers:
            raise SimConfigError("camera pipeline: no renderer")
        if delay_steps < 0:
            raise SimConfigError(f"camera pipeline: delay_steps must be >= 0, got {delay_steps}")
        self._cameras = list(cameras)
        self._renderers = list(renderers)
        self._delay = delay_steps
        self._period_ns = sensor_period_ns
        self._in_flight: deque[_InFlight] = deque()
        self._jobs = 0
        if noises and len(noises) != len(self._cameras):
            raise SimConfigError(f"camera pipeline: {len(noises)} image noises for {len(self._cameras)} vehicles")
        self._noises = list(noises) or [None] * len(self._cameras)

    @property
    def delay_steps(self) -> int:
        return self._delay

    @property
    def workers(self) -> int:
        """Renderers in other processes (0: every frame drawn in this one)."""
        from .render_worker import ProcessRenderer

        return sum(isinstance(r, ProcessRenderer) for r in self._renderers)

    @property
    def renderers(self) -> tuple[ViewRenderer, ...]:
        return tuple(self._renderers)

    def step(self, stamp_ns: int, states: Sequence[RigidBodyState]) -> list[tuple[int, CameraFrame]]:
        """The frames to publish at this step (vehicle index, frame), after starting the ones due now."""
        tick = stamp_ns // self._period_ns
        out = self._publish_until(tick)
        due = tuple(i for i, camera in enumerate(self._cameras) if camera is not None and camera.due(stamp_ns))
        if due:
            bodies = tuple(BodyPose(_vec3(s.position), _quat(s.orientation)) for s in states)
            renderer = self._renderers[self._jobs % len(self._renderers)]
            self._jobs += 1
            if renderer.busy:
                # A frame that went out on a later step than its schedule's (a run that did not
                # start at step 0) leaves less than the delay to the next one of this renderer:
                # take its views now, and still publish them at their own step.
                for job in self._in_flight:
                    if job.renderer is renderer and job.views is None:
                        job.views = renderer.end()
            renderer.begin(RenderJob(bodies, due))
            self._in_flight.append(_InFlight(tick + self._delay, stamp_ns, due, renderer))
            out += self._publish_until(tick)  # a delay of 0: out on its own step
        return out

    def drain(self) -> list[tuple[int, CameraFrame]]:
        """Every frame still in flight, in order: the run ends, so they go out at its last step."""
        return self._publish_until(None)

    def _publish_until(self, tick: int | None) -> list[tuple[int, CameraFrame]]:
        out: list[tuple[int, CameraFrame]] = []
        while self._in_flight and (tick is None or self._in_flight[0].publish_tick <= tick):
            job = self._in_flight.popleft()
            views = job.views if job.views is not None else job.renderer.end()
            for i, view in zip(job.cameras, views, strict=True):
                frame = CameraFrame(job.stamp_ns, view.rgb, view.depth)
                noise = self._noises[i]
                out.append((i, frame if noise is None else noise.apply(frame)))
        return out

    def close(self) -> None:
        """Stop every renderer (the workers' processes); frames in flight are dropped. Safe to call again."""
        self._in_flight.clear()
        for renderer in self._renderers:
            renderer.close()


def _vec3(v: Sequence[float] | np.ndarray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _quat(q: Sequence[float] | np.ndarray) -> tuple[float, float, float, float]:
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def camera_pipeline(spec: WorldSpec, built: BuiltWorld, workers: int) -> CameraPipeline | None:
    """The pipeline of ``built``'s cameras with ``workers`` render processes; None without a camera."""
    workers = check_workers(workers)
    present = [c for c in built.cameras if c is not None]
    if not present:
        return None
    period_ns = round(1e9 / spec.sensor_rate)
    renderers: list[ViewRenderer]
    sources = [None if c is None else c.source for c in built.cameras]
    if workers == 0 and spec.camera_renderer is Renderer.RAYCAST:
        from quad_sim.sensors.raycast import RaycastCamera, RaycastRenderer

        renderers = [RaycastRenderer([s if isinstance(s, RaycastCamera) else None for s in sources])]
    elif workers == 0:
        renderers = [InProcessRenderer(sources)]
    else:
        from .render_worker import open_renderers

        renderers = list(open_renderers(spec, workers))
    delay = delay_steps(present[0].source.params.rate, period_ns, workers)
    noises = image_noises([None if c is None else c.source.params for c in built.cameras], spec.seed)
    return CameraPipeline(built.cameras, renderers, delay_steps=delay, sensor_period_ns=period_ns, noises=noises)
