"""What the view shows and where: entity paths per vehicle, and the batches its numbers wait in.

Pure (no Rerun, no ROS): the live view and the replay both fill these from messages, so the paths,
the series and the decimation are the same in both and testable without a flight.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from quad_msgs_bridge.rotations import quaternions_to_euler

TIMELINE = "sim_time"  # seconds of sim time, from the header stamps
LONE = "quad"  # the entity name of a lone vehicle (its topics have no namespace)
POSE_PERIOD = 0.04  # sim s between drawn poses: 25 Hz is smooth to the eye, a twentieth of the steps
TRAIL_POINTS = 1500  # poses the trail keeps (60 s at 25 Hz): its cost per draw stays bounded
IMAGE_PERIOD = 0.1  # sim s between drawn colour frames (10 of the camera's 30 Hz)
DEPTH_PERIOD = 0.2  # sim s between drawn depth frames
BATCH_STEPS = 250  # control steps per batch of scalars sent as columns: 0.5 s of sim time
ATTITUDE = ("roll", "pitch", "yaw")
ROTORS = 4


def vehicle_name(namespace: str) -> str:
    """The entity name of a vehicle: its namespace, or ``quad`` for the lone vehicle."""
    return namespace.strip("/") or LONE


@dataclass(frozen=True)
class Paths:
    """The entity paths of one vehicle."""

    name: str

    @property
    def body(self) -> str:
        return f"world/{self.name}"  # posed by odom; the model's shapes hang below it

    @property
    def model(self) -> str:
        return f"world/{self.name}/model"

    @property
    def trail(self) -> str:
        return f"world/trails/{self.name}"  # in the world frame, not the moving body's

    @property
    def reference(self) -> str:
        return f"world/references/{self.name}"

    @property
    def image(self) -> str:
        return f"camera/{self.name}/image"

    @property
    def depth(self) -> str:
        return f"camera/{self.name}/depth"

    @property
    def plots(self) -> str:
        return f"plots/{self.name}"

    def plot(self, quantity: str) -> str:
        """altitude, roll, pitch, yaw (each with its setpoint) or motors."""
        return f"plots/{self.name}/{quantity}"


def paths_of(namespace: str) -> Paths:
    return Paths(vehicle_name(namespace))


class Decimator:
    """Passes a stamp once at least ``period`` sim s after the last one it passed (the first always)."""

    __slots__ = ("_next", "period_ns")

    def __init__(self, period: float) -> None:
        self.period_ns = round(period * 1e9)
        self._next = -(2**63)

    def due(self, stamp_ns: int) -> bool:
        if stamp_ns < self._next:
            return False
        self._next = stamp_ns + self.period_ns
        return True


class Series:
    """Rows of one quantity, first of each stamp (a lockstep re-send comes again with its stamp)."""

    __slots__ = ("_last", "rows", "stamps", "width")

    def __init__(self, width: int) -> None:
        self.width = width
        self.stamps: list[int] = []
        self.rows: list[tuple[float, ...]] = []
        self._last = -(2**63)

    def add(self, stamp_ns: int, row: tuple[float, ...]) -> bool:
        """Keep the row unless its stamp is not newer than the last kept; whether it was kept."""
        if stamp_ns <= self._last:
            return False
        self._last = stamp_ns
        self.stamps.append(stamp_ns)
        self.rows.append(row)
        return True

    def take(self) -> tuple[np.ndarray, np.ndarray]:
        """(seconds, values of shape (n, width)) of everything kept since the last take; then empty."""
        t = np.array(self.stamps, dtype=np.int64) * 1e-9
        values = np.array(self.rows, dtype=float).reshape(len(self.rows), self.width)
        self.stamps, self.rows = [], []
        return t, values

    def __len__(self) -> int:
        return len(self.stamps)


def degrees_of(quaternions: np.ndarray) -> np.ndarray:
    """(n, 3) roll, pitch, yaw in degrees of (n, 4) quaternions (x, y, z, w)."""
    if len(quaternions) == 0:
        return np.zeros((0, 3))
    return np.degrees(quaternions_to_euler(quaternions))


@dataclass
class SetpointColumns:
    """A batch of setpoints as the plots take them: altitude m, roll, pitch, yaw deg."""

    t: np.ndarray
    altitude: np.ndarray
    attitude: np.ndarray  # (n, 3) deg


def setpoint_columns(t: np.ndarray, rows: np.ndarray) -> SetpointColumns:
    """Setpoint rows (z, qx, qy, qz, qw): position.z is the altitude, the orientation the attitude."""
    return SetpointColumns(t, rows[:, 0], degrees_of(rows[:, 1:5]))


@dataclass
class Trail:
    """The last ``limit`` positions of a vehicle, for its LineStrips3D."""

    limit: int = TRAIL_POINTS
    points: list[tuple[float, float, float]] = field(default_factory=list)

    def extend(self, positions: np.ndarray) -> None:
        self.points.extend(map(tuple, positions.tolist()))
        if len(self.points) > self.limit:
            del self.points[: len(self.points) - self.limit]


def finite_rows(values: np.ndarray) -> np.ndarray:
    """Which rows hold only finite numbers (a NaN would break a strip or a pose)."""
    return np.all(np.isfinite(values), axis=1) if values.size else np.zeros(len(values), dtype=bool)
