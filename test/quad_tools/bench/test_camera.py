"""quadsim bench's camera section: its options, the figures it derives within a repeat, its Markdown, and
one real TinyRenderer measurement that closes its client (no timing is asserted)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pybullet as p
import pytest

from quad_sim.sensors.pybullet_camera import PyBulletCamera, egl_available
from quad_tools.bench import camera as cam
from quad_tools.bench import measure
from quad_tools.bench.report import camera_section, render_camera_markdown
from quad_tools.cli import bench
from quad_tools.cli.main import build_parser
from quad_tools.errors import CliError

# -- the options ---------------------------------------------------------------------


def test_the_camera_options_parse() -> None:
    args = build_parser().parse_args(["bench"])
    assert (args.skip_camera, args.camera_only, args.camera_frames) == (False, False, 20)
    args = build_parser().parse_args(["bench", "--camera-only", "--camera-frames", "3", "--out", "/tmp/x"])
    assert (args.skip_camera, args.camera_only, args.camera_frames, args.out) == (False, True, 3, Path("/tmp/x"))
    assert build_parser().parse_args(["bench", "--skip-camera"]).skip_camera is True


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--camera-only", "--skip-camera"], r"--camera-only and --skip-camera exclude each other"),
        (["--camera-frames", "0"], r"--camera-frames must be >= 1, got 0"),
    ],
)
def test_bad_camera_options(argv: list[str], match: str, tmp_path: Path) -> None:
    args = build_parser().parse_args(["bench", *argv, "--out", str(tmp_path)])
    with pytest.raises(CliError, match=match):
        bench.main(args)
    assert not list(tmp_path.iterdir())  # refused before measuring anything


# -- --camera-only, on fake measurements -------------------------------------------------


def fake_measurements(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """Renders: tiny at 1 ms per 10k pixels, the ray caster at a quarter of that, EGL not available; flights:
    TinyRenderer adds 25 % per step in process, the ray caster 10 %."""
    flown: list[str] = []

    def render_run(renderer: Any, width: int, height: int, *, frames: int) -> cam.RenderRun:
        if cam.Renderer(renderer) is cam.Renderer.EGL:
            raise cam.RendererUnavailable("no libEGL on this system")
        if cam.Renderer(renderer) is cam.Renderer.RAYCAST:
            return cam.RenderRun(width * height / 4e4, cam.RAYCAST_IMPLEMENTATION)
        return cam.RenderRun(width * height / 1e4, cam.TINY_IMPLEMENTATION)

    def fly_once(extra: tuple[str, ...], *, duration: float) -> measure.FlyRun:
        name = next(n for n, args in cam.FLIGHTS.items() if args == extra)
        flown.append(name)
        # Off 1000 us; in process +25 %, one worker +20 %, two +15 %; the ray caster +10 %, +5 % with a worker.
        us = {
            cam.CAMERA_OFF: 1000.0,
            cam.CAMERA_IN_PROCESS: 1250.0,
            cam.CAMERA_ON: 1200.0,
            cam.CAMERA_TWO_WORKERS: 1150.0,
            cam.CAMERA_RAYCAST: 1100.0,
            cam.CAMERA_RAYCAST_WORKER: 1050.0,
        }[name]
        recorded = {"sensor_msgs/msg/Image": 0} if name != cam.CAMERA_OFF else {}
        return measure.FlyRun(us, 2000.0 / us, 0.3, 190.0, None, recorded)

    def frame_parts_ms(*, frames: int) -> dict[str, float]:
        return {k: float(i + 1) for i, k in enumerate(cam.PARTS)}

    monkeypatch.setattr(cam, "frame_parts_ms", frame_parts_ms)
    monkeypatch.setattr(cam, "render_run", render_run)
    monkeypatch.setattr(measure, "fly_once", fly_once)
    monkeypatch.setattr(measure, "physics_step_us", lambda vehicles: 100.0)
    return flown


def test_camera_only_writes_its_own_files_and_figures(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    flown = fake_measurements(monkeypatch)
    args = build_parser().parse_args(
        ["bench", "--camera-only", "--repeats", "2", "--duration", "2", "--out", str(tmp_path)]
    )
    assert bench.main(args) == 0
    assert sorted(f.name for f in tmp_path.iterdir()) == ["benchmarks-camera.json", "benchmarks-camera.md"]
    # The order of the flights alternates between repeats.
    assert flown == [*cam.FLIGHTS, *reversed(cam.FLIGHTS)]
    assert flown[:4] == [cam.CAMERA_OFF, cam.CAMERA_IN_PROCESS, cam.CAMERA_ON, cam.CAMERA_TWO_WORKERS]
    report = json.loads((tmp_path / "benchmarks-camera.json").read_text())
    section = report["camera"]
    assert section["renderers"]["tiny"]["ms_per_frame"]["320x240"]["median"] == pytest.approx(7.68)
    assert section["renderers"]["egl"] == {
        "available": False,
        "why_not": "no libEGL on this system",
        "implementation": None,
        "ms_per_frame": {"160x120": None, "320x240": None, "640x480": None},
    }
    flight = section["flight"]
    # The target's way (the ray caster in process): rtf 2.0 off, 2000/1100 on: 0.55 - 0.5 = 0.05 wall s per
    # sim s; 30 frames a sim s.
    assert flight["target_flight"] == cam.CAMERA_RAYCAST
    assert flight["wall_ms_per_sim_s"]["median"] == pytest.approx(50.0)
    assert flight["wall_ms_per_frame"]["median"] == pytest.approx(50.0 / 30)
    assert flight["per_step_over_physics"]["median"] == pytest.approx(1.0)  # (1100 - 1000) / 100
    costs = flight["costs"]
    assert costs[cam.CAMERA_ON]["per_step_over_physics"]["median"] == pytest.approx(2.0)
    assert costs[cam.CAMERA_IN_PROCESS]["per_step_over_physics"]["median"] == pytest.approx(2.5)
    assert costs[cam.CAMERA_TWO_WORKERS]["per_step_over_physics"]["median"] == pytest.approx(1.5)
    assert costs[cam.CAMERA_RAYCAST_WORKER]["per_step_over_physics"]["median"] == pytest.approx(0.5)
    assert flight["workers"] == {
        cam.CAMERA_IN_PROCESS: 0,
        cam.CAMERA_ON: 1,
        cam.CAMERA_TWO_WORKERS: 2,
        cam.CAMERA_RAYCAST: 0,
        cam.CAMERA_RAYCAST_WORKER: 1,
    }
    assert flight["delay_steps"] == {
        cam.CAMERA_IN_PROCESS: 0,
        cam.CAMERA_ON: 16,
        cam.CAMERA_TWO_WORKERS: 33,
        cam.CAMERA_RAYCAST: 0,
        cam.CAMERA_RAYCAST_WORKER: 16,
    }
    assert flight["renderers"][cam.CAMERA_RAYCAST] == "raycast" and flight["renderers"][cam.CAMERA_ON] == "tiny"
    assert flight["images_recorded"]["camera on"] == [0, 0]
    assert section["parts_ms"]["no_mask"]["median"] == 2.0
    text = (tmp_path / "benchmarks-camera.md").read_text()
    assert text.startswith("# Benchmarks: the camera\n")
    assert "| tiny | 1.9 | 7.7 | 30.7 | TinyRenderer (PyBullet's CPU rasteriser, in this process) |" in text
    assert "| egl | not available | - | - | not available: no libEGL on this system |" in text
    assert (
        "A 30 Hz 320x240 camera (camera on, raycast, in process, the target's way) costs 50.0 wall ms per sim "
        "second, beside a physics step of 100.0 us" in text
    )
    assert "| getCameraImage with ER_NO_SEGMENTATION_MASK (what the camera asks for) | 2.00 |" in text
    assert "The camera-on flights recorded no image" in text


def test_skip_graph_measures_the_renders_only(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    flown = fake_measurements(monkeypatch)
    args = build_parser().parse_args(
        ["bench", "--camera-only", "--skip-graph", "--repeats", "1", "--out", str(tmp_path)]
    )
    assert bench.main(args) == 0
    assert flown == []
    text = (tmp_path / "benchmarks-camera.md").read_text()
    assert "| tiny | 1.9 | 7.7 | 30.7 |" in text
    assert "The flight with the camera on: not run (--skip-graph)." in text


def test_the_full_bench_has_the_camera_section(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    fake_measurements(monkeypatch)
    argv = ["bench", "--skip-graph", "--repeats", "1", "--physics-seconds", "0.02", "--out", str(tmp_path)]
    assert bench.main(build_parser().parse_args(argv)) == 0
    assert sorted(f.name for f in tmp_path.iterdir()) == ["benchmarks.json", "benchmarks.md"]
    text = (tmp_path / "benchmarks.md").read_text()
    assert "## Camera" in text and "| tiny | 1.9 | 7.7 | 30.7 |" in text
    assert json.loads((tmp_path / "benchmarks.json").read_text())["camera"]["flight"] is None


def test_a_renderer_that_fails_is_not_tried_again() -> None:
    tried: list[str] = []

    def failing(renderer: Any, width: int, height: int, *, frames: int) -> cam.RenderRun:
        tried.append(f"{cam.Renderer(renderer).value} {width}")
        if cam.Renderer(renderer) is cam.Renderer.EGL and width > 160:
            raise cam.RendererUnavailable("the EGL measurement failed (killed by signal 11): no output")
        return cam.RenderRun(1.0, "x")

    unavailable: dict[str, str] = {}
    with pytest.MonkeyPatch.context() as m:
        m.setattr(cam, "render_run", failing)
        first = cam.render_repeat(frames=1, unavailable=unavailable)
        second = cam.render_repeat(frames=1, unavailable=unavailable)
    every = ["tiny 160", "tiny 320", "tiny 640", "raycast 160", "raycast 320", "raycast 640"]
    assert tried == [*every, "egl 160", "egl 320", *every]
    assert first["render_ms"]["egl"] == {"160x120": 1.0} and "egl" not in second["render_ms"]
    section = cam.summarise([first, second], [], frames=1, duration=None, unavailable=unavailable)
    lines = camera_section(section, skipped="--skip-camera")
    assert (
        "| egl | 1.0 | - | - | x; then failed: the EGL measurement failed (killed by signal 11): no output |" in lines
    )


# -- the Markdown of a hand-made section ------------------------------------------------------


def stat(median: float, lo: float, hi: float) -> dict[str, float]:
    return {"median": median, "min": lo, "max": hi, "n": 3}


def hand_made_section(*, images: list[int | None]) -> dict[str, Any]:
    none = {"160x120": None, "320x240": None, "640x480": None}
    return {
        "frames": 20,
        "world": "checkerboard",
        "resolutions": ["160x120", "320x240", "640x480"],
        "renderers": {
            "tiny": {
                "available": True,
                "why_not": None,
                "implementation": "TinyRenderer",
                "ms_per_frame": {
                    "160x120": stat(9, 8, 10),
                    "320x240": stat(31, 30, 35),
                    "640x480": stat(120, 118, 130),
                },
            },
            "egl": {
                "available": False,
                "why_not": "pybullet has no eglRenderer plugin here",
                "implementation": None,
                "ms_per_frame": none,
            },
        },
        "flight": {
            "duration": 6.0,
            "camera": {"rate": 30.0, "width": 320, "height": 240},
            "physics_step_us": stat(160.0, 150.0, 170.0),
            "camera off": {"us_per_step": stat(800, 780, 820), "real_time_factor": stat(2.5, 2.4, 2.6)},
            "camera on, in process": {
                "us_per_step": stat(2800, 2700, 2900),
                "real_time_factor": stat(0.71, 0.69, 0.74),
            },
            "camera on": {"us_per_step": stat(1600, 1500, 1700), "real_time_factor": stat(1.25, 1.2, 1.3)},
            "flights": ["camera off", "camera on, in process", "camera on"],
            "workers": {"camera on, in process": 0, "camera on": 1},
            "delay_steps": {"camera on, in process": 0, "camera on": 16},
            "wall_ms_per_sim_s": stat(400.0, 350.0, 450.0),
            "wall_ms_per_frame": stat(13.3, 11.7, 15.0),
            "per_step_over_physics": stat(5.0, 4.5, 5.5),
            "costs": {
                "camera on, in process": {
                    "wall_ms_per_sim_s": stat(1000.0, 950.0, 1050.0),
                    "wall_ms_per_frame": stat(33.3, 31.7, 35.0),
                    "per_step_over_physics": stat(12.5, 11.8, 13.0),
                },
                "camera on": {
                    "wall_ms_per_sim_s": stat(400.0, 350.0, 450.0),
                    "wall_ms_per_frame": stat(13.3, 11.7, 15.0),
                    "per_step_over_physics": stat(5.0, 4.5, 5.5),
                },
            },
            "target": 5.0,
            "images_recorded": {"camera off": [0, 0, 0], "camera on, in process": images, "camera on": images},
        },
    }


def test_the_camera_section_renders_renderers_flights_and_the_camera_off_note() -> None:
    lines = camera_section(hand_made_section(images=[360, 362, 360]), skipped="--skip-camera")
    text = "\n".join(lines)
    assert "## Camera" in lines
    assert "| renderer | 160x120 | 320x240 | 640x480 | what ran |" in lines
    assert "| tiny | 9.0 (8.0 - 10.0) | 31.0 (30.0 - 35.0) | 120.0 (118.0 - 130.0) | TinyRenderer |" in lines
    assert "| egl | not available | - | - | not available: pybullet has no eglRenderer plugin here |" in lines
    assert "| camera off: `--world checkerboard` | - | - | - | 800 (780 - 820) | 2.50 (2.40 - 2.60) |" in lines
    row = "| camera on, in process: `--sensors camera` | tiny | 0 | 0 | 2800 (2700 - 2900) | 0.71 (0.69 - 0.74) |"
    assert row in lines
    assert "| camera on: `--sensors camera` | tiny | 1 | 16 | 1600 (1500 - 1700) | 1.25 (1.20 - 1.30) |" in lines
    assert "| the camera's cost, within each repeat | camera on, in process | camera on |" in lines
    assert "| wall ms per sim second | 1000.0 (950.0 - 1050.0) | 400.0 (350.0 - 450.0) |" in lines
    assert (
        "| the same per frame (30 frames per sim second), ms | 33.30 (31.70 - 35.00) | 13.30 (11.70 - 15.00) |" in lines
    )
    assert "physics step alone (one control period, 1 vehicle): 160.0 (150.0 - 170.0) us." in lines
    assert "| **per control step / one physics step** | 12.50 (11.80 - 13.00) | 5.00 (4.50 - 5.50) |" in lines
    assert (
        "A 30 Hz 320x240 camera (camera on, the target's way) costs 400.0 wall ms per sim second, beside a "
        "physics step of 160.0 us" in text
    )
    assert "Images (colour and depth) in the camera-on flight's bag, per repeat: 360, 362, 360." in lines
    assert "recorded no image" not in text
    assert lines[-1].startswith("The camera-off rows are the flight of the default-layout targets")
    assert "nothing is added to the camera-off path" in lines[-1]


def test_the_camera_section_says_when_no_image_went_out_or_it_did_not_run() -> None:
    text = "\n".join(camera_section(hand_made_section(images=[0, 0, 0]), skipped="--skip-camera"))
    assert "The camera-on flights recorded no image" in text
    assert camera_section(None, skipped="--skip-camera")[-1] == "(not run: --skip-camera)"
    machine = dict.fromkeys(("cpu", "cores", "memory", "os", "python", "pybullet", "rclpy", "date"), "x")
    page = render_camera_markdown({"machine": machine, "repeats": 3, "duration": 6.0, "camera": None})
    assert "# Benchmarks: the camera" in page and "(not run: --skip-camera)" in page


# -- the measurement's own parts -------------------------------------------------------------------


EGL_STDOUT = """Loaded EGL 1.5 after reload.
GL_VENDOR=Mesa/X.org
GL_RENDERER=llvmpipe (LLVM 15.0.6, 256 bits)
GL_VERSION=4.5 (Core Profile) Mesa 22.3.6
camera-render: 42.5 ms per frame
Destroy EGL OpenGL window.
"""


def test_the_egl_process_s_figure_and_implementation_are_parsed() -> None:
    run = cam.parse_render_output(0, EGL_STDOUT, "")
    assert run == cam.RenderRun(42.5, "EGL: llvmpipe (LLVM 15.0.6, 256 bits), OpenGL 4.5 (Core Profile) Mesa 22.3.6")
    assert cam.egl_implementation("camera-render: 1 ms per frame\n") == "EGL (plugin eglRenderer)"
    with pytest.raises(cam.RendererUnavailable, match=r"failed \(killed by signal 11\): no output"):
        cam.parse_render_output(-11, "", "")
    with pytest.raises(cam.RendererUnavailable, match=r"failed \(exit code 3\): camera-render: no driver"):
        cam.parse_render_output(3, "", "pybullet build time\ncamera-render: no driver\n")


def test_the_camera_cost_is_the_difference_per_sim_second() -> None:
    run = {
        "physics_step_us": 200.0,
        cam.CAMERA_OFF: {"us_per_step": 1000.0, "real_time_factor": 2.0},
        cam.CAMERA_ON: {"us_per_step": 1500.0, "real_time_factor": 4 / 3},
        cam.CAMERA_IN_PROCESS: {"us_per_step": 2000.0, "real_time_factor": 1.0},
    }
    cost = cam.camera_cost(run, 25.0)
    assert cost["wall_ms_per_sim_s"] == pytest.approx(250.0)
    assert cost["wall_ms_per_frame"] == pytest.approx(10.0)
    assert cost["per_step_over_physics"] == pytest.approx(2.5)
    assert cost["us_per_step"] == pytest.approx(500.0)
    assert cam.camera_cost(run, 25.0, cam.CAMERA_IN_PROCESS)["per_step_over_physics"] == pytest.approx(5.0)


def test_the_camera_target_is_the_default_flights_ratio() -> None:
    """Issue 22's row of the Targets table, from the camera section."""
    target = bench.camera_target(hand_made_section(images=[1]), measure)
    assert target is not None
    assert target["name"] == "the camera (30 Hz 320x240, tiny, 1 render worker)"  # a report from before the ray caster
    assert (target["ratio"]["median"], target["limit"], target["met"]) == (5.0, 5.0, True)
    assert target["absolute"] == "800 us / 160 us"  # 1600 - 800 us per step with it, beside the physics step
    # Kept within each repeat (the median of the repeats' differences), it is read from there.
    section = hand_made_section(images=[1])
    section["flight"]["costs"]["camera on"]["us_per_step"] = stat(750.0, 700.0, 900.0)
    within = bench.camera_target(section, measure)
    assert within is not None and within["absolute"] == "750 us / 160 us"
    assert bench.camera_target(None, measure) is None
    assert bench.camera_target({"flight": None}, measure) is None


