"""The fiducial estimator's core on synthetic corners: exact poses back, the mount's frames,
the covariance against a Monte Carlo of the noise it assumes, and every bad input in one line.

Rendered frames (the detector, the measured error) are test_fiducial_bench.py's.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from quad_estimators.errors import EstimatorError
from quad_estimators.fiducial import CameraMount, Detection, FiducialEstimator, check_k, mount_of
from quad_msgs_bridge.errors import ConfigError
from quad_msgs_bridge.rotations import euler_to_matrix
from quad_sim.physics.scenery import Tag, load_scenery
from quad_sim.sensors.camera import intrinsics, optical_pose, project
from quad_sim.sensors.camera_config import CameraParams
from quad_sim.state import rotation_matrix

CAMERA = CameraParams(enabled=True)  # 320x240, 60 deg, mounted 20 deg down: the camera suite's
K = intrinsics(CAMERA).k
MOUNT = mount_of(CAMERA)
TAGS = load_scenery("fiducials").tags
# The paper's start, turned a little: what a hovering vehicle sees of the fiducials world.
POSITION = np.array([0.05, -0.1, 1.02])
ORIENTATION = (0.01, 0.02, 0.03, 1.0)


def _detections(position: np.ndarray, orientation: tuple[float, ...], ids: tuple[int, ...]) -> list[Detection]:
    """What a perfect detector reports: each tag's corners projected, in cv2.aruco's order."""
    pose = optical_pose(position, orientation, CAMERA)
    out = []
    for tag_id in ids:
        tag = TAGS[tag_id]
        s = 0.5 * tag.size
        local = np.array([[-s, s, 0.0], [s, s, 0.0], [s, -s, 0.0], [-s, -s, 0.0]])
        out.append(
            Detection(tag_id, project(local @ tag.rotation.T + np.asarray(tag.position), pose, intrinsics(CAMERA)))
        )
    return out


def _truth_rotation() -> np.ndarray:
    q = np.asarray(ORIENTATION)
    return rotation_matrix(q / np.linalg.norm(q))


@pytest.mark.parametrize("ids", [(0,), (1,), (0, 1, 2, 3)])
def test_exact_corners_give_the_pose_back(ids: tuple[int, ...]) -> None:
    estimator = FiducialEstimator(TAGS, MOUNT)
    estimate = estimator.solve(_detections(POSITION, ORIENTATION, ids), K)
    assert estimate is not None
    np.testing.assert_allclose(estimate.position, POSITION, atol=1e-7)
    np.testing.assert_allclose(estimate.rotation, _truth_rotation(), atol=1e-8)
    q = np.asarray(ORIENTATION) / np.linalg.norm(ORIENTATION)
    assert abs(float(np.dot(estimate.orientation, q))) == pytest.approx(1.0, abs=1e-12)
    assert [fix.id for fix in estimate.tags] == list(ids) and estimate.rms_px < 1e-5
    assert estimate.ambiguity < 1e-6  # exact corners: IPPE's other pose fits far worse
    pad = next(fix for fix in estimate.tags if fix.id == ids[0])
    camera = optical_pose(POSITION, ORIENTATION, CAMERA).position
    assert pad.distance == pytest.approx(float(np.linalg.norm(camera - np.asarray(TAGS[ids[0]].position))))


def test_the_mount_is_camera_optical_as_the_simulator_derives_it() -> None:
    for params in (CAMERA, CameraParams(enabled=True, mount_position=(0.0, 0.05, 0.1), mount_rpy=(0.1, -0.3, 0.5))):
        mount = mount_of(params)
        pose = optical_pose(POSITION, ORIENTATION, params)
        r_wb = _truth_rotation()
        np.testing.assert_allclose(pose.rotation, r_wb @ mount.rotation, atol=1e-12)
        np.testing.assert_allclose(pose.position, POSITION + r_wb @ mount.translation, atol=1e-12)
    # The default camera looks along base_link's +x, 20 deg down: optical z = (cos 20, 0, -sin 20).
    np.testing.assert_allclose(MOUNT.rotation[:, 2], [math.cos(0.349066), 0.0, -math.sin(0.349066)], atol=1e-6)


def test_unknown_and_small_tags_are_ignored_and_none_means_none() -> None:
    estimator = FiducialEstimator({0: TAGS[0]}, MOUNT)
    seen = _detections(POSITION, ORIENTATION, (0, 1))
    estimate = estimator.solve(seen, K)
    assert estimate is not None and [fix.id for fix in estimate.tags] == [0] and estimate.ignored == (1,)
    assert estimator.solve(seen[1:], K) is None  # only a tag the map does not have
    assert estimator.solve([], K) is None
    assert FiducialEstimator(TAGS, MOUNT, min_side_px=1000.0).solve(seen, K) is None  # both too small


def test_a_blank_frame_has_no_estimate() -> None:
    assert FiducialEstimator(TAGS, MOUNT).estimate(np.full((240, 320, 3), 200, dtype=np.uint8), K) is None


def test_the_covariance_is_the_spread_of_estimates_under_its_noise() -> None:
    """Corners with Gaussian noise of corner_sigma: the estimates' sample covariance is the one predicted."""
    sigma = 0.5
    estimator = FiducialEstimator(TAGS, MOUNT, corner_sigma=sigma)
    exact = _detections(POSITION, ORIENTATION, (0, 1, 2, 3))
    predicted = estimator.solve(exact, K)
    assert predicted is not None
    cov = predicted.covariance
    assert cov.shape == (6, 6) and np.allclose(cov, cov.T) and np.linalg.eigvalsh(cov).min() > 0
    rng = np.random.default_rng(7)
    r0 = predicted.rotation
    errors = []
    for _ in range(400):
        noisy = [Detection(d.id, d.corners + rng.normal(0.0, sigma, d.corners.shape)) for d in exact]
        estimate = estimator.solve(noisy, K)
        assert estimate is not None
        dr = estimate.rotation @ r0.T  # about odom's axes, as the covariance is
        angle = np.array([dr[2, 1] - dr[1, 2], dr[0, 2] - dr[2, 0], dr[1, 0] - dr[0, 1]]) / 2
        errors.append(np.concatenate([estimate.position - predicted.position, angle]))
    sample = np.cov(np.array(errors).T)
    # Each standard deviation within 15 % (400 draws: about 3.5 % of sampling error per variance).
    np.testing.assert_allclose(np.sqrt(np.diag(sample)), np.sqrt(np.diag(cov)), rtol=0.15)


