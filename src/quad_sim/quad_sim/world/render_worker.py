"""A camera renderer in a second process, drawing while the simulator steps the physics.

The worker builds its own copy of the world with the simulator's own builder
(factory.build_backend: the same ground, scenery and vehicle bodies, the EGL plugin when asked
for), and for each job puts every vehicle body at its pose and renders the cameras asked for
with pybullet_camera.PyBulletCamera, the same code the in-process reference runs. So the pixels
are those of the reference for the same poses (test/quad_sim/world/test_render_worker.py), and
of the offline re-rendering in test/integration/test_camera.py, which works the same way.

Transport: job descriptions go as pickles over a pipe; the pixels come back through a shared
file mapping (in /dev/shm where there is one), so a frame pair is copied once, not pushed
through a 64 kB pipe buffer. The worker ignores SIGINT: Ctrl-C reaches the whole process
group, and the simulator, not the signal, ends it (close(), or EOF when the simulator dies).
"""

from __future__ import annotations

import atexit
import mmap
import os
import signal
import subprocess
import sys
import tempfile
import weakref
from collections.abc import Sequence
from multiprocessing.connection import Connection
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from quad_sim.errors import SimConfigError, SimError
from quad_sim.sensors.camera import Renderer
from quad_sim.sensors.render_backend import InProcessRenderer, RenderError, RenderJob, View, ViewRenderer

from .factory import WorldSpec, build_backend

if TYPE_CHECKING:
    from quad_sim.physics.backend import PhysicsBackend
    from quad_sim.physics.pybullet_backend import PyBulletBackend
    from quad_sim.sensors.pybullet_camera import PyBulletCamera

STARTUP_TIMEOUT = 120.0  # wall s for the worker to import, build its world and say so (a loaded machine)
STOP_TIMEOUT = 5.0  # wall s for it to exit after its pipe closes, before it is killed
_ALIGN = 64


def _slot_bytes(width: int, height: int) -> int:
    """One view in the mapping: depth (float32) first, for its alignment, then rgb8; rounded up."""
    raw = width * height * 7
    return (raw + _ALIGN - 1) // _ALIGN * _ALIGN


