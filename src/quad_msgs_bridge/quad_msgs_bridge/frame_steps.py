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
