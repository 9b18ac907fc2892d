"""The camera's schedule (which sensor steps carry a frame) and its sampling, with a stand-in renderer."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pytest

from quad_sim.errors import SimConfigError
from quad_sim.sensors.camera import CameraInfo, Renderer, camera_info
from quad_sim.sensors.camera_config import CameraParams
from quad_sim.sensors.camera_sensor import CameraSensor, FrameSchedule

TICK_NS = 2_000_000  # the 500 Hz sensor step


def due_stamps(schedule: FrameSchedule, steps: int) -> list[int]:
    return [n * schedule.period_ns for n in range(steps) if schedule.due(n * schedule.period_ns)]


def test_30_hz_on_the_500_hz_tick_is_31_frames_a_second_each_on_the_step_nearest_its_time() -> None:
    stamps = due_stamps(FrameSchedule(30.0, TICK_NS), 501)  # t = 0 ... 1 s
    assert len(stamps) == 31  # k / 30 s for k = 0 ... 30
    for k, stamp in enumerate(stamps):
        assert abs(stamp - k * 1e9 / 30.0) <= TICK_NS / 2  # the nearest step
    # 33.3 ms a frame on a 2 ms tick: 34 ms, 32 ms, 34 ms ... and never a drift.
    assert stamps[:4] == [0, 34_000_000, 66_000_000, 100_000_000]
    assert set(np.diff(stamps)) == {32_000_000, 34_000_000}


@pytest.mark.parametrize(("rate", "every"), [(500.0, 1), (250.0, 2), (50.0, 10), (1.0, 500)])
def test_a_rate_that_divides_the_tick_takes_every_kth_step(rate: float, every: int) -> None:
    stamps = due_stamps(FrameSchedule(rate, TICK_NS), 2001)
    assert stamps == list(range(0, 2001 * TICK_NS, every * TICK_NS))


def test_a_rate_just_below_the_tick_skips_nothing_and_sends_nothing_twice() -> None:
    schedule = FrameSchedule(499.0, TICK_NS)
    stamps = due_stamps(schedule, 100_000)
    assert len(stamps) == len(set(stamps))
    # Frame k goes out on step round(k * 500 / 499): every k whose step is below 100 000.
    assert len(stamps) == math.floor((100_000 - 0.5) * 499 / 500) + 1


def test_an_odd_rate_does_not_drift_over_hours() -> None:
    schedule = FrameSchedule(7.0, TICK_NS)
    k = 7 * 3600 * 3  # three hours in
    assert abs(schedule.step_of(k) * TICK_NS - k * 1e9 / 7.0) <= TICK_NS / 2


def test_a_schedule_that_missed_steps_sends_the_frame_on_the_next_one_it_sees() -> None:
    schedule = FrameSchedule(30.0, TICK_NS)
    assert schedule.due(0)
    assert schedule.due(40_000_000)  # frame 1 (34 ms) was not asked for on its own step
    assert not schedule.due(42_000_000)
    assert schedule.due(66_000_000)


def test_a_rate_above_the_sensor_rate_is_refused_naming_it() -> None:
    with pytest.raises(SimConfigError, match=r"camera.rate = 501 Hz is out of range .*<= the sensor rate 500 Hz"):
        FrameSchedule(501.0, TICK_NS)


def test_a_bad_tick_is_refused() -> None:
    with pytest.raises(SimConfigError, match="sensor_period_ns must be > 0, got 0"):
        FrameSchedule(30.0, 0)


@dataclass(frozen=True)
class _Rendered:
    rgb: np.ndarray
    depth: np.ndarray


class StandIn:
    """Renders an image whose first pixel is the x position in cm: which pose was asked for shows."""

    renderer = Renderer.TINY

    def __init__(self, params: CameraParams) -> None:
        self.params = params
        self.info: CameraInfo = camera_info(params)
        self.poses: list[tuple[float, ...]] = []

    def render(self, position: Sequence[float], orientation: Sequence[float]) -> _Rendered:
        self.poses.append(tuple(position) + tuple(orientation))
        rgb = np.zeros((self.params.height, self.params.width, 3), np.uint8)
        rgb[0, 0, 0] = round(100 * position[0])
        return _Rendered(rgb, np.full((self.params.height, self.params.width), 2.0, np.float32))


def test_the_sensor_renders_the_pose_it_is_given_and_stamps_the_frame_with_the_step() -> None:
    source = StandIn(CameraParams(enabled=True, rate=250.0, width=4, height=3))
    camera = CameraSensor(source, TICK_NS)
    frames = []
    for n in range(5):
        stamp = n * TICK_NS
        if camera.due(stamp):
            frames.append(camera.sample(stamp, (0.01 * n, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0)))
    assert [f.stamp_ns for f in frames] == [0, 4_000_000, 8_000_000]
    assert [int(f.rgb[0, 0, 0]) for f in frames] == [0, 2, 4]
    assert frames[0].rgb.shape == (3, 4, 3) and frames[0].depth.dtype == np.float32
    assert camera.info.width == 4 and camera.info.height == 3
