"""RGB-D visual odometry: corners in the colour image, depth for their 3D position, PnP with RANSAC.

No rclpy (rgbd_odometry_node.py wires it to topics). Frame-to-keyframe, the simplest method
that does not drift with every frame:

1. **Features:** Shi-Tomasi corners (cv2.goodFeaturesToTrack) of a keyframe, refined to
   sub-pixel (cv2.cornerSubPix); each with a finite depth in [near, far) becomes a 3D point in
   the keyframe's optical frame, back-projected through K (x = (u - cx) z / fx, y = (v - cy) z / fy).
2. **Tracking:** from frame to frame the points are followed with pyramidal Lucas-Kanade
   optical flow (cv2.calcOpticalFlowPyrLK), forwards and back: a point whose backward track
   misses its start by more than ``track_px`` is dropped. A local search, so the checkerboard's
   squares, which all look alike, are never confused (ORB descriptor matching was: measured, it
   threw the pose by a square every few keyframes).
3. **Motion:** cv2.solvePnPRansac on the keyframe's 3D points and their tracked 2D positions
   gives the keyframe's pose in the current optical frame; its inverse chained onto the
   keyframe's world pose is the current camera's. RANSAC's draws are seeded before each solve
   (cv2.setRNGSeed), so a run gives the same poses every time.
4. **Keyframes:** a frame becomes the next keyframe when its inliers fall below
   ``keyframe_inliers`` or it has moved ``keyframe_distance`` m or turned ``keyframe_angle``
   rad from the keyframe; each switch adds the error of one relative pose to the drift.
5. **Lost:** fewer than ``min_inliers`` inliers gives no estimate for the frame (None); the frame
   becomes the keyframe at the last pose, so tracking starts again from there.
6. **base_link:** the camera pose through the mount; the world frame is ``odom``, anchored by
   the first frame's base_link pose (the vehicle's known start).

**Covariance:** a stated heuristic, not a derivation: each keyframe switch adds
(``step_sigma``)^2 per axis to the position's variance (the random walk of chained relative
poses), and the current frame's PnP adds (``pixel_sigma`` depth / f)^2 / inliers per axis.
docs/localisation.md has what it measures to.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from quad_msgs_bridge.errors import ConfigError
from quad_msgs_bridge.rotations import matrix_to_quaternion

from .errors import EstimatorError
from .fiducial import CameraMount

_LK_WINDOW = (21, 21)
_LK_LEVELS = 3
_LK_STOP = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 30, 0.01)
_SUBPIX = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 30, 0.01)


@dataclass(frozen=True)
class OdometrySettings:
    features: int = 400
    min_inliers: int = 12
    keyframe_inliers: int = 80
    keyframe_distance: float = 0.3  # m
    keyframe_angle: float = math.radians(15.0)
    near: float = 0.05  # m
    far: float = 20.0  # m: beyond this one pixel of depth is too coarse a scale
    reprojection_px: float = 1.0  # RANSAC's inlier threshold
    track_px: float = 0.5  # forward-backward tracking check
    step_sigma: float = 0.01  # m per keyframe switch
    pixel_sigma: float = 1.0
    seed: int = 0

    def __post_init__(self) -> None:
        if self.features < 10:
            raise ConfigError(f"features must be >= 10, got {self.features}")
        if not 4 <= self.min_inliers <= self.keyframe_inliers:
            raise ConfigError(
                f"need 4 <= min_inliers <= keyframe_inliers, got {self.min_inliers} and {self.keyframe_inliers}"
            )
        for name in ("keyframe_distance", "keyframe_angle", "reprojection_px", "track_px", "step_sigma", "pixel_sigma"):
            if not getattr(self, name) > 0.0:
                raise ConfigError(f"{name} must be > 0, got {getattr(self, name)}")
        if not 0.0 <= self.near < self.far:
            raise ConfigError(f"need 0 <= near < far, got {self.near} and {self.far}")


@dataclass(frozen=True, eq=False)
class OdometryEstimate:
    """base_link in odom: ``position`` (m), ``orientation`` (x, y, z, w), ``covariance`` (6 x 6, ROS order)."""

    position: np.ndarray
    orientation: tuple[float, float, float, float]
    rotation: np.ndarray
    covariance: np.ndarray
    inliers: int
    keyframe: bool  # this frame became the keyframe


@dataclass(eq=False)
class _Keyframe:
    world_t_cam: np.ndarray  # 4x4, the optical frame in odom
    points: np.ndarray  # (N, 3) in the keyframe's optical frame
    tracked: np.ndarray  # (N, 2) float32: where each point is in the newest frame


def _pose(r: np.ndarray, t: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = r, t
    return out


class RgbdOdometry:
    def __init__(self, mount: CameraMount, start: np.ndarray, settings: OdometrySettings | None = None) -> None:
        """``start``: base_link's 4x4 pose in odom at the first frame."""
        self.settings = settings or OdometrySettings()
        self.base_t_cam = _pose(mount.rotation, mount.translation)
        start = np.asarray(start, dtype=float)
        if start.shape != (4, 4) or not np.isfinite(start).all():
            raise ConfigError("the start pose must be a finite 4x4 transform")
        self.world_t_cam = start @ self.base_t_cam
        self.keyframe: _Keyframe | None = None
        self.previous: np.ndarray | None = None  # the last frame's grey image
        self.drift_variance = 0.0  # m^2 per axis, from the keyframe switches so far
        self.frames = 0
        self.lost = 0

    @staticmethod
    def _grey(rgb: np.ndarray) -> np.ndarray:
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
            raise EstimatorError(f"the colour image must be (H, W, 3) uint8, got {rgb.shape} {rgb.dtype}")
        return cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)

    def _new_keyframe(self, grey: np.ndarray, depth: np.ndarray, k: np.ndarray) -> _Keyframe | None:
        """This frame as the keyframe, at the current pose; None (and no keyframe) when too few corners have depth."""
        self.keyframe = None
        corners = cv2.goodFeaturesToTrack(grey, self.settings.features, 0.01, 7)
        if corners is None or len(corners) < self.settings.min_inliers:
            return None
        corners = cv2.cornerSubPix(grey, corners.astype(np.float32), (5, 5), (-1, -1), _SUBPIX).reshape(-1, 2)
        u = np.clip(np.rint(corners[:, 0]).astype(int), 0, depth.shape[1] - 1)
        v = np.clip(np.rint(corners[:, 1]).astype(int), 0, depth.shape[0] - 1)
        z = depth[v, u].astype(np.float64)
        ok = np.isfinite(z) & (z >= self.settings.near) & (z < self.settings.far)
        if np.count_nonzero(ok) < self.settings.min_inliers:
            return None
        x = (corners[ok, 0] - k[0, 2]) * z[ok] / k[0, 0]
        y = (corners[ok, 1] - k[1, 2]) * z[ok] / k[1, 1]
        self.keyframe = _Keyframe(self.world_t_cam.copy(), np.stack([x, y, z[ok]], axis=1), corners[ok].copy())
        return self.keyframe

    def _track(self, keyframe: _Keyframe, grey: np.ndarray) -> None:
        """Follow the keyframe's points from the previous frame into ``grey``; drop the ones that slip."""
        assert self.previous is not None
        before = keyframe.tracked.reshape(-1, 1, 2).astype(np.float32)
        after, ok, _ = cv2.calcOpticalFlowPyrLK(
            self.previous, grey, before, None, winSize=_LK_WINDOW, maxLevel=_LK_LEVELS, criteria=_LK_STOP
        )
        back, ok_back, _ = cv2.calcOpticalFlowPyrLK(
            grey, self.previous, after, None, winSize=_LK_WINDOW, maxLevel=_LK_LEVELS, criteria=_LK_STOP
        )
        slip = np.linalg.norm((back - before).reshape(-1, 2), axis=1)
        keep = (ok.ravel() == 1) & (ok_back.ravel() == 1) & (slip <= self.settings.track_px)
        keyframe.points = keyframe.points[keep]
        keyframe.tracked = after.reshape(-1, 2)[keep]

    def estimate(self, rgb: np.ndarray, depth: np.ndarray, k: np.ndarray) -> OdometryEstimate | None:
        """The pose of the frame (colour rgb8, depth 32FC1 m, K 3x3), or None when it cannot be tracked."""
        depth = np.asarray(depth)
        if depth.shape != rgb.shape[:2]:
            raise EstimatorError(f"depth {depth.shape} and colour {rgb.shape[:2]} images differ in size")
        grey = self._grey(rgb)
        self.frames += 1
        s = self.settings
        keyframe = self.keyframe
        try:
            if keyframe is None or self.previous is None:
                started = self._new_keyframe(grey, depth, k)
                if started is None:
                    self.lost += 1
                    return None
                return self._result(len(started.points), keyframe=True, f=k[0, 0])
            self._track(keyframe, grey)
            inliers = 0
            if len(keyframe.points) >= s.min_inliers:
                cv2.setRNGSeed(s.seed + self.frames)
                ok, rvec, tvec, found = cv2.solvePnPRansac(
                    keyframe.points, keyframe.tracked.astype(np.float64), k, None, iterationsCount=200,
                    reprojectionError=s.reprojection_px, confidence=0.999, flags=cv2.SOLVEPNP_ITERATIVE,
                )  # fmt: skip
                if ok and found is not None and len(found) >= s.min_inliers:
                    inliers = len(found)
                    cur_t_kf = _pose(cv2.Rodrigues(rvec)[0], tvec.reshape(3))
                    self.world_t_cam = keyframe.world_t_cam @ np.linalg.inv(cur_t_kf)
            if inliers == 0:
                self.lost += 1
                self._new_keyframe(grey, depth, k)  # start again from the last pose
                self.drift_variance += s.step_sigma**2
                return None
            moved = keyframe.world_t_cam[:3, 3] - self.world_t_cam[:3, 3]
            turn = keyframe.world_t_cam[:3, :3].T @ self.world_t_cam[:3, :3]
            angle = math.acos(max(-1.0, min(1.0, (np.trace(turn) - 1.0) / 2.0)))
            switch = bool(
                inliers < s.keyframe_inliers or np.linalg.norm(moved) > s.keyframe_distance or angle > s.keyframe_angle
            )
            result = self._result(inliers, keyframe=switch, f=k[0, 0])
            if switch and self._new_keyframe(grey, depth, k) is not None:
                self.drift_variance += s.step_sigma**2
            return result
        finally:
            self.previous = grey

    def _result(self, inliers: int, *, keyframe: bool, f: float) -> OdometryEstimate:
        world_t_base = self.world_t_cam @ np.linalg.inv(self.base_t_cam)
        r = world_t_base[:3, :3]
        mean_depth = float(np.mean(self.keyframe.points[:, 2])) if self.keyframe is not None else 1.0
        own = (self.settings.pixel_sigma * mean_depth / f) ** 2 / max(inliers, 1)
        cov = np.zeros((6, 6))
        cov[:3, :3] = np.eye(3) * (self.drift_variance + own)
        cov[3:, 3:] = np.eye(3) * (self.drift_variance + own) / max(mean_depth, 0.1) ** 2
        return OdometryEstimate(world_t_base[:3, 3].copy(), matrix_to_quaternion(r), r.copy(), cov, inliers, keyframe)
