"""The camera's cost (``quadsim bench``, its camera section): ms per frame per renderer and resolution, and
what a camera adds to a flight, beside the physics step measured in the same repeat.

Rendering: one vehicle at 1 m, level, over the checkerboard world, with the default camera
(config/sensors/camera.yaml: its mount, field of view and clipping planes, only the image
size changed); only the cameras' render calls are timed, after one warm-up frame.
TinyRenderer and the ray caster (sensors/raycast.py) are measured in this process. EGL is
measured in a process of its own (``python -m quad_tools.bench.camera egl W H``): the plugin
must be loaded in a fresh client between the ground plane and the first body it draws
(sensors/pybullet_camera.py), and once
loaded it leaves its driver's threads and memory in the process, which the other measurements
should not share; a crash in the driver then costs one measurement, not the bench. The
plugin's own start-up lines name the GL implementation that ran (Mesa's llvmpipe, a GPU).

The flight: ``quadsim fly --world checkerboard`` with and without ``--sensors camera``, the
default layout with the recorder on (like the graph's default mode), one after the other in
the same repeat, with the physics step measured alone just before them. The camera's cost is
the difference of the two flights' wall time per sim second, so it holds on a slow day and a
fast one; the physics step beside it is the unit of the graph's targets.
"""

from __future__ import annotations

import argparse
import ctypes.util
import importlib.util
import re
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace
from typing import Any

import pybullet as p

from quad_msgs_bridge.paths import default_vehicle
from quad_msgs_bridge.vehicle import load_vehicle
from quad_sim.physics.pybullet_backend import load_vehicles, open_world
from quad_sim.physics.pybullet_scenery import add_scenery
from quad_sim.physics.scenery import load_scenery
from quad_sim.sensors.camera import Renderer
from quad_sim.sensors.camera_config import CameraParams
from quad_sim.sensors.pybullet_camera import PyBulletCamera, egl_available
from quad_sim.sensors.sensor_config import load_sensors
from quad_sim.world.cameras import delay_steps

from . import measure

RESOLUTIONS: tuple[tuple[int, int], ...] = ((160, 120), (320, 240), (640, 480))
RENDERERS: tuple[Renderer, ...] = (Renderer.TINY, Renderer.RAYCAST, Renderer.EGL)
WORLD = "checkerboard"
CAMERA_SUITE = "camera"  # config/sensors/camera.yaml: what `quadsim fly --sensors camera` flies
VEHICLE_AT = (0.0, 0.0, 1.0)  # m: the paper's start
LEVEL = (0.0, 0.0, 0.0, 1.0)  # x, y, z, w
PHYSICS_DT = 1e-3  # s, the simulator's
SENSOR_PERIOD_NS = 2_000_000  # fly's 500 Hz sensor step

# The flights compared, all in the same world; the default layout, recorder on. "camera on" is
# the flight with one render worker; the others render in process (the default and the
# reference, each frame on its own step) and in two workers, on TinyRenderer; the ray caster
# (TinyRenderer's pixels but for a few on edges) in process and in one worker. Each says its
# renderer and workers itself, so the figures do not change meaning with the defaults.
CAMERA_OFF = "camera off"
CAMERA_IN_PROCESS = "camera on, in process"
CAMERA_ON = "camera on"
CAMERA_TWO_WORKERS = "camera on, 2 workers"
CAMERA_RAYCAST = "camera on, raycast, in process"
CAMERA_RAYCAST_WORKER = "camera on, raycast, 1 worker"
_ON = ("--sensors", CAMERA_SUITE, "--world", WORLD)
_TINY = (*_ON, "--camera-renderer", Renderer.TINY.value)
_RAYCAST = (*_ON, "--camera-renderer", Renderer.RAYCAST.value)
FLIGHTS: dict[str, tuple[str, ...]] = {
    CAMERA_OFF: ("--world", WORLD),
    CAMERA_IN_PROCESS: (*_TINY, "--camera-workers", "0"),
    CAMERA_ON: (*_TINY, "--camera-workers", "1"),
    CAMERA_TWO_WORKERS: (*_TINY, "--camera-workers", "2"),
    CAMERA_RAYCAST: (*_RAYCAST, "--camera-workers", "0"),
    CAMERA_RAYCAST_WORKER: (*_RAYCAST, "--camera-workers", "1"),
}
CAMERA_FLIGHTS = (CAMERA_IN_PROCESS, CAMERA_ON, CAMERA_TWO_WORKERS, CAMERA_RAYCAST, CAMERA_RAYCAST_WORKER)
# Render processes of each
WORKERS = {CAMERA_IN_PROCESS: 0, CAMERA_ON: 1, CAMERA_TWO_WORKERS: 2, CAMERA_RAYCAST: 0, CAMERA_RAYCAST_WORKER: 1}
RENDERER_OF = {name: Renderer.RAYCAST if "raycast" in name else Renderer.TINY for name in CAMERA_FLIGHTS}
# Issue 22: the camera's cost per control step, in physics steps, at most: read on the default,
# the ray caster in process.
TARGET = 5.0
TARGET_FLIGHT = CAMERA_RAYCAST

