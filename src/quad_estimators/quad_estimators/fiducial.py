"""The fiducial estimator: AprilTag 36h11 markers in a colour image -> base_link's pose in odom, with a covariance.

No rclpy here (fiducial_node.py wires it to topics), so it is tested on frames the simulator's
own camera renders offline.

1. **Detection:** cv2.aruco.ArucoDetector on the grey image, 36h11, corners refined to
   sub-pixel (CORNER_REFINE_SUBPIX). TinyRenderer draws without anti-aliasing, so an edge is a
   step somewhere inside one pixel; without refinement the corners land on whole pixels, half
   a pixel inside the tag, and every distance comes out about 1 % long (measured).
2. **One tag:** cv2.solvePnPGeneric with SOLVEPNP_IPPE_SQUARE on its four corners, in the
   order IPPE_SQUARE requires and cv2.aruco returns: (-s/2, s/2), (s/2, s/2), (s/2, -s/2),
   (-s/2, -s/2) in the tag frame (scenery.Tag: x right, y up as printed, z out of the face).
   IPPE gives both poses a planar square allows; each becomes a candidate camera pose in the world.
3. **All tags:** the candidate that reprojects every known corner best (which settles IPPE's
   two-fold ambiguity as soon as a second tag is in view) seeds one Levenberg-Marquardt
   refinement (cv2.solvePnPRefineLM) on the corners of every known tag, in world coordinates.
   That weighs the tags by what they say: a near, large tag has more pixels of leverage.
4. **base_link:** the camera pose through the mount (base_link -> camera_optical, from the
   suite's camera: quad_sim.sensors.camera.mount_rotation and mount_position).

**Covariance** (6 x 6, ROS order x, y, z, then rotations about x, y, z): first-order
propagation of corner noise, cov = sigma^2 (J^T J)^-1, where J is the Jacobian of the corners'
pixel coordinates with respect to a perturbation of base_link's pose, position in odom and a
small rotation about odom's axes (R' = exp([dtheta]x) R): the fixed-axis convention of
geometry_msgs/PoseWithCovariance. sigma is ``corner_sigma``, chosen from the corner errors
measured on this simulator's frames (docs/localisation.md), raised to the fit's own residual
sqrt(SSE / (2N - 6)) when that is larger (corners that fit worse than the noise model says).
What it does not hold: IPPE's ambiguity with a single tag (a wrong pick is a jump, not
Gaussian noise; PoseEstimate.ambiguity says how close the pick was) and the renderer's
aliasing, which is not independent between corners.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from quad_msgs_bridge.errors import ConfigError
from quad_msgs_bridge.rotations import matrix_to_quaternion
from quad_sim.physics.scenery import Tag
from quad_sim.sensors.camera import mount_rotation
from quad_sim.sensors.camera_config import CameraParams

from .errors import EstimatorError

# The corner noise (px) the covariance assumes. Measured with quad_estimators.fiducial_bench
# (docs/localisation.md): the detector's corners are 0.50 px RMS from the true projections on
# the grid's frames, but errors of one tag's four corners partly cancel in its pose, and 0.4 px
# is what makes the mean NEES of the grid and of the hover near 6, the six degrees of freedom.
DEFAULT_CORNER_SIGMA = 0.4
# A tag whose side is shorter than this in the image is left out: below about two pixels per
# cell its corners come from an edge a pixel wide, and IPPE's two poses are indistinguishable.
DEFAULT_MIN_SIDE_PX = 16.0
# OpenCV's default stops after 20 iterations or a step of FLT_EPSILON, a few micro-radians
# short of the minimum; the fit is 16 corners at most, so converging costs nothing.
_LM_STOP = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-12)
_STEP = 1e-6  # m and rad: the central differences of the Jacobian (its entries are ~1e2..1e4 px)


@dataclass(frozen=True, eq=False)
class CameraMount:
    """base_link -> camera_optical: ``rotation`` is base_link_R_optical, ``translation`` the optical
    centre in base_link (m)."""

    rotation: np.ndarray
    translation: np.ndarray

    def __post_init__(self) -> None:
        r = np.asarray(self.rotation, dtype=float)
        t = np.asarray(self.translation, dtype=float)
        if r.shape != (3, 3) or not np.isfinite(r).all() or not np.allclose(r @ r.T, np.eye(3), atol=1e-9):
            raise ConfigError(f"camera mount: rotation must be a 3x3 rotation matrix, got {r.tolist()}")
        if t.shape != (3,) or not np.isfinite(t).all():
            raise ConfigError(f"camera mount: translation must be three finite numbers (m), got {t.tolist()}")
        object.__setattr__(self, "rotation", r)
        object.__setattr__(self, "translation", t)


def mount_of(params: CameraParams) -> CameraMount:
    """The mount a sensor suite's camera has: camera_optical as quad_sim.sensors.camera derives it."""
    return CameraMount(mount_rotation(params), np.asarray(params.mount_position, dtype=float))


