"""APE and RPE on trajectories whose errors are known by construction."""

from __future__ import annotations

import numpy as np
import pytest

from quad_tools.trajectory.errors import TrajectoryError
from quad_tools.trajectory.evaluate import evaluate
from quad_tools.trajectory.metrics import ErrorStats, ape, distance_pairs, rpe
from quad_tools.trajectory.poses import Trajectory

N = 101
LINE = np.stack([np.linspace(0.0, 10.0, N), np.zeros(N), np.ones(N)], axis=1)  # 0.1 m per pose
LEVEL = [[0.0, 0.0, 0.0, 1.0]] * N


def _yawed(deg: float) -> list[list[float]]:
    half = np.radians(deg) / 2
    return [[0.0, 0.0, np.sin(half), np.cos(half)]] * N


def test_ape_of_a_constant_offset_and_yaw() -> None:
    truth = Trajectory.of(range(N), LINE, LEVEL)
    est = Trajectory.of(range(N), LINE + np.array([0.03, -0.04, 0.0]), _yawed(2.0))
    error = ape(truth, est)
    assert error.translation_m == pytest.approx(np.full(N, 0.05))
    assert error.rotation_deg == pytest.approx(np.full(N, 2.0))


def test_rpe_sees_drift_but_not_an_offset() -> None:
    truth = Trajectory.of(range(N), LINE, LEVEL)
    offset = Trajectory.of(range(N), LINE + 5.0, LEVEL)
    assert rpe(truth, offset, delta_m=1.0).translation_m == pytest.approx(np.zeros(10), abs=1e-12)
    # 2 % scale drift along x: over 1 m of estimated path (1.02 m per 10 poses) the error is 2 cm per pair.
    drift = Trajectory.of(range(N), LINE * [1.02, 1.0, 1.0], LEVEL)
    errors = rpe(truth, drift, delta_m=1.0).translation_m
    assert errors == pytest.approx(np.full(errors.size, 0.02 * 1.0), rel=1e-9)


def test_distance_pairs_restart_from_each_end() -> None:
    pairs = distance_pairs(LINE, 0.25)  # 0.1 m steps: every third pose
    assert pairs[:3].tolist() == [[0, 3], [3, 6], [6, 9]]


def test_statistics_are_evos() -> None:
    stats = ErrorStats.of(np.array([1.0, 2.0, 3.0, 4.0]))
    assert (stats.rmse, stats.mean, stats.median, stats.min, stats.max, stats.sse) == pytest.approx(
        (np.sqrt(7.5), 2.5, 2.5, 1.0, 4.0, 30.0)
    )
    assert stats.std == pytest.approx(np.sqrt(1.25))  # population std, numpy's default


def test_a_path_shorter_than_the_distance_is_reported_not_scored() -> None:
    short = Trajectory.of(range(N), LINE * 0.01, LEVEL)
    with pytest.raises(TrajectoryError, match=r"path is 0.100 m, shorter than the RPE distance 1 m"):
        rpe(short, short, delta_m=1.0)
    result = evaluate(short, short, rpe_delta_m=1.0)
    assert result.rpe is None and "shorter than the RPE distance" in result.rpe_note
    assert result.figures()["ape_translation_rmse_m"] == 0.0


@pytest.mark.parametrize("delta", [0.0, -1.0, float("nan")])
def test_bad_distances(delta: float) -> None:
    truth = Trajectory.of(range(N), LINE, LEVEL)
    with pytest.raises(TrajectoryError, match="RPE distance must be > 0 m"):
        evaluate(truth, truth, rpe_delta_m=delta)


def test_unassociated_lengths_are_refused() -> None:
    a = Trajectory.of(range(N), LINE, LEVEL)
    b = a.take(np.arange(10))
    with pytest.raises(TrajectoryError, match="101 and 10 poses"):
        ape(a, b)