IMAGE_TYPE = "sensor_msgs/msg/Image"  # what the bag holds of the camera's frames (colour and depth)

TINY_IMPLEMENTATION = "TinyRenderer (PyBullet's CPU rasteriser, in this process)"
RAYCAST_IMPLEMENTATION = "the ray caster (numpy, in this process; sensors/raycast.py)"
EGL_UNKNOWN = "EGL (plugin eglRenderer)"
RESULT = re.compile(r"^camera-render: ([0-9.eE+-]+) ms per frame$", re.MULTILINE)
GL_LINE = re.compile(r"^GL_(RENDERER|VERSION)=(.+)$", re.MULTILINE)


def resolution_name(width: int, height: int) -> str:
    return f"{width}x{height}"


def camera_params(width: int, height: int) -> CameraParams:
    """The camera of config/sensors/camera.yaml (its default mount), ``width`` x ``height`` pixels."""
    return replace(load_sensors(CAMERA_SUITE).camera, width=width, height=height)


def render_ms_per_frame(renderer: Renderer | str, width: int, height: int, *, frames: int) -> float:
    """Wall ms of one render (rgb and depth), the mean of ``frames`` after a warm-up frame.

    The ray caster needs no client. Otherwise a fresh client each call, built in the order EGL
    needs: the ground plane, the camera (which loads the EGL plugin), the world, the vehicle. The
    client is closed afterwards, also on error.
    """
    renderer = Renderer(renderer)
    if frames < 1:
        raise ValueError(f"frames must be >= 1, got {frames}")
    params = load_vehicle(default_vehicle())
    optics = camera_params(width, height)
    scenery = load_scenery(WORLD)
    if renderer is Renderer.RAYCAST:
        from quad_sim.sensors.raycast import RaycastCamera
        from quad_sim.sensors.raycast_scene import scene_of

        return _time_frames(RaycastCamera(optics, scene_of(scenery, params)), frames)
    cid, _plane = open_world(params, dt=PHYSICS_DT, gui=False)
    try:
        camera = PyBulletCamera(cid, optics, renderer=renderer)  # EGL: after the plane, before the bodies
        add_scenery(cid, scenery)
        load_vehicles(cid, params, [VEHICLE_AT])
        return _time_frames(camera, frames)
    finally:
        p.disconnect(physicsClientId=cid)


def _time_frames(camera: PyBulletCamera | Any, frames: int) -> float:
    """Wall ms of one camera.render at the bench's pose, the mean of ``frames`` after a warm-up frame."""
    camera.render(VEHICLE_AT, LEVEL)  # warm-up: first-frame allocations, textures
    clock, spent = time.perf_counter, 0.0
    for _ in range(frames):
        start = clock()
        camera.render(VEHICLE_AT, LEVEL)
        spent += clock() - start
    return spent / frames * 1e3


# Where one frame's time goes (frame_parts_ms): what each part is, in the report's words.
PARTS: dict[str, str] = {
    "mask": "getCameraImage with the segmentation mask (flags 0)",
    "no_mask": "getCameraImage with ER_NO_SEGMENTATION_MASK (what the camera asks for)",
    "no_plane": "the same with the hidden collision plane removed (the checkerboard draws the ground)",
    "rgb": "rgba -> rgb8 (the alpha channel nobody reads dropped, one copy)",
    "depth": "depth buffer -> metres (linear_depth)",
    "render": "PyBulletCamera.render in process (all of the camera's part of a frame)",
    "worker": "one frame through a render worker, begun and ended at once (its render, the copy back)",
}