def test_the_covariance_grows_with_distance_and_with_sigma() -> None:
    near = FiducialEstimator(TAGS, MOUNT).solve(_detections(POSITION, ORIENTATION, (0,)), K)
    far = FiducialEstimator(TAGS, MOUNT).solve(_detections(POSITION + np.array([-1.0, 0.0, 0.5]), ORIENTATION, (0,)), K)
    double = FiducialEstimator(TAGS, MOUNT, corner_sigma=0.8).solve(_detections(POSITION, ORIENTATION, (0,)), K)
    assert near is not None and far is not None and double is not None
    assert np.trace(far.covariance[:3, :3]) > 2 * np.trace(near.covariance[:3, :3])
    np.testing.assert_allclose(double.covariance, 4 * near.covariance, rtol=1e-6)


def test_a_worse_fit_than_sigma_inflates_the_covariance() -> None:
    exact = _detections(POSITION, ORIENTATION, (0, 1, 2, 3))
    bent = [
        Detection(d.id, d.corners + (np.array([[3.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]) if d.id == 1 else 0))
        for d in exact
    ]
    estimator = FiducialEstimator(TAGS, MOUNT)
    clean, worse = estimator.solve(exact, K), estimator.solve(bent, K)
    assert clean is not None and worse is not None
    assert worse.rms_px > 0.3 and np.trace(worse.covariance) > 1.5 * np.trace(clean.covariance)


def test_the_tags_pose_is_read_through_its_rpy() -> None:
    """A tag turned every way: the estimate still comes back exact (the map's corners follow rpy)."""
    turned = Tag(9, 0.4, (2.0, 0.3, 1.1), (1.2, -0.3, 2.7))
    tags = {9: turned}
    eye = np.asarray(turned.position) + 1.5 * turned.rotation[:, 2]
    # A vehicle whose camera looks at the tag: optical z towards it.
    z = -turned.rotation[:, 2]
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    r_wo = np.column_stack([x, np.cross(z, x), z])
    r_wb = r_wo @ MOUNT.rotation.T
    position = eye - r_wb @ MOUNT.translation
    pose_corners = (
        np.array([[-0.2, 0.2, 0.0], [0.2, 0.2, 0.0], [0.2, -0.2, 0.0], [-0.2, -0.2, 0.0]]) @ turned.rotation.T
    ) + turned.position
    xyz = (pose_corners - eye) @ r_wo
    uv = xyz[:, :2] / xyz[:, 2:] * K[0, 0] + K[:2, 2]
    estimate = FiducialEstimator(tags, MOUNT).solve([Detection(9, uv)], K)
    assert estimate is not None
    np.testing.assert_allclose(estimate.position, position, atol=1e-7)
    np.testing.assert_allclose(estimate.rotation, r_wb, atol=1e-7)


def test_bad_inputs_are_one_line_each() -> None:
    estimator = FiducialEstimator(TAGS, MOUNT)
    with pytest.raises(
        EstimatorError, match=r"^image: expected \(H, W, 3\) uint8 RGB, got shape \(240, 320\) of uint8$"
    ):
        estimator.detect(np.zeros((240, 320), dtype=np.uint8))
    with pytest.raises(
        EstimatorError, match=r"^image: expected \(H, W, 3\) uint8 RGB, got shape \(240, 320, 3\) of float32$"
    ):
        estimator.detect(np.zeros((240, 320, 3), dtype=np.float32))
    with pytest.raises(EstimatorError, match=r"^camera_info: K must have 9 entries, got 4$"):
        estimator.solve([], [1.0, 0.0, 0.0, 1.0])
    with pytest.raises(EstimatorError, match=r"^camera_info: K is all zeros \(an uncalibrated camera\)"):
        estimator.solve([], [0.0] * 9)
    with pytest.raises(EstimatorError, match=r"^camera_info: K = \[-1\.0, .*\] is not a pinhole matrix"):
        check_k([-1.0, 0.0, 160.0, 0.0, 277.0, 120.0, 0.0, 0.0, 1.0])
    with pytest.raises(EstimatorError, match=r"is not a pinhole matrix"):
        check_k([277.0, 0.0, 160.0, 0.0, 277.0, 120.0, 0.0, 0.0, 2.0])
    with pytest.raises(
        ConfigError, match=r"^fiducial estimator: the tag map is empty \(the world file has no objects of type tag\)$"
    ):
        FiducialEstimator({}, MOUNT)
    with pytest.raises(ConfigError, match=r"^corner_sigma = 0\.0 px is out of range \(allowed: finite, > 0\)$"):
        FiducialEstimator(TAGS, MOUNT, corner_sigma=0.0)
    with pytest.raises(ConfigError, match=r"^corner_sigma = nan px is out of range"):
        FiducialEstimator(TAGS, MOUNT, corner_sigma=math.nan)
    with pytest.raises(ConfigError, match=r"^min_side_px = -1\.0 px is out of range \(allowed: finite, >= 0\)$"):
        FiducialEstimator(TAGS, MOUNT, min_side_px=-1.0)
    with pytest.raises(ConfigError, match=r"^camera mount: rotation must be a 3x3 rotation matrix"):
        CameraMount(2 * np.eye(3), np.zeros(3))
    with pytest.raises(
        ConfigError, match=r"^camera mount: translation must be three finite numbers \(m\), got \[0\.0, nan\]$"
    ):
        CameraMount(euler_to_matrix(0.1, 0.2, 0.3), np.array([0.0, math.nan]))
