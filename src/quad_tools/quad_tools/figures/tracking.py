"""A mission's figures (``quadsim plot``): the flown path against the reference, and the position error.

Written only when the bag has the vehicle's position reference (``command/trajectory``); the
paper's attitude flights have none and get nothing, and no line of output. The error is the
one flight/tracking.py scores (summary.json): the distance from the vehicle (odom) to the
reference point in force at the same stamp, the newest at or before it. The time from which
summary.json takes its errors (``tracking_from_s``) is not in the bag: the caller passes it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import cast

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d import Axes3D

from quad_tools.bag.bagdata import FlightData, topic_name
from quad_tools.errors import CliError
from quad_tools.flight.tracking import reference_on

from .paper import MEASURED, SETPOINT, new_figure, paper_style, save

PATH_FIG = "tracking_path.png"
ERROR_FIG = "tracking_error.png"
TOTAL, HORIZONTAL, VERTICAL = "tab:red", "tab:blue", "tab:green"
CM = 100.0  # errors are drawn in cm, as summary.json's lines print them
WAYPOINT_MARKS = 50  # a reference of more steps than this is drawn as a line alone
MIN_SPAN = 1.0  # m: the path's axes are at least this wide


@dataclass(frozen=True)
class PositionErrors:
    """The position error at the odometry's stamps, m."""

    t: np.ndarray  # (n,) s
    total: np.ndarray  # (n,) |p - p_ref|
    horizontal: np.ndarray  # (n,) |(x, y) - (x_ref, y_ref)|
    vertical: np.ndarray  # (n,) z - z_ref, signed: above the reference is positive

    def rms_after(self, start: float) -> float | None:
        """The 3D rms from ``start`` on (summary.json's position_rms_error_m); None without a sample there."""
        late = self.t >= start
        return float(np.sqrt(np.mean(self.total[late] ** 2))) if late.any() else None


def position_errors(odom_t: np.ndarray, position: np.ndarray, ref_t: np.ndarray, ref: np.ndarray) -> PositionErrors:
    """Positions (n, 3) on odom_t (s) against reference rows (m, >= 3 columns: x y z first) on ref_t (s)."""
    if not len(ref_t):
        raise ValueError("no reference point: no position error")
    d = np.asarray(position, dtype=float) - reference_on(odom_t, ref_t, ref)[:, :3]
    return PositionErrors(
        t=np.asarray(odom_t, dtype=float),
        total=np.linalg.norm(d, axis=1),
        horizontal=np.hypot(d[:, 0], d[:, 1]),
        vertical=d[:, 2],
    )


def waypoint_starts(ref_t: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Where a reference of steps (zero velocity and acceleration) takes a new point: indices; empty if it moves."""
    if not len(ref_t) or np.any(ref[:, 4:10] != 0.0):
        return np.zeros(0, dtype=int)
    change = np.nonzero(np.any(np.diff(ref[:, :4], axis=0) != 0.0, axis=1))[0] + 1
    return np.concatenate([[0], change]).astype(int)


def _errors(data: FlightData) -> PositionErrors:
    ref = data.reference
    if ref is None:
        raise CliError(f"the bag {data.path} has no {topic_name(data.namespace, 'command/trajectory')}")
    return position_errors(data.odom.t, data.odom.position, ref.t, ref.values)


def _title(data: FlightData, what: str) -> str:
    return f"{data.namespace.strip('/')}: {what}" if data.namespace.strip("/") else what


# --- the path ---------------------------------------------------------------------------------


def figure_path(data: FlightData) -> Figure:
    """Left: the path seen from above (x-y, equal axes); right: in 3D. Flown against the reference."""
    ref = data.reference
    if ref is None:
        raise CliError(f"the bag {data.path} has no {topic_name(data.namespace, 'command/trajectory')}")
    flown, wanted = data.odom.position, ref.position
    starts = waypoint_starts(ref.t, ref.values)
    marks = wanted[starts] if 0 < len(starts) <= WAYPOINT_MARKS else None
    with paper_style():
        fig = new_figure(9.0, 4.4)
        top = fig.add_subplot(1, 2, 1)
        top.plot(wanted[:, 0], wanted[:, 1], color=SETPOINT, ls="--", label="reference")
        top.plot(flown[:, 0], flown[:, 1], color=MEASURED, label="flown (odom)")
        if marks is not None:
            top.plot(marks[:, 0], marks[:, 1], "s", color=SETPOINT, ms=4, mfc="none", label="waypoints")
            for (x, y), names in _numbered(marks[:, :2]):
                top.annotate(names, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
        top.plot(*flown[0, :2], "o", color=MEASURED, ms=4, label="start")
        top.plot(*flown[-1, :2], "x", color=MEASURED, ms=5, mew=1.2, label="end")
        _fit(top, np.vstack([flown, wanted])[:, :2])
        top.set_xlabel("x (m)")
        top.set_ylabel("y (m)")
        top.set_title("seen from above (x-y)")
        top.grid(True)
        top.legend(loc="best")

        side = cast(Axes3D, fig.add_subplot(1, 2, 2, projection="3d"))
        side.plot(wanted[:, 0], wanted[:, 1], wanted[:, 2], color=SETPOINT, ls="--", label="reference")
        side.plot(flown[:, 0], flown[:, 1], flown[:, 2], color=MEASURED, label="flown (odom)")
        if marks is not None:
            side.plot(marks[:, 0], marks[:, 1], marks[:, 2], "s", color=SETPOINT, ms=4, mfc="none")
        side.plot([flown[0, 0]], [flown[0, 1]], [flown[0, 2]], "o", color=MEASURED, ms=4)
        _cube(side, np.vstack([flown, wanted]))
        side.set_xlabel("x (m)")
        side.set_ylabel("y (m)")
        side.set_zlabel("z (m)")
        side.set_title("in 3D")
        side.legend(loc="upper left")
        fig.suptitle(_title(data, "Flown path against the reference (command/trajectory)"), fontsize=10)
    return fig


def _numbered(points: np.ndarray) -> list[tuple[tuple[float, float], str]]:
    """Each distinct point once, with the numbers of the waypoints at it: a closed square's start and end share one."""
    out: dict[tuple[float, float], list[str]] = {}
    for i, (x, y) in enumerate(points):
        out.setdefault((float(x), float(y)), []).append(str(i))
    return [(where, ", ".join(names)) for where, names in out.items()]


def _half_span(points: np.ndarray) -> tuple[np.ndarray, float]:
    """The centre of the points' box and the half width of a square (cube) around it, at least MIN_SPAN across."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    return (lo + hi) / 2.0, max(float(np.max(hi - lo)) / 2.0 * 1.05, MIN_SPAN / 2.0)


def _fit(ax: Axes, points: np.ndarray) -> None:
    """Equal scales on x and y: a square around the points, so a hover's few millimetres are not blown up."""
    (x, y), half = _half_span(points)
    ax.set_xlim(x - half, x + half)
    ax.set_ylim(y - half, y + half)
    ax.set_aspect("equal", adjustable="box")  # the limits are a square already: the box follows


def _cube(ax: Axes3D, points: np.ndarray) -> None:
    """Equal scales on the three axes: a cube around the points."""
    (x, y, z), half = _half_span(points)
    ax.set_xlim(x - half, x + half)
    ax.set_ylim(y - half, y + half)
    ax.set_zlim(z - half, z + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))