def frame_parts_ms(*, frames: int) -> dict[str, float]:
    """ms of each part of PARTS for the default 320x240 TinyRenderer camera, the vehicle level at 1 m:
    the median over ``frames`` rounds, the parts interleaved within each round so that a change in the
    machine's speed touches them alike."""
    import numpy as np

    from quad_msgs_bridge.paths import resolve
    from quad_sim.sensors.camera import linear_depth, optical_pose, projection_matrix, view_matrix
    from quad_sim.sensors.pybullet_camera import _LIGHT
    from quad_sim.sensors.render_backend import BodyPose, RenderJob
    from quad_sim.world.factory import WorldSpec
    from quad_sim.world.render_worker import ProcessRenderer

    if frames < 1:
        raise ValueError(f"frames must be >= 1, got {frames}")
    vehicle = load_vehicle(default_vehicle())
    optics = load_sensors(CAMERA_SUITE).camera
    scenery = load_scenery(WORLD)
    clients = []
    try:
        for drop in (False, True):
            cid, plane = open_world(vehicle, dt=PHYSICS_DT, gui=False)
            clients.append(cid)
            add_scenery(cid, scenery)
            load_vehicles(cid, vehicle, [VEHICLE_AT])
            if drop:
                # The checkerboard hides the collision plane (alpha 0); does TinyRenderer still pay for it?
                p.removeBody(plane, physicsClientId=cid)
        full, dropped = clients
        camera = PyBulletCamera(full, optics)
        view = view_matrix(optical_pose(VEHICLE_AT, LEVEL, optics))
        projection = projection_matrix(optics)
        w, h = optics.width, optics.height
        spec = WorldSpec(
            vehicle=vehicle,
            positions=(VEHICLE_AT,),
            sensors=load_sensors(CAMERA_SUITE),
            aero=resolve("aero", "none"),
            scenery=scenery,
            camera_renderer=Renderer.TINY,  # these are TinyRenderer's parts, whatever the default
        )
        job = RenderJob((BodyPose(VEHICLE_AT, LEVEL),), (0,))
        with ProcessRenderer(spec) as worker:
            image: Any = None

            def grab(cid: int, flags: int) -> None:
                nonlocal image
                image = p.getCameraImage(
                    w,
                    h,
                    viewMatrix=view,
                    projectionMatrix=projection,
                    renderer=p.ER_TINY_RENDERER,
                    flags=flags,
                    physicsClientId=cid,
                    **_LIGHT,
                )

            def through_worker() -> None:
                worker.begin(job)
                worker.end()

            parts: dict[str, Callable[[], object]] = {
                "mask": lambda: grab(full, 0),
                "no_mask": lambda: grab(full, p.ER_NO_SEGMENTATION_MASK),
                "no_plane": lambda: grab(dropped, p.ER_NO_SEGMENTATION_MASK),
                "rgb": lambda: np.ascontiguousarray(np.asarray(image[2], dtype=np.uint8).reshape(h, w, 4)[:, :, :3]),
                "depth": lambda: linear_depth(
                    np.asarray(image[3], dtype=np.float32).reshape(h, w), optics.near, optics.far
                ),
                "render": lambda: camera.render(VEHICLE_AT, LEVEL),
                "worker": through_worker,
            }
            for part in parts.values():
                part()  # warm-up; "rgb" and "depth" read the last grab's image
            times: dict[str, list[float]] = {k: [] for k in parts}
            clock = time.perf_counter
            for _ in range(frames):
                for name, part in parts.items():
                    start = clock()
                    part()
                    times[name].append(clock() - start)
        return {k: float(np.median(v)) * 1e3 for k, v in times.items()}
    finally:
        for cid in clients:
            p.disconnect(physicsClientId=cid)


class RendererUnavailable(Exception):
    """A renderer that cannot be measured here; the message says why (one line)."""


def egl_unavailable_reason() -> str | None:
    """Why EGL cannot be tried here (the checks of egl_available), or None when it can."""
    if egl_available():
        return None
    if ctypes.util.find_library("EGL") is None:
        return "no libEGL on this system"
    if importlib.util.find_spec("eglRenderer") is None:
        return "pybullet has no eglRenderer plugin here"
    return "egl_available() is false"


@dataclass(frozen=True)
class RenderRun:
    ms_per_frame: float
    implementation: str  # which renderer ran, as far as it can be found out


def egl_implementation(stdout: str) -> str:
    """The GL implementation the EGL plugin reported on its start-up lines, or EGL_UNKNOWN."""
    found = dict(GL_LINE.findall(stdout))
    if "RENDERER" not in found:
        return EGL_UNKNOWN
    version = f", OpenGL {found['VERSION'].strip()}" if "VERSION" in found else ""
    return f"EGL: {found['RENDERER'].strip()}{version}"