def _arrays(buffer: mmap.mmap, slot: int, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """Views (no copy) of slot ``slot``'s depth and rgb in the mapping."""
    start = slot * _slot_bytes(width, height)
    depth = np.frombuffer(buffer, dtype=np.float32, count=width * height, offset=start).reshape(height, width)
    rgb = np.frombuffer(buffer, dtype=np.uint8, count=width * height * 3, offset=start + 4 * width * height)
    return rgb.reshape(height, width, 3), depth


_LIVE: weakref.WeakSet[ProcessRenderer] = weakref.WeakSet()


@atexit.register
def _close_all() -> None:
    """The last way out: an owner that never closed its renderer still leaves no process behind."""
    for renderer in list(_LIVE):
        renderer.close()


class ProcessRenderer:
    """ViewRenderer in a worker process of its own; see the module docstring.

    One job at a time: ``begin`` sends it and returns at once, ``end`` waits for its frames.
    Start-up errors (a renderer that cannot load there) come back as SimConfigError, one line.
    """

    def __init__(self, spec: WorldSpec) -> None:
        camera = spec.sensors.camera
        if not camera.enabled:
            raise SimConfigError(f"{spec.sensors.source}: a render worker needs a camera in the sensors file")
        self._renderer = spec.camera_renderer
        self._size = (camera.width, camera.height)
        self._views_max = len(spec.positions)
        self._busy = False
        self._proc: subprocess.Popen[bytes] | None = None
        self._mapping: mmap.mmap | None = None
        shm = "/dev/shm" if os.path.isdir("/dev/shm") else None
        fd, path = tempfile.mkstemp(prefix="quad_sim_frames_", dir=shm)
        try:
            size = self._views_max * _slot_bytes(*self._size)
            os.ftruncate(fd, size)
            self._mapping = mmap.mmap(fd, size)
        finally:
            os.close(fd)
        to_child, from_parent = os.pipe()
        to_parent, from_child = os.pipe()
        try:
            self._proc = subprocess.Popen(
                [sys.executable, "-m", "quad_sim.world.render_worker", str(to_child), str(from_child)],
                pass_fds=(to_child, from_child),
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,  # PyBullet and EGL print banners there
            )
        except BaseException:
            for end in (to_child, from_parent, to_parent, from_child):
                os.close(end)
            Path(path).unlink(missing_ok=True)
            self._mapping.close()
            raise
        os.close(to_child)
        os.close(from_child)
        self._out = Connection(from_parent, readable=False)
        self._in = Connection(to_parent, writable=False)
        _LIVE.add(self)
        try:
            self._out.send((spec, path))
            kind, value = self._receive(STARTUP_TIMEOUT, "start")
        except BaseException:
            self.close()
            raise
        finally:
            # Both sides have it mapped (or the worker failed): no file is left behind either way.
            Path(path).unlink(missing_ok=True)
        if kind == "error":
            self.close()
            raise SimConfigError(str(value))

    @property
    def renderer(self) -> Renderer:
        return self._renderer

    @property
    def pid(self) -> int | None:
        """The worker's process id while it runs (None once closed)."""
        return None if self._proc is None else self._proc.pid

    @property
    def busy(self) -> bool:
        return self._busy

    def _gone(self, when: str) -> RenderError:
        proc = self._proc
        code = None if proc is None else proc.poll()
        pid = "?" if proc is None else proc.pid
        return RenderError(f"camera render worker (pid {pid}) has gone at {when}: exit code {code}")

    def _receive(self, timeout: float | None, when: str) -> tuple[str, object]:
        try:
            if timeout is not None and not self._in.poll(timeout):
                raise RenderError(f"camera render worker did not answer within {timeout:g} s at {when}")
            kind, value = self._in.recv()
        except (EOFError, OSError):
            raise self._gone(when) from None
        return str(kind), value

    def begin(self, job: RenderJob) -> None:
        if self._proc is None:
            raise RenderError("camera render worker is closed")
        if self._busy:
            raise RenderError("render job begun while the previous one was not ended")
        if len(job.bodies) != self._views_max:
            raise RenderError(f"render job: {len(job.bodies)} bodies for a world of {self._views_max} vehicles")
        try:
            self._out.send(job)
        except OSError:
            raise self._gone("a job's start") from None
        self._busy = True

    def end(self) -> list[View]:
        if not self._busy or self._mapping is None:
            raise RenderError("render job ended that was never begun")
        self._busy = False
        kind, value = self._receive(None, "a job's end")
        if kind == "error":
            raise RenderError(str(value))
        views = []
        for slot in range(int(value)):  # type: ignore[call-overload]
            rgb, depth = _arrays(self._mapping, slot, *self._size)
            views.append(View(rgb.copy(), depth.copy()))  # the next job overwrites the slot
        return views

    def close(self) -> None:
        """Stop the worker (EOF on its pipe, then a kill after STOP_TIMEOUT); safe to call again."""
        _LIVE.discard(self)
        proc, self._proc = self._proc, None
        for conn in (getattr(self, "_out", None), getattr(self, "_in", None)):
            if conn is not None:
                conn.close()
        if proc is not None:
            try:
                proc.wait(timeout=STOP_TIMEOUT)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        if self._mapping is not None:
            self._mapping.close()
            self._mapping = None
        self._busy = False

    def __enter__(self) -> ProcessRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def open_renderers(spec: WorldSpec, count: int) -> list[ProcessRenderer]:
    """``count`` workers, all closed again if one fails to start."""
    renderers: list[ProcessRenderer] = []
    try:
        for _ in range(count):
            renderers.append(ProcessRenderer(spec))
    except BaseException:
        for renderer in renderers:
            renderer.close()
        raise
    return renderers


# -- the worker side ------------------------------------------------------------------


class _RenderWorld:
    """The worker's world and camera; ``render`` answers a job into the mapping.

    A PyBullet camera gets a copy of the simulator's world (build_backend) whose bodies are put
    at each job's poses; the ray caster needs no physics client, only the scene and the poses.
    """

    def __init__(self, spec: WorldSpec, path: str) -> None:
        camera = spec.sensors.camera
        self._size = (camera.width, camera.height)
        fd = os.open(path, os.O_RDWR)
        try:
            self._mapping = mmap.mmap(fd, len(spec.positions) * _slot_bytes(*self._size))
        finally:
            os.close(fd)
        self._renderer: ViewRenderer
        self._backend: PhysicsBackend | None = None
        if spec.camera_renderer is Renderer.RAYCAST:
            from quad_sim.sensors.raycast import RaycastCamera, RaycastRenderer
            from quad_sim.sensors.raycast_scene import scene_of

            scene = scene_of(spec.scenery, spec.vehicle)
            self._renderer = RaycastRenderer([RaycastCamera(camera, scene) for _ in spec.positions])
            return
        from quad_sim.physics.pybullet_backend import PyBulletBackend
        from quad_sim.sensors.pybullet_camera import PyBulletCamera

        backend = build_backend(spec, gui=False)
        if not isinstance(backend, PyBulletBackend):
            backend.close()
            raise SimConfigError(f"camera: only the pybullet backend renders (got {type(backend).__name__})")
        self._backend = backend
        pybullet_camera = PyBulletCamera(backend.client_id, camera, renderer=spec.camera_renderer)
        self._renderer = _PosedRenderer(backend, [pybullet_camera] * len(spec.positions))

    def render(self, job: RenderJob) -> int:
        self._renderer.begin(job)
        for slot, view in enumerate(self._renderer.end()):
            rgb, depth = _arrays(self._mapping, slot, *self._size)
            rgb[...] = view.rgb
            depth[...] = view.depth
        return len(job.cameras)

    def close(self) -> None:
        if self._backend is not None:
            self._backend.close()
        self._mapping.close()


class _PosedRenderer(InProcessRenderer):
    """The in-process reference on the worker's own copy of the world: each job's bodies put at
    their poses first, since no physics moves them there."""

    def __init__(self, backend: PyBulletBackend, cameras: Sequence[PyBulletCamera]) -> None:
        super().__init__(cameras)
        self._cid = backend.client_id
        self._bodies = backend.body_ids

    def begin(self, job: RenderJob) -> None:
        import pybullet as p

        for body, pose in zip(self._bodies, job.bodies, strict=True):
            p.resetBasePositionAndOrientation(body, pose.position, pose.orientation, physicsClientId=self._cid)
        super().begin(job)


def serve(inbox: Connection, outbox: Connection) -> int:
    """The worker's loop: the world first, then one answer per job, until its pipe closes."""
    try:
        spec, path = inbox.recv()
    except EOFError:
        return 0
    try:
        world = _RenderWorld(spec, path)
    except SimError as exc:
        outbox.send(("error", str(exc)))
        return 1
    outbox.send(("ready", spec.camera_renderer.value))
    try:
        while True:
            try:
                job = inbox.recv()
            except EOFError:
                return 0
            try:
                outbox.send(("views", world.render(job)))
            except SimError as exc:
                outbox.send(("error", str(exc)))
    finally:
        world.close()


def main(argv: Sequence[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    inbox = Connection(int(args[0]), writable=False)
    outbox = Connection(int(args[1]), readable=False)
    try:
        return serve(inbox, outbox)
    except BrokenPipeError:
        return 0  # the simulator went away mid-answer: nothing is waiting for it


if __name__ == "__main__":
    raise SystemExit(main())