@dataclass(frozen=True, eq=False)
class Detection:
    """One decoded marker: its id and its four corners (4, 2) in pixels, in cv2.aruco's order (the
    printed marker's top-left, top-right, bottom-right, bottom-left)."""

    id: int
    corners: np.ndarray

    @property
    def side_px(self) -> float:
        """The shortest of its four sides in the image (pixels)."""
        c = self.corners
        return float(min(np.linalg.norm(c[i] - c[(i + 1) % 4]) for i in range(4)))


@dataclass(frozen=True)
class TagFix:
    """A tag the estimate used: how far it was, and how well its corners fit the final pose."""

    id: int
    distance: float  # m, camera_optical to the tag's centre
    rms_px: float  # its four corners' reprojection error in the combined solution


@dataclass(frozen=True, eq=False)
class PoseEstimate:
    """base_link in odom: ``position`` (m), ``orientation`` (x, y, z, w; base_link -> odom),
    ``covariance`` (6 x 6, module docstring), and what it rests on."""

    position: np.ndarray
    orientation: tuple[float, float, float, float]
    rotation: np.ndarray  # odom_R_base_link, the same rotation as a matrix
    covariance: np.ndarray
    tags: tuple[TagFix, ...]
    rms_px: float  # every used corner's reprojection error
    ignored: tuple[int, ...]  # ids seen that the map has not, or too small to use
    # IPPE's two-fold choice: the chosen pose's squared reprojection error over every known
    # corner divided by that of the other pose of the same tag, in [0, 1]. Near 0 the choice is
    # clear (always, once a second tag is in view). Near 1 the other pose fits almost as well:
    # harmless face-on, where the two nearly coincide, but from far and oblique it can be metres
    # away, and a wrong pick would be a jump the covariance does not hold.
    ambiguity: float = 0.0


def _check_image(rgb: np.ndarray) -> np.ndarray:
    if not isinstance(rgb, np.ndarray) or rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
        shape = getattr(rgb, "shape", None)
        dtype = getattr(rgb, "dtype", type(rgb).__name__)
        raise EstimatorError(f"image: expected (H, W, 3) uint8 RGB, got shape {shape} of {dtype}")
    return cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)


def check_k(k: Sequence[float] | np.ndarray) -> np.ndarray:
    """K as CameraInfo carries it (9 numbers row-major, or 3 x 3) -> a checked 3 x 3 matrix."""
    m = np.asarray(k, dtype=float)
    if m.size != 9:
        raise EstimatorError(f"camera_info: K must have 9 entries, got {m.size}")
    m = m.reshape(3, 3)
    if not m.any():
        raise EstimatorError("camera_info: K is all zeros (an uncalibrated camera): no pose without intrinsics")
    ok = np.isfinite(m).all() and m[0, 0] > 0 and m[1, 1] > 0 and np.array_equal(m[2], [0.0, 0.0, 1.0])
    if not ok or m[1, 0] != 0.0:
        raise EstimatorError(
            f"camera_info: K = {m.ravel().tolist()} is not a pinhole matrix (fx, fy > 0, last row 0 0 1)"
        )
    return m


def _exp(w: np.ndarray) -> np.ndarray:
    """Rotation matrix of the rotation vector ``w`` (Rodrigues)."""
    r, _ = cv2.Rodrigues(np.asarray(w, dtype=float).reshape(3, 1))
    return np.asarray(r)


