"""RGB-D odometry on the simulator's own frames along a known path, no ROS graph.

The path: a vehicle at 1.5 m over the checkerboard world (config/worlds/checkerboard.yaml),
level and facing +x, flying the 1 m circle of the circle scenario at ``speed`` m/s from
(1, 0, 1.5), seen by the camera suite's forward camera at its rate. Each frame is rendered by
pybullet_camera.PyBulletCamera (TinyRenderer, the reference the flights' default ray
caster is tested against, so the figures stay the measured ones) and given to
rgbd_odometry.RgbdOdometry; the result is compared with the path. ``python -m
quad_estimators.odometry_bench`` prints the figures docs/localisation.md quotes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as p

from quad_msgs_bridge.paths import resolve
from quad_sim.physics.pybullet_scenery import add_scenery
from quad_sim.physics.scenery import load_scenery
from quad_sim.sensors.camera_config import CameraParams
from quad_sim.sensors.pybullet_camera import PyBulletCamera
from quad_sim.sensors.sensor_config import load_sensors

from .fiducial import mount_of
from .rgbd_odometry import OdometrySettings, RgbdOdometry

RADIUS = 1.0  # m
HEIGHT = 1.5  # m


@dataclass(frozen=True)
class OdometryRun:
    times: np.ndarray  # (N,) s
    truth: np.ndarray  # (N, 3) m
    estimate: np.ndarray  # (N, 3) m, NaN where the frame was lost
    lost: int
    keyframes: int

    @property
    def errors(self) -> np.ndarray:
        return np.linalg.norm(self.estimate - self.truth, axis=1)

    @property
    def rms(self) -> float:
        e = self.errors[np.isfinite(self.errors)]
        return float(np.sqrt(np.mean(e**2)))

    @property
    def final(self) -> float:
        return float(self.errors[-1])

    @property
    def path_length(self) -> float:
        return float(np.sum(np.linalg.norm(np.diff(self.truth, axis=0), axis=1)))


def circle_position(t: float, speed: float) -> np.ndarray:
    a = speed * t / RADIUS
    return np.array([RADIUS * math.cos(a), RADIUS * math.sin(a), HEIGHT])


def run_circle(
    seconds: float = 6.0, speed: float = 0.5, *, camera: CameraParams | None = None, world: str = "checkerboard"
) -> OdometryRun:
    params = camera or load_sensors("camera").camera
    start = np.eye(4)
    start[:3, 3] = circle_position(0.0, speed)
    odometry = RgbdOdometry(mount_of(params), start, OdometrySettings())
    times = np.arange(0.0, seconds + 1e-9, 1.0 / params.rate)
    truth, estimate, keyframes = [], [], 0
    cid = p.connect(p.DIRECT)
    try:
        add_scenery(cid, load_scenery(resolve("worlds", world)))
        renderer = PyBulletCamera(cid, params)
        k = renderer.intrinsics.k
        for t in times:
            position = circle_position(float(t), speed)
            frame = renderer.render(position, (0.0, 0.0, 0.0, 1.0))
            result = odometry.estimate(frame.rgb, frame.depth, k)
            truth.append(position)
            estimate.append(result.position if result is not None else np.full(3, np.nan))
            keyframes += int(result is not None and result.keyframe)
    finally:
        p.disconnect(physicsClientId=cid)
    return OdometryRun(times, np.array(truth), np.array(estimate), odometry.lost, keyframes)


def main() -> None:
    run = run_circle()
    print(
        f"circle at 0.5 m/s for {run.times[-1]:.1f} s ({run.path_length:.2f} m): position error rms "
        f"{run.rms * 100:.2f} cm, final {run.final * 100:.2f} cm ({run.final / run.path_length * 100:.2f} % of "
        f"the path), {run.keyframes} keyframes, {run.lost} frames lost"
    )


if __name__ == "__main__":
    main()