def test_a_frame_s_parts_are_measured_with_a_real_renderer_and_worker() -> None:
    """No timing asserted: every part ran, and the worker it started is gone."""
    parts = cam.frame_parts_ms(frames=1)
    assert list(parts) == list(cam.PARTS) and all(v > 0 for v in parts.values())
    with pytest.raises(ValueError, match="frames must be >= 1, got 0"):
        cam.frame_parts_ms(frames=0)


def test_the_bag_s_messages_are_counted_by_type(tmp_path: Path) -> None:
    (tmp_path / "metadata.yaml").write_text(
        "rosbag2_bagfile_information:\n  topics_with_message_count:\n"
        "  - message_count: 60\n    topic_metadata: {name: /camera/image_raw, type: sensor_msgs/msg/Image}\n"
        "  - message_count: 60\n    topic_metadata: {name: /camera/depth, type: sensor_msgs/msg/Image}\n"
        "  - message_count: 1000\n    topic_metadata: {name: /clock, type: rosgraph_msgs/msg/Clock}\n"
    )
    assert measure.recorded_by_type(tmp_path) == {"sensor_msgs/msg/Image": 120, "rosgraph_msgs/msg/Clock": 1000}
    assert measure.recorded_by_type(tmp_path / "no-bag") is None


def opened_clients(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Record every client render_ms_per_frame opens."""
    opened: list[int] = []
    real = cam.open_world

    def spy(*args: Any, **kwargs: Any) -> tuple[int, int]:
        cid, plane = real(*args, **kwargs)
        opened.append(cid)
        return cid, plane

    monkeypatch.setattr(cam, "open_world", spy)
    return opened


def test_tiny_renders_a_positive_time_and_closes_its_client(monkeypatch: pytest.MonkeyPatch) -> None:
    opened = opened_clients(monkeypatch)
    ms = cam.render_ms_per_frame("tiny", 32, 24, frames=2)
    assert ms > 0.0
    assert len(opened) == 1 and p.getConnectionInfo(physicsClientId=opened[0])["isConnected"] == 0


def test_the_client_is_closed_on_error_too(monkeypatch: pytest.MonkeyPatch) -> None:
    opened = opened_clients(monkeypatch)

    def broken(self: PyBulletCamera, position: Any, orientation: Any) -> None:
        raise RuntimeError("renderer broke")

    monkeypatch.setattr(PyBulletCamera, "render", broken)
    with pytest.raises(RuntimeError, match="renderer broke"):
        cam.render_ms_per_frame("tiny", 32, 24, frames=2)
    assert len(opened) == 1 and p.getConnectionInfo(physicsClientId=opened[0])["isConnected"] == 0
    with pytest.raises(ValueError, match="frames must be >= 1"):
        cam.render_ms_per_frame("tiny", 32, 24, frames=0)


@pytest.mark.skipif(not egl_available(), reason="no EGL here (libEGL or pybullet's eglRenderer plugin missing)")
def test_egl_is_measured_in_a_process_of_its_own() -> None:
    run = cam.render_run("egl", 32, 24, frames=2)
    assert run.ms_per_frame > 0.0 and run.implementation.startswith("EGL")


def test_egl_where_it_cannot_load_says_why(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(cam, "egl_available", lambda: False)
    monkeypatch.setattr(cam.ctypes.util, "find_library", lambda name: None)
    with pytest.raises(cam.RendererUnavailable, match="no libEGL on this system"):
        cam.render_run("egl", 32, 24, frames=2)
