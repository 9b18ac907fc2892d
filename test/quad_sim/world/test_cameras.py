"""The camera pipeline's schedule, on stand-in renderers: which step renders a frame, which publishes it."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

from quad_sim.errors import SimConfigError
from quad_sim.sensors.camera import Renderer
from quad_sim.sensors.camera_config import CameraParams
from quad_sim.sensors.camera_sensor import CameraSensor
from quad_sim.sensors.image_noise import image_noises
from quad_sim.sensors.render_backend import BodyPose, InProcessRenderer, RenderError, RenderJob, View
from quad_sim.state import RigidBodyState
from quad_sim.world.cameras import MAX_WORKERS, CameraPipeline, check_workers, delay_steps

TICK_NS = 2_000_000  # the 500 Hz sensor step


class _Pixels:
    def __init__(self, value: int) -> None:
        self.rgb = np.full((2, 2, 3), value % 256, dtype=np.uint8)
        self.depth = np.full((2, 2), float(value), dtype=np.float32)


class FakeCamera:
    """A FrameSource whose 'image' is the x position it was rendered from (in mm), so a frame names its state."""

    def __init__(self, rate: float = 30.0) -> None:
        self.params = CameraParams(enabled=True, width=2, height=2, rate=rate)
        self.renderer = Renderer.TINY
        self.info = None

    def render(self, position: object, orientation: object) -> _Pixels:
        return _Pixels(round(1000 * float(position[0])))  # type: ignore[index]


class Recording:
    """A ViewRenderer that says which tick began and ended each job, and draws what FakeCamera draws."""

    def __init__(self, log: list[tuple[str, int, int]], name: int, clock: list[int]) -> None:
        self.renderer = Renderer.TINY
        self._log, self._name, self._clock = log, name, clock
        self._job: RenderJob | None = None

    @property
    def busy(self) -> bool:
        return self._job is not None

    def begin(self, job: RenderJob) -> None:
        if self._job is not None:
            raise RenderError("begun twice")
        self._log.append(("begin", self._name, self._clock[0]))
        self._job = job

    def end(self) -> list[View]:
        assert self._job is not None
        job, self._job = self._job, None
        self._log.append(("end", self._name, self._clock[0]))
        xs = [round(1000 * job.bodies[i].position[0]) for i in job.cameras]
        return [View(_Pixels(x).rgb, np.zeros((2, 2), np.float32)) for x in xs]

    def close(self) -> None:
        self._job = None


def state(x: float) -> RigidBodyState:
    return RigidBodyState(np.array([x, 0.0, 1.0]), np.array([0.0, 0.0, 0.0, 1.0]), np.zeros(3), np.zeros(3))


def fly(pipeline: CameraPipeline, steps: int, clock: list[int], vehicles: int = 1) -> list[tuple[int, int, int]]:
    """(publishing tick, vehicle, the frame's stamp tick) for each frame, the state at tick k having x = k mm."""
    out = []
    for tick in range(steps + 1):
        clock[0] = tick
        for i, frame in pipeline.step(tick * TICK_NS, [state(tick / 1000 + 10 * v) for v in range(vehicles)]):
            assert int(frame.rgb[0, 0, 0]) == (frame.stamp_ns // TICK_NS + 10_000 * i) % 256  # the state of its stamp
            out.append((tick, i, frame.stamp_ns // TICK_NS))
    for i, frame in pipeline.drain():
        out.append((steps, i, frame.stamp_ns // TICK_NS))
    return out


def frame_ticks(steps: int) -> list[int]:
    return [s for s in (round(k * 50 / 3) for k in range(steps)) if s <= steps]


def test_the_delay_is_zero_in_process_and_the_fewest_steps_to_the_wth_next_frame_with_workers() -> None:
    assert delay_steps(30.0, TICK_NS, 0) == 0
    assert delay_steps(30.0, TICK_NS, 1) == 16  # frames 16 or 17 steps apart
    assert delay_steps(30.0, TICK_NS, 2) == 33  # frame k + 2 is 33 or 34 steps after frame k
    assert delay_steps(500.0, TICK_NS, 1) == 1  # a frame every step: out on the next one
    for workers in (1, 2, 3):  # never a frame k + W before frame k is out
        d = delay_steps(30.0, TICK_NS, workers)
        ticks = frame_ticks(1000)
        assert all(b - a >= d for a, b in zip(ticks, ticks[workers:], strict=False))


def test_camera_workers_is_checked_with_one_line() -> None:
    assert check_workers(0) == 0 and check_workers(MAX_WORKERS) == MAX_WORKERS
    for bad in (-1, MAX_WORKERS + 1, 1.5, True, "1"):
        with pytest.raises(SimConfigError, match=r"camera_workers must be an integer in \[0, 8\]"):
            check_workers(bad)


@pytest.mark.parametrize("workers", [1, 2])
def test_each_frame_is_of_its_step_and_published_a_fixed_delay_later(workers: int) -> None:
    log: list[tuple[str, int, int]] = []
    clock = [0]
    renderers = [Recording(log, w, clock) for w in range(workers)]
    d = delay_steps(30.0, TICK_NS, workers)
    pipeline = CameraPipeline([CameraSensor(FakeCamera(), TICK_NS)], renderers, delay_steps=d, sensor_period_ns=TICK_NS)
    out = fly(pipeline, 500, clock)
    ticks = frame_ticks(500)
    assert [stamp for _, _, stamp in out] == ticks  # every frame, once, in order
    # On its stamp's step + d, or at the run's last step for those still in flight when it ends.
    assert [pub for pub, _, _ in out] == [min(t + d, 500) for t in ticks]
    begun = [(w, t) for kind, w, t in log if kind == "begin"]
    assert begun == [(k % workers, t) for k, t in enumerate(ticks)]  # the workers in turn


def test_in_process_each_frame_goes_out_on_its_own_step() -> None:
    camera = FakeCamera()
    pipeline = CameraPipeline(
        [CameraSensor(camera, TICK_NS)], [InProcessRenderer([camera])], delay_steps=0, sensor_period_ns=TICK_NS
    )
    out = fly(pipeline, 100, [0])
    assert [(pub, stamp) for pub, _, stamp in out] == [(t, t) for t in frame_ticks(100)]


def test_several_vehicles_each_get_their_own_view_and_one_without_a_camera_none() -> None:
    log: list[tuple[str, int, int]] = []
    clock = [0]
    cameras = [CameraSensor(FakeCamera(), TICK_NS), None, CameraSensor(FakeCamera(), TICK_NS)]
    pipeline = CameraPipeline(cameras, [Recording(log, 0, clock)], delay_steps=16, sensor_period_ns=TICK_NS)
    out = fly(pipeline, 50, clock, vehicles=3)
    assert [(i, stamp) for _, i, stamp in out] == [(i, t) for t in frame_ticks(50) for i in (0, 2)]


def test_a_renderer_needed_before_its_frames_step_hands_it_over_early_and_the_step_stays() -> None:
    """A frame every step, one renderer, a delay of 2: frame k + 1 is due before frame k's step."""
    log: list[tuple[str, int, int]] = []
    clock = [0]
    pipeline = CameraPipeline(
        [CameraSensor(FakeCamera(rate=500.0), TICK_NS)],
        [Recording(log, 0, clock)],
        delay_steps=2,
        sensor_period_ns=TICK_NS,
    )
    out = fly(pipeline, 10, clock)
    assert [(pub, stamp) for pub, _, stamp in out] == [(min(t + 2, 10), t) for t in range(11)]
    ends = [t for kind, _, t in log if kind == "end"]
    assert ends[:3] == [1, 2, 3]  # each collected when the renderer was needed again, a step after it began


def test_a_run_whose_first_frame_is_late_keeps_every_frames_delay() -> None:
    """The schedule lets frame 0 go out on step 1 when step 0 was never sampled; with two workers the
    third frame's worker is then still busy at its step (33 steps after frame 0's 1): no error, same delay."""
    log: list[tuple[str, int, int]] = []
    clock = [0]
    d = delay_steps(30.0, TICK_NS, 2)
    renderers = [Recording(log, w, clock) for w in range(2)]
    pipeline = CameraPipeline([CameraSensor(FakeCamera(), TICK_NS)], renderers, delay_steps=d, sensor_period_ns=TICK_NS)
    out = []
    for tick in range(1, 201):
        clock[0] = tick
        out += [(tick, f.stamp_ns // TICK_NS) for _, f in pipeline.step(tick * TICK_NS, [state(tick / 1000)])]
    stamps = [max(t, 1) for t in frame_ticks(200)]
    assert [stamp for _, stamp in out] == [t for t in stamps if t + d <= 200]
    assert all(pub == stamp + d for pub, stamp in out)


def noisy_frames(workers: int, seed: int) -> dict[int, bytes]:
    """stamp tick -> the published colour bytes, of a camera with image noise over 200 steps."""
    log: list[tuple[str, int, int]] = []
    clock = [0]
    camera = FakeCamera()
    camera.params = dataclasses.replace(camera.params, colour_noise=6.0)
    renderers: list[Any] = [Recording(log, w, clock) for w in range(max(workers, 1))]
    pipeline = CameraPipeline(
        [CameraSensor(camera, TICK_NS)],
        renderers,
        delay_steps=delay_steps(30.0, TICK_NS, workers),
        sensor_period_ns=TICK_NS,
        noises=image_noises([camera.params], seed),
    )
    out = {}
    for tick in range(201):
        clock[0] = tick
        for _, f in pipeline.step(tick * TICK_NS, [state(tick / 1000)]):
            out[f.stamp_ns // TICK_NS] = f.rgb.tobytes()
    out |= {f.stamp_ns // TICK_NS: f.rgb.tobytes() for _, f in pipeline.drain()}
    return out


def test_image_noise_is_drawn_in_frame_order_so_it_is_the_same_whatever_the_delay() -> None:
    reference = noisy_frames(0, seed=4)
    assert len(reference) == len(frame_ticks(200))
    assert noisy_frames(1, seed=4) == reference == noisy_frames(2, seed=4)
    assert noisy_frames(0, seed=5) != reference
    # It is noise on the rendered frame: each frame's bytes stay near the state it was drawn from.
    for tick, data in reference.items():
        values = np.frombuffer(data, np.uint8).astype(float)
        assert abs(values.mean() - tick % 256) < 4 * 6.0


def test_the_pipeline_refuses_what_it_cannot_schedule() -> None:
    cameras = [CameraSensor(FakeCamera(), TICK_NS)]
    with pytest.raises(SimConfigError, match="camera pipeline: 2 image noises for 1 vehicles"):
        CameraPipeline(
            cameras, [InProcessRenderer([FakeCamera()])], delay_steps=0, sensor_period_ns=TICK_NS, noises=[None, None]
        )
    with pytest.raises(SimConfigError, match="camera pipeline: no renderer"):
        CameraPipeline(cameras, [], delay_steps=0, sensor_period_ns=TICK_NS)
    with pytest.raises(SimConfigError, match="delay_steps must be >= 0, got -1"):
        CameraPipeline(cameras, [InProcessRenderer([FakeCamera()])], delay_steps=-1, sensor_period_ns=TICK_NS)


def test_the_in_process_renderer_says_what_is_wrong() -> None:
    with pytest.raises(RenderError, match="no vehicle has a camera"):
        InProcessRenderer([None])
    renderer = InProcessRenderer([FakeCamera(), None])
    pose = BodyPose((0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))
    with pytest.raises(RenderError, match="ended that was never begun"):
        renderer.end()
    with pytest.raises(RenderError, match="vehicle 1 has no camera"):
        renderer.begin(RenderJob((pose, pose), (1,)))
    renderer.begin(RenderJob((pose, pose), (0,)))
    assert renderer.busy
    with pytest.raises(RenderError, match="begun while the previous one was not ended"):
        renderer.begin(RenderJob((pose, pose), (0,)))
    assert len(renderer.end()) == 1 and not renderer.busy
    with pytest.raises(RenderError, match=r"cameras \[2\] name no vehicle \(there are 2\)"):
        RenderJob((pose, pose), (2,))