def parse_render_output(code: int, stdout: str, stderr: str) -> RenderRun:
    """The figure of ``python -m quad_tools.bench.camera egl``; RendererUnavailable if it gave none."""
    found = RESULT.search(stdout)
    if code != 0 or found is None:
        last = next((line for line in reversed(stderr.strip().splitlines()) if line.strip()), "no output")
        how = f"killed by signal {-code}" if code < 0 else f"exit code {code}"
        raise RendererUnavailable(f"the EGL measurement failed ({how}): {last.strip()}")
    return RenderRun(float(found.group(1)), egl_implementation(stdout))


def render_run(renderer: Renderer | str, width: int, height: int, *, frames: int) -> RenderRun:
    """ms per frame on ``renderer``: TinyRenderer here, EGL in a process of its own (see the module's text)."""
    renderer = Renderer(renderer)
    if renderer is not Renderer.EGL:
        implementation = TINY_IMPLEMENTATION if renderer is Renderer.TINY else RAYCAST_IMPLEMENTATION
        return RenderRun(render_ms_per_frame(renderer, width, height, frames=frames), implementation)
    reason = egl_unavailable_reason()
    if reason is not None:
        raise RendererUnavailable(reason)
    args = [sys.executable, "-m", __name__, renderer.value, str(width), str(height), "--frames", str(frames)]
    try:
        proc = subprocess.run(args, capture_output=True, text=True, timeout=1800)
    except subprocess.TimeoutExpired as e:
        raise RendererUnavailable(f"the EGL measurement did not finish in {e.timeout:g} s") from e
    return parse_render_output(proc.returncode, proc.stdout, proc.stderr)


def render_repeat(
    *, frames: int, unavailable: dict[str, str], say: Callable[[str], None] = lambda _: None
) -> dict[str, Any]:
    """One repeat of every renderer and resolution: {renderer: {resolution: ms}}, {renderer: implementation}.

    A renderer that fails is recorded in ``unavailable`` (renderer -> why) and not tried again:
    a driver that cannot load or crashes is not noise.
    """
    ms: dict[str, dict[str, float]] = {}
    implementation: dict[str, str] = {}
    for renderer in RENDERERS:
        if renderer.value in unavailable:
            continue
        for width, height in RESOLUTIONS:
            try:
                run = render_run(renderer, width, height, frames=frames)
            except RendererUnavailable as e:
                unavailable[renderer.value] = str(e)
                say(f"  camera: {renderer.value}: not available: {e}")
                break
            ms.setdefault(renderer.value, {})[resolution_name(width, height)] = run.ms_per_frame
            implementation[renderer.value] = run.implementation
            say(f"  camera: {renderer.value} {resolution_name(width, height)}: {run.ms_per_frame:.1f} ms per frame")
    return {"render_ms": ms, "implementation": implementation}


def flight_repeat(
    *, duration: float, camera_first: bool, say: Callable[[str], None] = lambda _: None
) -> dict[str, Any]:
    """The physics step alone, then the checkerboard flight without and with the camera, in each of its
    ways (or the other way round: alternate the order between repeats so that a drift in the machine's
    speed cancels)."""
    run: dict[str, Any] = {"physics_step_us": measure.physics_step_us(vehicles=1)}
    order = list(FLIGHTS)
    if camera_first:
        order.reverse()
    for name in order:
        fly = measure.fly_once(FLIGHTS[name], duration=duration)
        images = None if fly.recorded is None else fly.recorded.get(IMAGE_TYPE, 0)
        run[name] = {"us_per_step": fly.us_per_step, "real_time_factor": fly.real_time_factor, "images": images}
        say(f"  camera: flight, {name}: {fly.us_per_step:.0f} us per step ({fly.real_time_factor:.2f}x real time)")
    return run


def camera_cost(run: dict[str, Any], rate: float, flight: str = CAMERA_ON) -> dict[str, float]:
    """What the camera adds in one repeat (``flight`` against the camera-off one): wall ms per sim
    second, per frame, us per control step, and that over the physics step of the same repeat."""
    on, off = run[flight], run[CAMERA_OFF]
    per_sim_s = (1.0 / on["real_time_factor"] - 1.0 / off["real_time_factor"]) * 1e3
    per_step = on["us_per_step"] - off["us_per_step"]
    return {
        "wall_ms_per_sim_s": per_sim_s,
        "wall_ms_per_frame": per_sim_s / rate,
        "us_per_step": per_step,
        "per_step_over_physics": per_step / run["physics_step_us"],
    }


