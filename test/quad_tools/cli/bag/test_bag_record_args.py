"""bag record's way out after Ctrl-C: what the readers already hold goes into the bag (no ROS)."""

from __future__ import annotations

import pytest


def test_the_drain_after_ctrl_c_takes_what_keeps_coming_then_stops_when_quiet() -> None:
    from quad_tools.cli.bag.record import DRAIN_MAX, DRAIN_QUIET, drain

    t = [0.0]
    arrivals = iter([3, 2, 1] + [0] * 100)  # messages taken per spin: a backlog, then nothing
    got = [0]

    def spin(timeout: float) -> None:
        t[0] += timeout
        got[0] += next(arrivals)

    drain(spin, lambda: got[0], clock=lambda: t[0])
    assert got[0] == 6
    assert t[0] == pytest.approx(0.15 + DRAIN_QUIET, abs=0.051)  # three busy spins, then the quiet

    t[0], got[0] = 0.0, 0

    def flood(timeout: float) -> None:
        t[0] += timeout
        got[0] += 1

    drain(flood, lambda: got[0], clock=lambda: t[0])
    assert t[0] == pytest.approx(DRAIN_MAX, abs=0.051)  # bounded however much keeps coming