# --- the error --------------------------------------------------------------------------------


def figure_error(data: FlightData, settle_time: float | None = None) -> Figure:
    """Top: |p - p_ref| and its horizontal part; bottom: the vertical error; in cm against time.

    ``settle_time`` (summary.json's tracking_from_s) is marked, and the time before it shaded,
    when it falls inside the flight; the 3D rms from it on is in the legend.
    """
    err = _errors(data)
    ref = data.reference
    assert ref is not None  # _errors checked it
    t0, t1 = float(err.t[0]), float(err.t[-1])
    scored_from = settle_time if settle_time is not None else t0
    rms = err.rms_after(scored_from)
    rms_text = f"rms {rms * CM:.2f} cm" if rms is not None else "no sample scored"
    if settle_time is not None:
        rms_text += f" from {settle_time:.2f} s"
    switches = ref.t[waypoint_starts(ref.t, ref.values)[1:]]
    with paper_style():
        fig = new_figure(7.0, 4.6)
        total_ax, vertical_ax = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
        total_ax.plot(err.t, err.total * CM, color=TOTAL, label=rf"3D $|p - p_{{ref}}|$ ({rms_text})")
        total_ax.plot(err.t, err.horizontal * CM, color=HORIZONTAL, lw=0.8, ls="--", label="horizontal (x-y)")
        total_ax.set_ylim(bottom=0.0)
        total_ax.set_ylabel("position error (cm)")
        total_ax.set_title("position error")
        vertical_ax.plot(err.t, err.vertical * CM, color=VERTICAL, label=r"vertical $z - z_{ref}$")
        vertical_ax.axhline(0.0, color="0.3", lw=0.6)
        vertical_ax.set_ylabel("vertical error (cm)")
        vertical_ax.set_xlabel("time (s)")
        vertical_ax.set_title("vertical error")
        for i, ax in enumerate((total_ax, vertical_ax)):
            if len(switches) and len(switches) <= WAYPOINT_MARKS:
                for j, ts in enumerate(switches):
                    label = "next waypoint" if i == 0 and j == 0 else None
                    ax.axvline(ts, color="0.5", lw=0.6, ls=":", label=label)
            if settle_time is not None and t0 < settle_time <= t1:
                ax.axvspan(t0, settle_time, color="0.85", alpha=0.5, lw=0)
                label = f"scored from {settle_time:.2f} s (tracking_from_s)" if i == 0 else None
                ax.axvline(settle_time, color="k", lw=0.9, ls="-.", label=label)
            ax.grid(True)
            ax.legend(loc="best")
        total_ax.set_xlim(t0, t1)
        fig.suptitle(_title(data, "Position error against the reference (command/trajectory)"), fontsize=10)
    return fig


# --- the verb ---------------------------------------------------------------------------------


def write_tracking_figures(
    data: FlightData, out: Path, *, progress: Callable[[str], None] = print, settle_time: float | None = None
) -> list[Path]:
    """Write PATH_FIG and ERROR_FIG into ``out`` if the bag has a reference; none (and no line) if not."""
    if data.reference is None:
        return []
    figures: tuple[tuple[str, str, Callable[[], Figure]], ...] = (
        (PATH_FIG, "flown path against the reference", lambda: figure_path(data)),
        (ERROR_FIG, "position error", lambda: figure_error(data, settle_time)),
    )
    written = []
    for name, what, build in figures:
        progress(f"[tracking] {what} -> {out / name}")
        written.append(save(build(), out / name))
    return written
