"""The render worker: the reference's bytes for the same poses, and no process left behind on any way out."""

from __future__ import annotations

import dataclasses
import os
import signal
import subprocess
import sys
import textwrap
import time
from collections.abc import Iterator

import numpy as np
import pytest

from quad_msgs_bridge.paths import resolve
from quad_msgs_bridge.vehicle import load_vehicle
from quad_sim.errors import SimConfigError
from quad_sim.physics.factory import BackendKind
from quad_sim.physics.scenery import EMPTY, load_scenery
from quad_sim.sensors.camera import Renderer
from quad_sim.sensors.pybullet_camera import egl_available
from quad_sim.sensors.raycast import RaycastRenderer
from quad_sim.sensors.render_backend import BodyPose, InProcessRenderer, RenderError, RenderJob, ViewRenderer
from quad_sim.sensors.sensor_config import load_sensors
from quad_sim.state import RigidBodyState
from quad_sim.world.factory import WorldSpec, build_world
from quad_sim.world.render_worker import ProcessRenderer


def spec(**changes: object) -> WorldSpec:
    base = WorldSpec(
        vehicle=load_vehicle(resolve("vehicles", "hummingbird")),
        positions=((0.0, 0.0, 1.0), (1.0, 0.0, 1.0)),
        sensors=load_sensors(resolve("sensors", "camera")),
        aero=resolve("aero", "none"),
        scenery=load_scenery(resolve("worlds", "checkerboard")),
        camera_renderer=Renderer.TINY,  # the worker's own physics client; the ray caster's tests say so
    )
    return dataclasses.replace(base, **changes)  # type: ignore[arg-type]


def alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie, exited but not yet reaped, does not)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def gone_within(pid: int, seconds: float) -> bool:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if not alive(pid):
            return True
        time.sleep(0.05)
    return not alive(pid)


def poses(rng: np.random.Generator, starts: tuple[tuple[float, float, float], ...]) -> tuple[BodyPose, ...]:
    """Each vehicle near its start, tilted and turned: the other one is often in view."""
    out = []
    for x, y, _ in starts:
        q = rng.normal(size=4) * [0.15, 0.15, 1.0, 1.0]
        q /= np.linalg.norm(q)
        position = (x + rng.uniform(-0.3, 0.3), y + rng.uniform(-0.3, 0.3), rng.uniform(0.2, 2.0))
        out.append(BodyPose(position, (float(q[0]), float(q[1]), float(q[2]), float(q[3]))))
    return tuple(out)


def assert_conforms(world: WorldSpec, frames: int = 6) -> None:
    """The worker against the in-process reference, the reference's bodies put at the same poses."""
    built = build_world(world)
    try:
        sources = [c.source if c else None for c in built.cameras]
        reference: ViewRenderer = (
            RaycastRenderer(sources)  # type: ignore[arg-type]
            if world.camera_renderer is Renderer.RAYCAST
            else InProcessRenderer(sources)
        )
        rng = np.random.default_rng(7)
        with ProcessRenderer(world) as worker:
            for _ in range(frames):
                bodies = poses(rng, world.positions)
                zero = np.zeros(3)
                built.world.backend.reset(
                    [RigidBodyState(np.array(b.position), np.array(b.orientation), zero, zero) for b in bodies]
                )
                job = RenderJob(bodies, tuple(range(len(bodies))))
                reference.begin(job)
                worker.begin(job)
                want, got = reference.end(), worker.end()
                assert len(got) == len(want) == len(bodies)
                for a, b in zip(want, got, strict=True):
                    assert a.rgb.tobytes() == b.rgb.tobytes()
                    assert a.depth.tobytes() == b.depth.tobytes()
                    assert b.rgb.shape == (240, 320, 3) and b.depth.dtype == np.float32
    finally:
        built.world.close()


def test_the_worker_gives_the_references_bytes_over_the_checkerboard() -> None:
    assert_conforms(spec())


def test_the_worker_gives_the_ray_casters_bytes_from_the_jobs_poses_alone() -> None:
    """The ray caster's worker builds no physics: the poses of the job are all it draws from."""
    assert_conforms(spec(camera_renderer=Renderer.RAYCAST))


def test_the_worker_gives_the_references_bytes_over_the_bare_ground() -> None:
    """There the collision plane is what the camera sees of the ground."""
    assert_conforms(spec(scenery=EMPTY, positions=((0.0, 0.0, 1.0),)), frames=3)


@pytest.mark.skipif(not egl_available(), reason="no EGL here")
def test_the_worker_renders_with_egl_too() -> None:
    """EGL in the worker's process only; its frames are EGL's (the renderer the CameraInfo names)."""
    with ProcessRenderer(spec(camera_renderer=Renderer.EGL, positions=((0.0, 0.0, 1.0),))) as worker:
        assert worker.renderer is Renderer.EGL
        worker.begin(RenderJob((BodyPose((0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0)),), (0,)))
        (view,) = worker.end()
        assert view.rgb.shape == (240, 320, 3) and np.isinf(view.depth).any() and np.isfinite(view.depth).any()


