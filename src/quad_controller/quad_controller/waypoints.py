"""Waypoint files in the form of RotorS's waypoint_publisher_file: one waypoint per line.

    # wait_time[s]  x[m]  y[m]  z[m]  yaw[deg]
    2.0  1.0  1.0  1.5  0
    6.0 -1.0  1.0  1.5  90

Waypoint i is the reference from the sum of the earlier wait times, for its own wait time.
Blank lines and everything after a ``#`` are ignored (RotorS's reader has no comments; a file
without them reads the same in both). Every mistake is one ConfigError naming the file and line.
"""

from __future__ import annotations

import math
from pathlib import Path

from quad_msgs_bridge.errors import ConfigError
from quad_msgs_bridge.units import read_text

from .trajectories import Waypoint

COLUMNS = ("wait_time[s]", "x[m]", "y[m]", "z[m]", "yaw[deg]")


def parse_waypoints(text: str, *, source: str) -> tuple[Waypoint, ...]:
    """The waypoints of a file's text; ``source`` names it in the errors."""
    out: list[Waypoint] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        where = f"{source}:{number}"
        words = line.split()
        if len(words) != len(COLUMNS):
            raise ConfigError(
                f"{where}: expected {len(COLUMNS)} numbers ({' '.join(COLUMNS)}), got {len(words)}: {_shown(line)}"
            )
        values = []
        for name, word in zip(COLUMNS, words, strict=True):
            try:
                value = float(word)
            except ValueError:
                raise ConfigError(f"{where}: {name} is not a number: {_shown(word)}") from None
            if not math.isfinite(value):
                shown = word if len(word) <= 60 else word[:60] + "..."  # a 400-digit number reads as inf
                raise ConfigError(f"{where}: {name} must be a finite number, got {shown}")
            values.append(value)
        wait, x, y, z, yaw = values
        if not wait > 0.0:
            raise ConfigError(f"{where}: wait_time must be > 0 s, got {wait:g}")
        if z < 0.0:
            raise ConfigError(f"{where}: z = {z:g} m is below the ground (z = 0)")
        out.append(Waypoint(wait, (x, y, z), math.radians(yaw)))
    if not out:
        raise ConfigError(f"{source}: no waypoints (one per line: {' '.join(COLUMNS)})")
    return tuple(out)


def load_waypoints(path: str | Path) -> tuple[Waypoint, ...]:
    """Read a waypoint file; ConfigError naming the file (and line) when it cannot be used."""
    return parse_waypoints(read_text(path, "waypoint"), source=str(path))


def _shown(text: str, limit: int = 60) -> str:
    """A piece of the offending line, cut short: an error names the problem, it does not print the file."""
    return repr(text if len(text) <= limit else text[:limit] + "...")
