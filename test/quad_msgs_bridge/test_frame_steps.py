"""The contract's frame steps are the simulator's camera schedule, frame for frame."""

from __future__ import annotations

import pytest

from quad_msgs_bridge.errors import ConfigError
from quad_msgs_bridge.frame_steps import FrameSteps, publication_delay
from quad_sim.sensors.camera_sensor import FrameSchedule

PERIOD = 2_000_000


@pytest.mark.parametrize("rate", [30.0, 25.0, 7.3, 500.0, 1.0])
def test_the_steps_are_the_simulators(rate: float) -> None:
    ours, sims = FrameSteps(rate, PERIOD), FrameSchedule(rate, PERIOD)
    assert [ours.step_of(k) for k in range(2000)] == [sims.step_of(k) for k in range(2000)]


def test_thirty_hertz_on_the_2_ms_tick() -> None:
    steps = FrameSteps(30.0, PERIOD)
    assert [steps.stamp_of(k) for k in range(4)] == [0, 34_000_000, 66_000_000, 100_000_000]


@pytest.mark.parametrize(
    ("rate", "period", "match"),
    [(0.0, PERIOD, "in \\(0, 500\\] Hz"), (600.0, PERIOD, "got 600"), (30.0, 0, "period must be > 0")],
)
def test_bad_settings(rate: float, period: int, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        FrameSteps(rate, period)


def test_the_publication_delay_is_the_simulators() -> None:
    """In process a frame goes out on its step; with W render workers the fewest steps to frame k + W."""
    from quad_sim.world.cameras import delay_steps

    assert [publication_delay(30.0, PERIOD, w) for w in (0, 1, 2, 3)] == [0, 16, 33, 50]
    assert publication_delay(500.0, PERIOD, 1) == 1
    for workers in (1, 2, 3):
        d = publication_delay(30.0, PERIOD, workers)
        steps = FrameSteps(30.0, PERIOD)
        assert all(steps.step_of(k + workers) - steps.step_of(k) >= d for k in range(3000))
        assert d == delay_steps(30.0, PERIOD, workers)
    with pytest.raises(ConfigError, match="camera workers must be an integer >= 0, got -1"):
        publication_delay(30.0, PERIOD, -1)
