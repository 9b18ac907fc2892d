"""A free-running run that falls behind the wall clock, told while it flies (fly's warning).

Three signs, over the time since the last check: the world runs slower than the
factor asked for, steps pass without a new command (the vehicle flies on an older
one), or the commands arrive a step or more after their step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .monitor import Monitor

WARNING_PERIOD = 5.0  # wall s between two warnings


@dataclass
class Pace:
    """What the last check saw."""

    wall: float = -math.inf  # monotonic s
    sim: float = 0.0  # s
    warned: float = -math.inf  # monotonic s of the last warning


def falling_behind(pace: Pace, monitor: Monitor, realtime: float | None, now: float) -> str | None:
    """The warning line for the window since the last check, or None (on time, lockstep, or warned lately)."""
    recent = monitor.recent_lateness()
    sim = monitor.sim_time
    # The window ends at the newest step's arrival, not now: after the last step of a flight the
    # wall time goes on while sim time stands, which is no falling behind (measured: every
    # --realtime 1 flight ended with a false "0.59x-0.71x" warning at 6.00 s).
    stepped = monitor.last_wall if monitor.last_wall is not None else now
    last_wall, last_sim = pace.wall, pace.sim
    pace.wall, pace.sim = stepped, sim
    if realtime is None or sim <= last_sim or last_sim == 0.0 or stepped <= last_wall:
        return None  # lockstep, nothing new, or a window that holds the start-up wait
    signs = _signs(monitor, realtime, sim - last_sim, stepped - last_wall, recent)
    if not signs or now - pace.warned < WARNING_PERIOD:
        return None
    pace.warned = now
    return _warning(sim, signs)


def fell_behind(pace: Pace, monitor: Monitor, realtime: float | None) -> str | None:
    """At the end of a free-running flight that no warning has covered yet: the same signs over the whole flight.

    The checks while flying come every half wall second and the first only starts the window, so
    a flight that is over within a second (a short one, or a fast one) is never checked; this
    one is, whatever the machine's speed.
    """
    first, last, sim = monitor.first_wall, monitor.last_wall, monitor.sim_time
    if realtime is None or pace.warned > -math.inf or first is None or last is None or last <= first or sim <= 0.0:
        return None
    entries = [e for record in monitor.records.values() for e in record.latency]
    signs = _signs(monitor, realtime, sim, last - first, entries)
    return _warning(sim, signs) if signs else None


def _signs(
    monitor: Monitor, realtime: float, sim_span: float, wall_span: float, entries: list[tuple[int, float, float | None]]
) -> list[str]:
    factor = sim_span / wall_span
    steps = sim_span / (monitor.period_ns * 1e-9) * len(monitor.records)
    without = max(0.0, 1.0 - len(entries) / steps) if steps else 0.0
    late = sorted(e[1] for e in entries)
    signs = []
    if factor < 0.9 * realtime:
        signs.append(f"the world runs at {factor:.2f}x real time of the {realtime:g}x asked")
    if without > 0.1:
        signs.append(f"{without:.0%} of steps get no new command (the vehicle flies on the one before)")
    if late and late[len(late) // 2] >= 1.0:
        signs.append(f"commands arrive up to {late[-1]:.0f} steps after their step")
    return signs


def _warning(sim: float, signs: list[str]) -> str:
    return (
        f"\nwarning at {sim:.2f} s: free-running falls behind: {'; '.join(signs)}. "
        "Lockstep (no --realtime) or a lower factor keeps up."
    )