class FiducialEstimator:
    """Detects the map's tags in a frame and solves for base_link (module docstring).

    ``tags``: id -> the world file's Tag (scenery.Scenery.tags). ``mount``: where the camera is on
    base_link. ``corner_sigma``: the corner noise (px) the covariance assumes. ``min_side_px``:
    tags smaller than this in the image are ignored.
    """

    def __init__(
        self,
        tags: Mapping[int, Tag],
        mount: CameraMount,
        *,
        corner_sigma: float = DEFAULT_CORNER_SIGMA,
        min_side_px: float = DEFAULT_MIN_SIDE_PX,
    ) -> None:
        if not tags:
            raise ConfigError("fiducial estimator: the tag map is empty (the world file has no objects of type tag)")
        if not (isinstance(corner_sigma, (int, float)) and math.isfinite(corner_sigma) and corner_sigma > 0):
            raise ConfigError(f"corner_sigma = {corner_sigma!r} px is out of range (allowed: finite, > 0)")
        if not (isinstance(min_side_px, (int, float)) and math.isfinite(min_side_px) and min_side_px >= 0):
            raise ConfigError(f"min_side_px = {min_side_px!r} px is out of range (allowed: finite, >= 0)")
        self._tags = dict(tags)
        self._mount = mount
        self._sigma = float(corner_sigma)
        self._min_side = float(min_side_px)
        # Each tag's corners in its own frame (IPPE_SQUARE's order) and in the world.
        self._local: dict[int, np.ndarray] = {}
        self._world: dict[int, np.ndarray] = {}
        for tag_id, tag in self._tags.items():
            s = 0.5 * tag.size
            local = np.array([[-s, s, 0.0], [s, s, 0.0], [s, -s, 0.0], [-s, -s, 0.0]])
            self._local[tag_id] = local
            self._world[tag_id] = local @ tag.rotation.T + np.asarray(tag.position)
        parameters = cv2.aruco.DetectorParameters()
        parameters.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
        self._detector = cv2.aruco.ArucoDetector(dictionary, parameters)

    @property
    def corner_sigma(self) -> float:
        return self._sigma

    def detect(self, rgb: np.ndarray) -> tuple[Detection, ...]:
        """Every 36h11 marker decoded in the (H, W, 3) uint8 RGB image, known to the map or not."""
        corners, ids, _ = self._detector.detectMarkers(_check_image(rgb))
        if ids is None:
            return ()
        found = (
            Detection(int(i), np.asarray(c, dtype=float).reshape(4, 2))
            for c, i in zip(corners, ids.ravel(), strict=True)
        )
        return tuple(sorted(found, key=lambda d: d.id))

    def estimate(self, rgb: np.ndarray, k: Sequence[float] | np.ndarray) -> PoseEstimate | None:
        """base_link's pose from one frame and its K; None when no usable tag of the map is in it."""
        return self.solve(self.detect(rgb), k)

    def solve(self, detections: Sequence[Detection], k: Sequence[float] | np.ndarray) -> PoseEstimate | None:
        """base_link's pose from detections; None when none is of a mapped tag and large enough."""
        kk = check_k(k)
        used = [d for d in detections if d.id in self._tags and d.side_px >= self._min_side]
        ignored = tuple(d.id for d in detections if d not in used)
        if not used:
            return None
        world = np.concatenate([self._world[d.id] for d in used])
        image = np.concatenate([d.corners for d in used])
        # Per tag, IPPE's poses scored on every known corner; the best seeds the fit, and its
        # tag's other pose says how close the choice was.
        poses = [self._ippe(d, kk) for d in used]
        scored = [[_sse(world, image, kk, r, t) for r, t in pair] for pair in poses]
        tag_i, branch = min(
            ((i, j) for i, errors in enumerate(scored) for j in range(len(errors))), key=lambda ij: scored[ij[0]][ij[1]]
        )
        r_cw, t_cw = poses[tag_i][branch]
        best, others = scored[tag_i][branch], [e for j, e in enumerate(scored[tag_i]) if j != branch]
        ambiguity = min(1.0, best / min(others)) if others and math.isfinite(min(others)) and min(others) > 0 else 0.0
        rvec, _ = cv2.Rodrigues(r_cw)
        rvec, tvec = cv2.solvePnPRefineLM(world, image, kk, None, rvec, t_cw.reshape(3, 1).copy(), criteria=_LM_STOP)
        r_cw = _exp(rvec.ravel())
        t_cw = np.asarray(tvec, dtype=float).ravel()
        # camera_optical in the world, then base_link through the mount.
        r_wc = r_cw.T
        p_wc = -r_cw.T @ t_cw
        r_wb = r_wc @ self._mount.rotation.T
        p_wb = p_wc - r_wb @ self._mount.translation
        residual = (_project(world, kk, r_cw, t_cw) - image).ravel()
        sse = float(residual @ residual)
        fixes = tuple(
            TagFix(
                d.id,
                float(np.linalg.norm(np.asarray(self._tags[d.id].position) - p_wc)),
                float(np.sqrt(np.mean(residual[8 * i : 8 * i + 8] ** 2))),
            )
            for i, d in enumerate(used)
        )
        return PoseEstimate(
            position=p_wb,
            orientation=matrix_to_quaternion(r_wb),
            rotation=r_wb,
            covariance=self._covariance(world, kk, r_wb, p_wb, sse),
            tags=fixes,
            rms_px=math.sqrt(sse / residual.size),
            ignored=ignored,
            ambiguity=ambiguity,
        )

    def _ippe(self, d: Detection, k: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """IPPE_SQUARE's poses of one tag as world -> camera (R_cw, t_cw)."""
        tag = self._tags[d.id]
        _, rvecs, tvecs, _ = cv2.solvePnPGeneric(self._local[d.id], d.corners, k, None, flags=cv2.SOLVEPNP_IPPE_SQUARE)
        r_wt, p_wt = tag.rotation, np.asarray(tag.position)
        out = []
        for rvec, tvec in zip(rvecs, tvecs, strict=True):
            r_ct = _exp(np.asarray(rvec).ravel())
            r_cw = r_ct @ r_wt.T  # x_c = R_ct R_wt^T (x_w - p_wt) + t_ct
            out.append((r_cw, np.asarray(tvec, dtype=float).ravel() - r_cw @ p_wt))
        return out

    def _covariance(
        self, world: np.ndarray, k: np.ndarray, r_wb: np.ndarray, p_wb: np.ndarray, sse: float
    ) -> np.ndarray:
        """sigma^2 (J^T J)^-1 in base_link's pose, perturbed in odom (module docstring)."""
        mount = self._mount

        def corners(delta: np.ndarray) -> np.ndarray:
            r = _exp(delta[3:]) @ r_wb
            p = p_wb + delta[:3]
            r_wc = r @ mount.rotation
            p_wc = p + r @ mount.translation
            return _project(world, k, r_wc.T, -r_wc.T @ p_wc).ravel()

        jacobian = np.empty((2 * len(world), 6))
        for j in range(6):
            step = np.zeros(6)
            step[j] = _STEP
            jacobian[:, j] = (corners(step) - corners(-step)) / (2 * _STEP)
        dof = jacobian.shape[0] - 6
        sigma2 = max(self._sigma**2, sse / dof) if dof > 0 else self._sigma**2
        cov = sigma2 * np.linalg.pinv(jacobian.T @ jacobian)
        return 0.5 * (cov + cov.T)


def _project(world: np.ndarray, k: np.ndarray, r_cw: np.ndarray, t_cw: np.ndarray) -> np.ndarray:
    """(N, 2) pixels of world points for the pose world -> camera (no distortion: the renderer's pinhole)."""
    xyz = world @ r_cw.T + t_cw
    uv = xyz[:, :2] / xyz[:, 2:3]
    return uv * np.array([k[0, 0], k[1, 1]]) + np.array([k[0, 2], k[1, 2]]) + np.outer(uv[:, 1], [k[0, 1], 0.0])


def _sse(world: np.ndarray, image: np.ndarray, k: np.ndarray, r_cw: np.ndarray, t_cw: np.ndarray) -> float:
    xyz = world @ r_cw.T + t_cw
    if (xyz[:, 2] <= 0).any():
        return math.inf  # a corner behind the camera: not a pose that saw it
    diff = _project(world, k, r_cw, t_cw) - image
    return float(np.sum(diff * diff))
