"""The fiducial estimator on the simulator's own frames: the hover's error bound, and the grid.

The bounds sit just above the maxima measured for docs/localisation.md ("Fiducial estimator",
2026-12-18, quad_estimators.fiducial_bench); each assertion names its measured value.
TinyRenderer gives the same pixels on every machine, so these frames are the measured ones: a
change that makes them worse should fail here and be measured again.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from quad_estimators.fiducial_bench import HOVER, grid_pose, hover, hover_poses, sweep
from quad_sim.physics.scenery import TAG_THICKNESS


def test_the_hover_in_front_of_the_pad_is_within_the_measured_bound() -> None:
    """15 poses at and around the paper's start (0, 0, 1) m in the fiducials world, every tag of it."""
    samples = hover()
    assert len(samples) == len(hover_poses()) == 15
    assert all(s.detected for s in samples)
    # Measured: 3.72 cm and 0.46 deg at most (pitched 5 deg up, the pad's tag out of view: only
    # the upright tags 4 to 7 m away); 0.09 cm at the start itself.
    assert max(s.position_error for s in samples) < 0.04
    assert max(math.degrees(s.rotation_error) for s in samples) < 0.5
    nominal = samples[1]  # no offset on x: the start itself
    assert nominal.position_error < 0.002
    assert 0 in nominal.tags


def test_the_pad_tag_alone_holds_the_hover_where_it_is_in_view() -> None:
    samples = hover(only=(0,))
    seen = [s for s in samples if s.detected]
    # Measured: in view from 14 of the 15 poses (not pitched 5 deg up), 2.18 cm and 0.64 deg at most.
    assert len(seen) == 14 and not samples[11].detected
    assert max(s.position_error for s in seen) < 0.025
    assert max(math.degrees(s.rotation_error) for s in seen) < 0.7


def test_the_grid_measures_each_distance_and_angle() -> None:
    samples = sweep((1.0, 3.0), (0.0, 45.0))
    assert [(s.distance, round(math.degrees(s.angle))) for s in samples] == [(1.0, 0), (1.0, 45), (3.0, 0), (3.0, 45)]
    assert all(s.detected and s.tags == (0,) for s in samples)
    # Measured: 0.20 cm from 1 m straight above the 0.6 m tag, 3.21 cm from 3 m at 45 deg.
    assert samples[0].position_error < 0.003
    assert samples[3].position_error < 0.035
    assert all(0.0 < s.corner_rms < 1.0 for s in samples)


def test_a_far_lone_tag_is_close_to_ambiguous_and_says_so() -> None:
    """6 m from the 0.6 m tag at 30 deg: IPPE's other pose (metres off) reprojects nearly as well."""
    (far,) = sweep((6.0,), (30.0,))
    near, other = sweep((1.5, 4.0), (45.0,))
    # Measured: 0.55 (squared errors 0.232 and 0.422 px^2); the right pose still won (46.47 cm off,
    # where the other was 5.95 m off). From 1.5 m the other pose fits far worse.
    assert 0.4 < far.ambiguity < 0.7 and far.position_error < 0.5
    assert near.ambiguity < 0.05 and other.ambiguity < far.ambiguity


def test_the_grid_camera_looks_at_the_tag_from_where_it_says() -> None:
    centre = np.array([0.0, 0.0, TAG_THICKNESS])
    for distance, angle in ((1.0, 0.0), (2.0, math.radians(60.0))):
        pose = grid_pose(distance, angle)
        sight = centre - pose.position
        assert np.linalg.norm(sight) == pytest.approx(distance)
        np.testing.assert_allclose(pose.rotation[:, 2], sight / distance, atol=1e-12)  # the optical axis
        assert math.acos(-sight[2] / distance) == pytest.approx(angle, abs=1e-9)
        assert pose.rotation[2, 0] == pytest.approx(0.0, abs=1e-12)  # level: image x stays horizontal
    assert HOVER == (0.0, 0.0, 1.0)
