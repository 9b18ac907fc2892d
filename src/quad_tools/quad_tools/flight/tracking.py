"""How well a mission followed its reference: the figures of summary.json and of the tracking plot.

From the vehicle's positions (odom) and the reference points (command/trajectory), both on
their stamps; no ROS here. The error is the distance between the vehicle and the reference
point of the same stamp (the newest point at or before it). A waypoint's settling time is
RotorS's (rotors_evaluation's waypoints_eval.py): from the waypoint's start to the first moment
from which the vehicle stays within ``settling_radius`` of it for ``settled_for`` s, within the
waypoint's own time; None when it never does. As there, the first waypoint is not scored: the
flight starts at it (RotorS's, on the ground).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from quad_controller.trajectory_spec import Tracking


@dataclass(frozen=True)
class WaypointSettling:
    index: int
    start: float  # s, when it became the reference
    end: float  # s, when the next one did (or the flight ended)
    position: tuple[float, float, float]  # m
    settling_time: float | None  # s after start; None: did not settle within its time
    final_error: float  # m, at the end of its time


@dataclass(frozen=True)
class TrackingFigures:
    settle_time: float  # s: the errors below are taken from here on
    position_rms_error: float | None  # m, 3D; None when no sample is after settle_time
    position_max_error: float | None  # m
    altitude_max_error: float | None  # m, |z - z_ref| after settle_time
    path_length: float  # m flown
    reference_path_length: float  # m of the reference
    waypoints: tuple[WaypointSettling, ...]  # only for a reference of waypoint steps


def reference_on(t: np.ndarray, ref_t: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """The reference rows in force at times t (the newest at or before each; the first before it)."""
    idx = np.clip(np.searchsorted(ref_t, t, side="right") - 1, 0, len(ref_t) - 1)
    return ref[idx]


def path_length(points: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1))) if len(points) > 1 else 0.0


def settling_time(t: np.ndarray, error: np.ndarray, *, radius: float, settled_for: float) -> float | None:
    """RotorS's settling time over one waypoint's samples (t from its start)."""
    entered: float | None = None
    for ti, ei in zip(t, error, strict=True):
        if ei <= radius:
            if entered is None:
                entered = float(ti)
            elif ti - entered >= settled_for:
                return entered - float(t[0])
        else:
            entered = None
    return None


def _steps(ref_t: np.ndarray, ref: np.ndarray, end: float) -> list[tuple[float, float, np.ndarray]]:
    """(start, end, row) of each run of one reference point: the waypoints of a reference of steps."""
    if not len(ref_t) or np.any(ref[:, 4:10] != 0.0):
        return []  # a moving reference: no waypoints
    change = np.nonzero(np.any(np.diff(ref[:, :4], axis=0) != 0.0, axis=1))[0] + 1
    starts = [0, *change.tolist()]
    out = []
    for i, a in enumerate(starts):
        t_end = float(ref_t[starts[i + 1]]) if i + 1 < len(starts) else end
        out.append((float(ref_t[a]), t_end, ref[a]))
    return out


def tracking_figures(
    odom_t: np.ndarray, position: np.ndarray, ref_t: np.ndarray, ref: np.ndarray, tracking: Tracking
) -> TrackingFigures:
    """The figures of a flight: positions (n, 3) on odom_t (s), reference rows (m, 10) on ref_t (s)."""
    if not len(ref_t):
        raise ValueError("no reference point was received: nothing to score")
    on = reference_on(odom_t, ref_t, ref)
    error = np.linalg.norm(position - on[:, :3], axis=1)
    late = odom_t >= tracking.settle_time
    waypoints = []
    steps = _steps(ref_t, ref, float(odom_t[-1]))
    for i, (start, end, row) in enumerate(steps):
        last = i + 1 == len(steps)
        window = (odom_t >= start) & ((odom_t < end) | last)  # the last waypoint holds to the end
        here = np.linalg.norm(position[window] - row[:3], axis=1)
        if not here.size:
            continue  # a waypoint shorter than a step of the odometry
        settled = (
            None
            if i == 0
            else settling_time(odom_t[window], here, radius=tracking.settling_radius, settled_for=tracking.settled_for)
        )
        where = (float(row[0]), float(row[1]), float(row[2]))
        waypoints.append(WaypointSettling(i, start, end, where, settled, float(here[-1])))
    return TrackingFigures(
        settle_time=tracking.settle_time,
        position_rms_error=float(np.sqrt(np.mean(error[late] ** 2))) if late.any() else None,
        position_max_error=float(np.max(error[late])) if late.any() else None,
        altitude_max_error=float(np.max(np.abs(position[late, 2] - on[late, 2]))) if late.any() else None,
        path_length=path_length(position),
        reference_path_length=path_length(ref[:, :3]),
        waypoints=tuple(waypoints),
    )
