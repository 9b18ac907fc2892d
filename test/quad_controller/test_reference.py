"""What every reference shares (reference.py): a point shifted for a formation, sampling, and the offset parameter."""

from __future__ import annotations

import math

import pytest

from quad_controller.reference import ReferencePoint, parse_offset, samples
from quad_controller.trajectories import Waypoint, WaypointSteps
from quad_msgs_bridge.errors import ConfigError


def test_a_shifted_point_moves_its_position_only() -> None:
    p = ReferencePoint((1.0, 2.0, 3.0), (0.1, 0.2, 0.3), (1.0, -1.0, 0.5), 0.7, 0.2)
    s = p.shifted((2.0, -1.0, 0.5))
    assert s == ReferencePoint((3.0, 1.0, 3.5), (0.1, 0.2, 0.3), (1.0, -1.0, 0.5), 0.7, 0.2)
    assert p.shifted((0.0, 0.0, 0.0)) == p


def test_samples_cover_both_ends_every_period() -> None:
    steps = WaypointSteps((Waypoint(1.0, (0.0, 0.0, 1.0), 0.0), Waypoint(1.0, (1.0, 0.0, 1.0), 0.0)))
    got = samples(steps, period=0.25, until=1.1)
    times = [t for t, _ in got]
    assert times == pytest.approx([0.0, 0.25, 0.5, 0.75, 1.0, 1.1])  # the last one clipped to until
    assert [p.position[0] for _, p in got] == [0.0, 0.0, 0.0, 0.0, 1.0, 1.0]
    assert [t for t, _ in samples(steps, period=0.5, until=1.0)] == [0.0, 0.5, 1.0]
    assert [t for t, _ in samples(steps, period=1.0, until=0.0)] == [0.0, 0.0]


@pytest.mark.parametrize(("value", "expected"), [([1, 2, 3], (1.0, 2.0, 3.0)), ((0.5, -1.0, 0.0), (0.5, -1.0, 0.0))])
def test_an_offset_is_three_finite_lengths(value: object, expected: tuple[float, float, float]) -> None:
    assert parse_offset(value) == expected


@pytest.mark.parametrize(
    ("value", "match"),
    [
        ([1.0, 2.0], r"offset: expected \[x, y, z\] in m, got \[1\.0, 2\.0\]"),
        ("abc", r"offset: expected \[x, y, z\] in m, got 'abc'"),
        (None, r"offset: expected \[x, y, z\] in m, got None"),
        (["a", 1, 2], r"offset: expected \[x, y, z\] in m"),
        ([1.0, math.nan, 0.0], r"offset: expected finite numbers \(m\), got \[1\.0, nan, 0\.0\]"),
        ([math.inf, 0.0, 0.0], r"offset: expected finite numbers \(m\)"),
    ],
)
def test_a_bad_offset_says_why(value: object, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        parse_offset(value)
