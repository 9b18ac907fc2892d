"""Which sensor step carries camera frame k: part of the topic contract, shared by the simulator and
the nodes that wait for a frame's estimate (fusion_node).

Frame k belongs to sim time k / rate and goes out on the sensor step nearest to it, ties to
the later step, computed exactly (the float rate as the fraction it is), so that every node
agrees on every frame's step for ever.
"""

from __future__ import annotations

import math
from fractions import Fraction

from .errors import ConfigError


class FrameSteps:
    """The steps of the frames of a ``rate`` Hz camera on a ``sensor_period_ns`` tick."""

    def __init__(self, rate: float, sensor_period_ns: int) -> None:
        if sensor_period_ns <= 0:
            raise ConfigError(f"the sensor period must be > 0 ns, got {sensor_period_ns}")
        if not (math.isfinite(rate) and 0.0 < rate <= 1e9 / sensor_period_ns):
            raise ConfigError(f"a camera rate must be in (0, {1e9 / sensor_period_ns:g}] Hz, got {rate:g}")
        self.period_ns = sensor_period_ns
        self._steps_per_frame = Fraction(10**9) / (Fraction(rate) * sensor_period_ns)

    def step_of(self, k: int) -> int:
        """The sensor step (index) frame k goes out on."""
        return math.floor(k * self._steps_per_frame + Fraction(1, 2))

    def stamp_of(self, k: int) -> int:
        """Frame k's stamp, ns."""
        return self.step_of(k) * self.period_ns


def publication_delay(rate: float, sensor_period_ns: int, workers: int) -> int:
    """Steps from frame k's own step to the step the simulator publishes it on (camera_workers
    ``workers``): 0 when it renders in process; with W render workers the fewest steps between
    frame k and frame k + W, floor(W * steps per frame), at least 1 (quad_sim/world/cameras.py).

    floor(a + b) - floor(a) >= floor(b), so no frame k + W is due before frame k is out. A node
    that waits for a frame's answer (fusion_node's frame_delay_steps) waits this much later.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 0:
        raise ConfigError(f"camera workers must be an integer >= 0, got {workers!r}")
    if workers == 0:
        return 0
    steps = FrameSteps(rate, sensor_period_ns)._steps_per_frame
    return max(1, math.floor(workers * steps))
