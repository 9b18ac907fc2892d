"""The onboard camera as a sensor: which sensor steps carry a frame, and the frame of a state.

The renderer is behind a small interface (FrameSource): pybullet_camera.PyBulletCamera in a
world, a stand-in in tests. The schedule is integer arithmetic on the simulator's tick, so
that every run puts its frames on the same steps.

Frame k belongs to sim time k / rate and goes out on the sensor step nearest to it (ties to
the later step), so a rate that does not divide the sensor rate jitters by at most half a
sensor period and never drifts; a rate at most the sensor rate (check_camera_rate) gives each
frame a step of its own, so none is skipped or sent twice.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from quad_msgs_bridge.frame_steps import FrameSteps
from quad_sim.errors import SimConfigError

from .camera import CameraInfo, Renderer
from .camera_config import CameraParams, check_camera_rate

Vector = Sequence[float] | np.ndarray


class FrameSource(Protocol):
    """Renders what a camera at a vehicle's pose sees (pybullet_camera.PyBulletCamera is one)."""

    @property
    def renderer(self) -> Renderer: ...

    @property
    def params(self) -> CameraParams: ...

    @property
    def info(self) -> CameraInfo: ...

    def render(self, position: Vector, orientation: Vector) -> _Rendered: ...


class _Rendered(Protocol):
    @property
    def rgb(self) -> np.ndarray: ...

    @property
    def depth(self) -> np.ndarray: ...


@dataclass(frozen=True, eq=False)
class CameraFrame:
    """A frame of sim time stamp_ns: rgb (H, W, 3) uint8 and depth (H, W) float32 m (REP-118)."""

    stamp_ns: int
    rgb: np.ndarray
    depth: np.ndarray


class FrameSchedule:
    """Which sensor steps (stamps, multiples of sensor_period_ns) carry a frame at ``rate`` Hz."""

    def __init__(self, rate: float, sensor_period_ns: int) -> None:
        if sensor_period_ns <= 0:
            raise SimConfigError(f"sensor_period_ns must be > 0, got {sensor_period_ns}")
        check_camera_rate(rate, 1e9 / sensor_period_ns)
        self.period_ns = sensor_period_ns
        # The contract's rule, the one fusion_node waits by (quad_msgs_bridge.frame_steps).
        self._steps = FrameSteps(rate, sensor_period_ns)
        self._next = 0  # the frame to send next
        # Its step, kept: step_of is exact Fraction arithmetic, too slow to redo on every step.
        self._next_step = self._steps.step_of(0)

    def step_of(self, k: int) -> int:
        """The sensor step (index) frame k goes out on: k / rate rounded to the nearest step."""
        return self._steps.step_of(k)

    def due(self, stamp_ns: int) -> bool:
        """Whether the step stamped ``stamp_ns`` carries the next frame; each frame is due once."""
        if stamp_ns // self.period_ns < self._next_step:
            return False
        self._next += 1
        self._next_step = self._steps.step_of(self._next)
        return True


class CameraSensor:
    """One vehicle's camera: its schedule and its renderer (each vehicle renders its own view)."""

    def __init__(self, source: FrameSource, sensor_period_ns: int) -> None:
        self.source = source
        self.schedule = FrameSchedule(source.params.rate, sensor_period_ns)

    @property
    def info(self) -> CameraInfo:
        return self.source.info

    def due(self, stamp_ns: int) -> bool:
        return self.schedule.due(stamp_ns)

    def sample(self, stamp_ns: int, position: Vector, orientation: Vector) -> CameraFrame:
        """The frame of a vehicle at ``position`` (m, world), ``orientation`` (x, y, z, w) at stamp_ns."""
        frame = self.source.render(position, orientation)
        return CameraFrame(stamp_ns, frame.rgb, frame.depth)