def summarise(
    render_runs: Sequence[dict[str, Any]],
    flight_runs: Sequence[dict[str, Any]],
    *,
    frames: int,
    duration: float | None,
    unavailable: dict[str, str],
    part_runs: Sequence[dict[str, float]] = (),
) -> dict[str, Any]:
    """The report's camera section: medians (min, max) over the repeats, and each repeat's figures."""
    flown = load_sensors(CAMERA_SUITE).camera

    def stat(values: Sequence[float]) -> dict[str, Any] | None:
        return asdict(measure.Stat.of(values)) if values else None

    resolutions = [resolution_name(w, h) for w, h in RESOLUTIONS]
    renderers: dict[str, Any] = {}
    for renderer in RENDERERS:
        name = renderer.value
        measured = [r["render_ms"].get(name, {}) for r in render_runs]
        ms = {res: stat([m[res] for m in measured if res in m]) for res in resolutions}
        implementation = next((r["implementation"][name] for r in render_runs if name in r["implementation"]), None)
        renderers[name] = {
            "available": name not in unavailable,
            "why_not": unavailable.get(name),
            "implementation": implementation,
            "ms_per_frame": ms,
        }
    section: dict[str, Any] = {
        "frames": frames,
        "world": WORLD,
        "resolutions": resolutions,
        "renderers": renderers,
        "flight": None,
        "parts_ms": {k: stat([r[k] for r in part_runs]) for k in PARTS} if part_runs else None,
        "part_names": PARTS,
        "runs": {"render": list(render_runs), "flight": list(flight_runs), "parts": list(part_runs)},
    }
    if flight_runs:
        flown_names = [n for n in FLIGHTS if all(n in r for r in flight_runs)]
        costs = {n: [camera_cost(r, flown.rate, n) for r in flight_runs] for n in CAMERA_FLIGHTS if n in flown_names}
        target_flight = TARGET_FLIGHT if TARGET_FLIGHT in costs else CAMERA_ON
        section["flight"] = {
            "duration": duration,
            "camera": {"rate": flown.rate, "width": flown.width, "height": flown.height},
            "physics_step_us": stat([r["physics_step_us"] for r in flight_runs]),
            "flights": flown_names,
            "workers": {n: WORKERS[n] for n in CAMERA_FLIGHTS if n in flown_names},
            # Steps from a frame's own step to its publication, as the simulator schedules them.
            "delay_steps": {
                n: delay_steps(flown.rate, SENSOR_PERIOD_NS, WORKERS[n]) for n in CAMERA_FLIGHTS if n in flown_names
            },
            **{
                name: {f: stat([r[name][f] for r in flight_runs]) for f in ("us_per_step", "real_time_factor")}
                for name in flown_names
            },
            "renderers": {n: RENDERER_OF[n].value for n in CAMERA_FLIGHTS if n in flown_names},
            # The target flight's cost at the top (what the target reads), every way's beside it.
            "target_flight": target_flight,
            **{f: stat([c[f] for c in costs[target_flight]]) for f in costs[target_flight][0]},
            "costs": {n: {f: stat([c[f] for c in cs]) for f in cs[0]} for n, cs in costs.items()},
            "target": TARGET,
            # Frames each flight's bag holds per repeat (None: no bag): 0 says no frame went out.
            "images_recorded": {name: [r[name].get("images") for r in flight_runs] for name in flown_names},
        }
    return section


def main(argv: list[str] | None = None) -> int:
    """One measurement in this process: ``python -m quad_tools.bench.camera {tiny,egl} W H [--frames N]``."""
    parser = argparse.ArgumentParser(prog="python -m quad_tools.bench.camera", description=main.__doc__)
    parser.add_argument("renderer", choices=[r.value for r in Renderer])
    parser.add_argument("width", type=int)
    parser.add_argument("height", type=int)
    parser.add_argument("--frames", type=int, default=20)
    args = parser.parse_args(argv)
    from quad_sim.errors import SimError

    try:
        ms = render_ms_per_frame(args.renderer, args.width, args.height, frames=args.frames)
    except (SimError, ValueError) as e:
        print(f"camera-render: {e}", file=sys.stderr, flush=True)
        return 3
    print(f"camera-render: {ms:.6g} ms per frame", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
