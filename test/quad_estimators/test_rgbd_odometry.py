"""RGB-D odometry on the simulator's own frames: it follows a known circle with bounded drift, the
same run gives the same poses, and bad settings and inputs are one line."""

from __future__ import annotations

import numpy as np
import pytest

from quad_estimators.errors import EstimatorError
from quad_estimators.fiducial import mount_of
from quad_estimators.odometry_bench import OdometryRun, run_circle
from quad_estimators.rgbd_odometry import OdometrySettings, RgbdOdometry
from quad_msgs_bridge.errors import ConfigError
from quad_sim.sensors.sensor_config import load_sensors

# Measured 2026-12-18 (python -m quad_estimators.odometry_bench): the 1 m circle at 0.5 m/s over
# the checkerboard for 6 s (3.0 m of path), no frame lost: 4.1 cm rms, 6.8 cm (2.3 %) at the end.
RMS_BOUND_M = 0.06
FINAL_BOUND_M = 0.10


@pytest.fixture(scope="module")
def circle() -> OdometryRun:
    return run_circle(seconds=6.0)


def test_it_follows_the_circle_with_bounded_drift(circle: OdometryRun) -> None:
    assert circle.lost == 0
    assert 2.9 < circle.path_length < 3.1
    assert circle.rms < RMS_BOUND_M
    assert circle.final < FINAL_BOUND_M
    # It does measure motion: standing still at the start would be 1.5 m off by the end.
    assert np.linalg.norm(circle.estimate[-1] - circle.estimate[0]) > 1.0


def test_the_same_frames_give_the_same_poses() -> None:
    a, b = run_circle(seconds=1.0), run_circle(seconds=1.0)
    assert np.array_equal(a.estimate, b.estimate)


def _odometry(**settings: object) -> RgbdOdometry:
    return RgbdOdometry(mount_of(load_sensors("camera").camera), np.eye(4), OdometrySettings(**settings))  # type: ignore[arg-type]


def test_a_blank_frame_is_lost_not_an_error() -> None:
    odometry = _odometry()
    k = np.array([[100.0, 0, 16], [0, 100.0, 12], [0, 0, 1]])
    assert odometry.estimate(np.zeros((24, 32, 3), np.uint8), np.ones((24, 32), np.float32), k) is None
    assert odometry.lost == 1


@pytest.mark.parametrize(
    ("settings", "match"),
    [
        ({"features": 5}, "features must be >= 10"),
        ({"min_inliers": 100, "keyframe_inliers": 50}, "need 4 <= min_inliers <= keyframe_inliers"),
        ({"track_px": 0.0}, "track_px must be > 0"),
        ({"near": 5.0, "far": 1.0}, "need 0 <= near < far"),
    ],
)
def test_bad_settings(settings: dict[str, object], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        OdometrySettings(**settings)  # type: ignore[arg-type]


def test_bad_images() -> None:
    odometry = _odometry()
    k = np.eye(3)
    with pytest.raises(EstimatorError, match="differ in size"):
        odometry.estimate(np.zeros((24, 32, 3), np.uint8), np.ones((20, 32), np.float32), k)
    with pytest.raises(EstimatorError, match=r"must be \(H, W, 3\) uint8"):
        odometry.estimate(np.zeros((24, 32), np.uint8), np.ones((24, 32), np.float32), k)


def test_a_bad_start_pose() -> None:
    with pytest.raises(ConfigError, match="finite 4x4"):
        RgbdOdometry(mount_of(load_sensors("camera").camera), np.eye(3))