@pytest.fixture
def worker() -> Iterator[ProcessRenderer]:
    renderer = ProcessRenderer(spec(positions=((0.0, 0.0, 1.0),)))
    try:
        yield renderer
    finally:
        renderer.close()


LEVEL = RenderJob((BodyPose((0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0)),), (0,))


def test_close_stops_the_worker_and_may_be_called_again(worker: ProcessRenderer) -> None:
    pid = worker.pid
    assert pid is not None and alive(pid)
    worker.close()
    assert worker.pid is None and not alive(pid)
    worker.close()
    with pytest.raises(RenderError, match="camera render worker is closed"):
        worker.begin(LEVEL)


def test_an_exception_in_a_with_block_stops_the_worker() -> None:
    with pytest.raises(ZeroDivisionError), ProcessRenderer(spec(positions=((0.0, 0.0, 1.0),))) as renderer:
        pid = renderer.pid
        renderer.begin(LEVEL)  # a job in flight as it fails
        _ = 1 / 0
    assert pid is not None and not alive(pid)


def test_ctrl_c_does_not_reach_the_worker(worker: ProcessRenderer) -> None:
    """SIGINT goes to the whole process group at a terminal; the simulator, not the signal, ends the worker."""
    assert worker.pid is not None
    os.kill(worker.pid, signal.SIGINT)
    time.sleep(0.2)
    worker.begin(LEVEL)
    assert len(worker.end()) == 1


def test_a_worker_that_died_is_named_with_its_exit_code(worker: ProcessRenderer) -> None:
    assert worker.pid is not None
    worker.begin(LEVEL)
    os.kill(worker.pid, signal.SIGKILL)
    with pytest.raises(RenderError, match=r"camera render worker \(pid \d+\) has gone at a job's end"):
        worker.end()


def test_a_job_for_another_world_is_refused(worker: ProcessRenderer) -> None:
    pose = BodyPose((0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))
    with pytest.raises(RenderError, match="2 bodies for a world of 1 vehicles"):
        worker.begin(RenderJob((pose, pose), (0,)))
    with pytest.raises(RenderError, match="ended that was never begun"):
        worker.end()
    worker.begin(LEVEL)
    with pytest.raises(RenderError, match="begun while the previous one was not ended"):
        worker.begin(LEVEL)


def test_a_world_the_worker_cannot_render_is_refused_with_its_line_and_no_process_left() -> None:
    before = set(_children())
    with pytest.raises(SimConfigError, match="camera: only the pybullet backend renders"):
        ProcessRenderer(spec(backend=BackendKind.REFERENCE, positions=((0.0, 0.0, 1.0),)))
    assert not [pid for pid in set(_children()) - before if alive(pid)]
    with pytest.raises(SimConfigError, match="a render worker needs a camera in the sensors file"):
        ProcessRenderer(spec(sensors=load_sensors(resolve("sensors", "ideal"))))


def test_the_worker_ends_when_its_simulator_is_killed(tmp_path: object) -> None:
    """No close() at all (SIGKILL): the worker reads EOF on its pipe and exits by itself."""
    script = textwrap.dedent(
        """
        import dataclasses, sys, time
        from quad_msgs_bridge.paths import resolve
        from quad_msgs_bridge.vehicle import load_vehicle
        from quad_sim.physics.scenery import EMPTY
        from quad_sim.sensors.sensor_config import load_sensors
        from quad_sim.world.factory import WorldSpec
        from quad_sim.world.render_worker import ProcessRenderer

        spec = WorldSpec(
            vehicle=load_vehicle(resolve("vehicles", "hummingbird")),
            positions=((0.0, 0.0, 1.0),),
            sensors=load_sensors(resolve("sensors", "camera")),
            aero=resolve("aero", "none"),
            scenery=EMPTY,
        )
        renderer = ProcessRenderer(spec)
        print(renderer.pid, flush=True)
        time.sleep(600)
        """
    )
    parent = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        assert parent.stdout is not None
        line = parent.stdout.readline()
        pid = int(line)
        assert alive(pid)
        parent.kill()
        parent.wait()
        assert gone_within(pid, 10.0), f"worker {pid} outlived its simulator"
    finally:
        parent.kill()
        parent.wait()


def _children() -> list[int]:
    """This process's children (what a worker would be)."""
    me = str(os.getpid())
    out = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except (FileNotFoundError, ProcessLookupError):
            continue
        if fields[1] == me:
            out.append(int(entry))
    return out
