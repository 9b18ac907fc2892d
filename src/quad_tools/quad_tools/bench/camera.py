"""The camera's cost (``quadsim bench``, its camera section): ms per frame per renderer and resolution, and
what a camera adds to a flight, beside the physics step measured in the same repeat.

Rendering: one vehicle at 1 m, level, over the checkerboard world, with the default camera
(config/sensors/camera.yaml: its mount, field of view and clipping planes, only the image
size changed); only the PyBulletCamera.render calls are timed, after one warm-up frame.
TinyRenderer is measured in this process. EGL is measured in a process of its own
(``python -m quad_tools.bench.camera egl W H``): the plugin must be loaded in a fresh client
between the ground plane and the first body it draws (sensors/pybullet_camera.py), and once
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

from . import measure

RESOLUTIONS: tuple[tuple[int, int], ...] = ((160, 120), (320, 240), (640, 480))
RENDERERS: tuple[Renderer, ...] = (Renderer.TINY, Renderer.EGL)
WORLD = "checkerboard"
CAMERA_SUITE = "camera"  # config/sensors/camera.yaml: what `quadsim fly --sensors camera` flies
VEHICLE_AT = (0.0, 0.0, 1.0)  # m: the paper's start
LEVEL = (0.0, 0.0, 0.0, 1.0)  # x, y, z, w
PHYSICS_DT = 1e-3  # s, the simulator's

# The flights compared, both in the same world; the default layout, recorder on.
CAMERA_OFF = "camera off"
CAMERA_ON = "camera on"
FLIGHTS: dict[str, tuple[str, ...]] = {
    CAMERA_OFF: ("--world", WORLD),
    CAMERA_ON: ("--sensors", CAMERA_SUITE, "--world", WORLD),
}

IMAGE_TYPE = "sensor_msgs/msg/Image"  # what the bag holds of the camera's frames (colour and depth)

TINY_IMPLEMENTATION = "TinyRenderer (PyBullet's CPU rasteriser, in this process)"
EGL_UNKNOWN = "EGL (plugin eglRenderer)"
RESULT = re.compile(r"^camera-render: ([0-9.eE+-]+) ms per frame$", re.MULTILINE)
GL_LINE = re.compile(r"^GL_(RENDERER|VERSION)=(.+)$", re.MULTILINE)


def resolution_name(width: int, height: int) -> str:
    return f"{width}x{height}"


def camera_params(width: int, height: int) -> CameraParams:
    """The camera of config/sensors/camera.yaml (its default mount), ``width`` x ``height`` pixels."""
    return replace(load_sensors(CAMERA_SUITE).camera, width=width, height=height)


def render_ms_per_frame(renderer: Renderer | str, width: int, height: int, *, frames: int) -> float:
    """Wall ms of one PyBulletCamera.render (rgb and depth), the mean of ``frames`` after a warm-up frame.

    A fresh client each call, built in the order EGL needs: the ground plane, the camera (which
    loads the EGL plugin), the world, the vehicle. The client is closed afterwards, also on error.
    """
    renderer = Renderer(renderer)
    if frames < 1:
        raise ValueError(f"frames must be >= 1, got {frames}")
    params = load_vehicle(default_vehicle())
    optics = camera_params(width, height)
    scenery = load_scenery(WORLD)
    cid, _plane = open_world(params, dt=PHYSICS_DT, gui=False)
    try:
        camera = PyBulletCamera(cid, optics, renderer=renderer)  # EGL: after the plane, before the bodies
        add_scenery(cid, scenery)
        load_vehicles(cid, params, [VEHICLE_AT])
        camera.render(VEHICLE_AT, LEVEL)  # warm-up: first-frame allocations, textures
        clock, spent = time.perf_counter, 0.0
        for _ in range(frames):
            start = clock()
            camera.render(VEHICLE_AT, LEVEL)
            spent += clock() - start
        return spent / frames * 1e3
    finally:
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
    if renderer is Renderer.TINY:
        return RenderRun(render_ms_per_frame(renderer, width, height, frames=frames), TINY_IMPLEMENTATION)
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
    """The physics step alone, then the checkerboard flight without and with the camera (or the other
    way round: alternate the order between repeats so that a drift in the machine's speed cancels)."""
    run: dict[str, Any] = {"physics_step_us": measure.physics_step_us(vehicles=1)}
    order = [CAMERA_ON, CAMERA_OFF] if camera_first else [CAMERA_OFF, CAMERA_ON]
    for name in order:
        fly = measure.fly_once(FLIGHTS[name], duration=duration)
        images = None if fly.recorded is None else fly.recorded.get(IMAGE_TYPE, 0)
        run[name] = {"us_per_step": fly.us_per_step, "real_time_factor": fly.real_time_factor, "images": images}
        say(f"  camera: flight, {name}: {fly.us_per_step:.0f} us per step ({fly.real_time_factor:.2f}x real time)")
    return run


def camera_cost(run: dict[str, Any], rate: float) -> dict[str, float]:
    """What the camera adds in one repeat: wall ms per sim second, per frame, and per control step over
    the physics step of the same repeat."""
    on, off = run[CAMERA_ON], run[CAMERA_OFF]
    per_sim_s = (1.0 / on["real_time_factor"] - 1.0 / off["real_time_factor"]) * 1e3
    return {
        "wall_ms_per_sim_s": per_sim_s,
        "wall_ms_per_frame": per_sim_s / rate,
        "per_step_over_physics": (on["us_per_step"] - off["us_per_step"]) / run["physics_step_us"],
    }


def summarise(
    render_runs: Sequence[dict[str, Any]],
    flight_runs: Sequence[dict[str, Any]],
    *,
    frames: int,
    duration: float | None,
    unavailable: dict[str, str],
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
        "runs": {"render": list(render_runs), "flight": list(flight_runs)},
    }
    if flight_runs:
        costs = [camera_cost(r, flown.rate) for r in flight_runs]
        section["flight"] = {
            "duration": duration,
            "camera": {"rate": flown.rate, "width": flown.width, "height": flown.height},
            "physics_step_us": stat([r["physics_step_us"] for r in flight_runs]),
            **{
                name: {f: stat([r[name][f] for r in flight_runs]) for f in ("us_per_step", "real_time_factor")}
                for name in FLIGHTS
            },
            **{f: stat([c[f] for c in costs]) for f in costs[0]},
            # Frames the camera-on flight's bag holds per repeat (None: no bag): 0 says no frame went out.
            "images_recorded": {name: [r[name].get("images") for r in flight_runs] for name in FLIGHTS},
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
