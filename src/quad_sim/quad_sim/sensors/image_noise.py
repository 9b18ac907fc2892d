"""A camera's image noise: white Gaussian noise on each frame's colour and depth, from a seeded generator.

- Colour: every channel of every pixel gets N(0, colour_noise) levels, rounded and clipped to 0..255.
- Depth: a surface at range z gets N(0, depth_noise z^2) m (depth_noise is the std dev at 1 m):
  the law of a stereo or structured-light sensor, whose disparity error is constant, so its range
  error grows as z^2. A pixel that sees nothing (+inf) stays +inf; a depth stays within [near, far].

Each camera draws from its own generator, in frame order, so a run's noise is the same bit for bit
whether its frames were rendered in process or by workers. With both deviations 0 a frame is
returned as it was rendered and no number is drawn: a noise-free suite's pixels stay the renderer's.
"""

from __future__ import annotations

import numpy as np

from .camera_config import CameraParams
from .camera_sensor import CameraFrame

# The cameras' branch of a run's seed: far beyond the few children the factory spawns per vehicle.
CAMERA_BRANCH = 1 << 20


class ImageNoise:
    """The noise of one camera's frames (``params.colour_noise``, ``params.depth_noise``), drawn from ``rng``."""

    def __init__(self, params: CameraParams, rng: np.random.Generator) -> None:
        self._colour = float(params.colour_noise)
        self._depth = float(params.depth_noise)
        self._near, self._far = float(params.near), float(params.far)
        self._rng = rng

    @property
    def active(self) -> bool:
        return self._colour > 0.0 or self._depth > 0.0

    def apply(self, frame: CameraFrame) -> CameraFrame:
        """``frame`` with noise added (the same frame when both deviations are 0)."""
        if not self.active:
            return frame
        rgb, depth = frame.rgb, frame.depth
        if self._colour > 0.0:
            noisy = rgb.astype(np.float32) + self._rng.normal(0.0, self._colour, rgb.shape).astype(np.float32)
            rgb = np.clip(np.rint(noisy), 0, 255).astype(np.uint8)
        if self._depth > 0.0:
            z = depth.astype(np.float64)
            hit = np.isfinite(z)
            # sigma 0 where nothing is hit, so +inf gets inf + 0 rather than inf * N.
            ranged = z + self._rng.standard_normal(z.shape) * self._depth * np.where(hit, z * z, 0.0)
            depth = np.where(hit, np.clip(ranged, self._near, self._far), np.inf).astype(np.float32)
        return CameraFrame(frame.stamp_ns, rgb, depth)


def image_noises(cameras: list[CameraParams | None], seed: int) -> list[ImageNoise | None]:
    """One generator per vehicle's camera, from the run's seed, on a branch of its own.

    The IMU, GPS, barometer and wind streams are the children of SeedSequence(seed) (world/factory.py);
    the cameras' hang under a spawn key of their own, so switching image noise on changes no other
    sensor's noise, and the other sensors' noise does not change with the camera's.
    """
    return [
        None
        if params is None
        else ImageNoise(params, np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(CAMERA_BRANCH, i))))
        for i, params in enumerate(cameras)
    ]
