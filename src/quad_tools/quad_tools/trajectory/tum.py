"""TUM trajectory files: one pose per line, ``timestamp tx ty tz qx qy qz qw``, seconds and metres.

The format of the TUM RGB-D benchmark, which evo, rpg_trajectory_evaluation and most SLAM
systems read and write. Stamps are written with nine decimals, so integer nanoseconds survive
the round trip exactly; ``#`` starts a comment line.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import TrajectoryError
from .poses import Trajectory

HEADER = "# timestamp tx ty tz qx qy qz qw"


def format_tum(traj: Trajectory) -> str:
    """The text of a TUM file of ``traj``; positions and quaternions with 17 significant digits (exact doubles)."""
    lines = [HEADER]
    for ns, p, q in zip(traj.stamps_ns, traj.positions, traj.quaternions, strict=True):
        sec, nsec = divmod(int(ns), 1_000_000_000)
        values = " ".join(f"{v:.17g}" for v in (*p, *q))
        lines.append(f"{sec}.{nsec:09d} {values}")
    return "\n".join(lines) + "\n"


def write_tum(path: Path, traj: Trajectory) -> Path:
    """Write ``traj`` to ``path`` (parents made); the path back."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(format_tum(traj))
    return path


def _stamp_ns(text: str, where: str) -> int:
    sec, _, frac = text.partition(".")
    if not (sec.lstrip("-").isdigit() and (frac == "" or frac.isdigit())):
        raise TrajectoryError(f"{where}: the timestamp {text!r} is not a number of seconds")
    frac = (frac + "000000000")[:9]
    sign = -1 if sec.startswith("-") else 1
    return sign * (abs(int(sec)) * 1_000_000_000 + int(frac))


def read_tum(path: Path) -> Trajectory:
    """The trajectory of a TUM file; TrajectoryError naming the file and line of anything malformed."""
    try:
        text = path.read_text()
    except OSError as exc:
        raise TrajectoryError(f"cannot read the TUM file {path}: {exc.strerror or exc}") from None
    stamps: list[int] = []
    values: list[list[float]] = []
    for number, line in enumerate(text.splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        where = f"{path}:{number}"
        fields = line.replace(",", " ").split()
        if len(fields) != 8:
            raise TrajectoryError(f"{where}: {len(fields)} fields, a TUM line has 8 (timestamp tx ty tz qx qy qz qw)")
        stamps.append(_stamp_ns(fields[0], where))
        try:
            values.append([float(v) for v in fields[1:]])
        except ValueError:
            raise TrajectoryError(f"{where}: a pose value is not a number") from None
    if not stamps:
        raise TrajectoryError(f"the TUM file {path} holds no poses")
    data = np.asarray(values)
    try:
        return Trajectory.of(stamps, data[:, :3], data[:, 3:])
    except TrajectoryError as exc:
        raise TrajectoryError(f"{path}: {exc}") from None
