"""The figures of one run (summary.json), computed from a Record; no ROS here."""

from __future__ import annotations

import itertools
import math
from dataclasses import asdict, dataclass

import numpy as np

from quad_controller.trajectory_spec import Tracking
from quad_msgs_bridge.rotations import quaternions_to_euler as euler_zyx

from .monitor import Record
from .tracking import tracking_figures

RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)


@dataclass(frozen=True)
class RollSegment:
    start: float  # s
    end: float  # s
    setpoint_deg: float
    peak_deg: float  # max for a positive setpoint, min for a negative one


@dataclass(frozen=True)
class Latency:
    """How late the commands arrived, as the listener saw them (the first command of each stamp).

    steps: how many steps the newest /clock was past the command's step when the command
    arrived (free-running, the simulator flies on the previous command meanwhile; in lockstep
    it waits, so this is 0 up to the listener's own view of the order). ms: wall time from
    the step's /clock to its command, at the listener.
    """

    commands: int
    late_commands: int  # one step or more behind
    steps_without_command: int  # steps the listener saw no command for (free-running: an older one flew)
    steps_median: float
    steps_p95: float
    steps_max: float
    ms_median: float | None
    ms_p95: float | None
    ms_max: float | None


def latency(entries: list[tuple[int, float, float | None]], steps_seen: int) -> Latency | None:
    if not entries:
        return None
    steps = np.array([e[1] for e in entries])
    ms = np.array([e[2] for e in entries if e[2] is not None])
    return Latency(
        commands=len(entries),
        late_commands=int(np.count_nonzero(steps >= 1.0)),
        steps_without_command=max(steps_seen - len(entries), 0),
        steps_median=float(np.median(steps)),
        steps_p95=float(np.percentile(steps, 95)),
        steps_max=float(steps.max()),
        ms_median=float(np.median(ms)) if ms.size else None,
        ms_p95=float(np.percentile(ms, 95)) if ms.size else None,
        ms_max=float(ms.max()) if ms.size else None,
    )


@dataclass(frozen=True)
class Summary:
    sim_time: float
    steps: int
    wall_time: float
    real_time_factor: float
    altitude_start: float
    altitude_setpoint: float
    altitude_rise_time: float | None  # s, 10 % -> 90 % of the step
    altitude_overshoot_percent: float
    altitude_final_error: float  # m, setpoint - z at the end
    roll_segments: list[RollSegment]
    roll_rms_error_deg: float  # true roll vs setpoint over the run
    roll_max_abs_after_4s_deg: float | None
    filter_roll_rms_error_deg: float | None  # estimate vs true roll
    rotor_speed_min_rpm: float
    rotor_speed_max_rpm: float
    clock_strictly_increasing: bool
    clock_skipped_steps: int
    nan_values: int
    messages: dict[str, dict[str, int]]  # per topic: received, unique stamps, re-sends, regressions, first/last stamp
    command_latency: Latency | None = None
    # A mission's tracking (None without a reference): errors after tracking_from_s, path lengths, and
    # each waypoint's settling time (RotorS's: within settling_radius_m for settled_for_s; the first, the
    # start, is not scored: null), and how many of the others settled.
    tracking_from_s: float | None = None
    position_rms_error_m: float | None = None
    position_max_error_m: float | None = None
    altitude_max_error_m: float | None = None
    path_length_m: float | None = None
    reference_path_length_m: float | None = None
    settling_radius_m: float | None = None
    settled_for_s: float | None = None
    waypoints_settled: int | None = None
    waypoint_settling_s: list[float | None] | None = None
    waypoint_final_error_m: list[float] | None = None

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


def _step_on(t: np.ndarray, series_t: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Sample a series at times t (previous value held)."""
    idx = np.clip(np.searchsorted(series_t, t, side="right") - 1, 0, len(series_t) - 1)
    return values[idx]


def summarize(rec: Record, *, wall_time: float, sensor_period: float, tracking: Tracking | None = None) -> Summary:
    odom_t, odom = rec.odom.t, rec.odom.values
    if len(odom_t) < 2:
        raise ValueError("the run produced fewer than two odometry messages")
    sp_t, sp = rec.setpoint.t, rec.setpoint.values
    z = odom[:, 2]
    attitude = euler_zyx(odom[:, 3:7])
    roll = np.degrees(attitude[:, 0])

    z0 = float(z[0])
    z_sp = float(_step_on(odom_t[-1:], sp_t, sp[:, 0])[0]) if len(sp_t) else z0
    sp_on_odom = _step_on(odom_t, sp_t, sp) if len(sp_t) else np.tile([z0, 0, 0, 0, 1], (len(odom_t), 1))
    roll_sp = np.degrees(euler_zyx(sp_on_odom[:, 1:5])[:, 0])

    rise: float | None = None
    step = z_sp - z0
    if abs(step) > 1e-6:
        frac = (z - z0) / step
        above10 = np.nonzero(frac >= 0.1)[0]
        above90 = np.nonzero(frac >= 0.9)[0]
        if len(above10) and len(above90):
            rise = float(odom_t[above90[0]] - odom_t[above10[0]])
        overshoot = max(0.0, float(np.max(frac) - 1.0) * 100.0)
    else:
        overshoot = 0.0

    segments = []
    # A mission's roll setpoint is the position loop's, new every step: no segments to report.
    change = np.nonzero(np.diff(roll_sp) != 0)[0] + 1 if tracking is None else np.array([], dtype=int)
    bounds = [0, *change.tolist(), len(roll_sp)]
    for a, b in itertools.pairwise(bounds if tracking is None else []):
        value = float(roll_sp[a])
        if b > a and abs(value) > 1e-9:
            peak = float(np.max(roll[a:b]) if value > 0 else np.min(roll[a:b]))
            end = float(odom_t[b]) if b < len(odom_t) else float(odom_t[-1])
            segments.append(RollSegment(float(odom_t[a]), end, round(value, 6), peak))

    late = odom_t >= 4.0
    est_rms: float | None = None
    if len(rec.estimate.stamps):
        est_t, est = rec.estimate.t, euler_zyx(rec.estimate.values)
        true_on_est = _step_on(est_t, odom_t, attitude[:, 0])
        est_rms = float(np.degrees(np.sqrt(np.mean((est[:, 0] - true_on_est) ** 2))))

    speeds = rec.motor_speeds.values
    clock = np.array(rec.clock.stamps, dtype=np.int64)
    period_ns = round(sensor_period * 1e9)
    gaps = np.diff(clock)
    nan_values = int(sum(np.count_nonzero(~np.isfinite(s.values)) for s in (rec.odom, rec.motor_speeds, rec.command)))
    sim_time = float(odom_t[-1])
    return Summary(
        sim_time=sim_time,
        steps=len(odom_t),
        wall_time=wall_time,
        real_time_factor=sim_time / wall_time if wall_time > 0 else float("nan"),
        altitude_start=z0,
        altitude_setpoint=z_sp,
        altitude_rise_time=rise,
        altitude_overshoot_percent=overshoot,
        altitude_final_error=float(z_sp - z[-1]),
        roll_segments=segments,
        roll_rms_error_deg=float(np.sqrt(np.mean((roll - roll_sp) ** 2))),
        roll_max_abs_after_4s_deg=float(np.max(np.abs(roll[late]))) if late.any() else None,
        filter_roll_rms_error_deg=est_rms,
        rotor_speed_min_rpm=float(np.min(speeds) * RPM_PER_RAD_S) if speeds.size else float("nan"),
        rotor_speed_max_rpm=float(np.max(speeds) * RPM_PER_RAD_S) if speeds.size else float("nan"),
        clock_strictly_increasing=rec.clock.regressions == 0 and bool(np.all(gaps > 0)),
        clock_skipped_steps=int(np.sum(np.maximum(gaps // period_ns - 1, 0))) if period_ns and len(gaps) else 0,
        nan_values=nan_values,
        messages={
            name: {
                "received": series.received,
                "unique": len(series.stamps),
                "duplicates": series.duplicates,
                "regressions": series.regressions,
                "first_ns": series.stamps[0] if series.stamps else -1,
                "last_ns": series.stamps[-1] if series.stamps else -1,
            }
            for name, series in (
                ("clock", rec.clock),
                ("odom", rec.odom),
                ("imu/data", rec.estimate),
                ("motor_speeds", rec.motor_speeds),
                ("command/motor_speed", rec.command),
                ("setpoint", rec.setpoint),
                ("command/trajectory", rec.reference),
            )
        },
        command_latency=latency(rec.latency, len(rec.clock.stamps)),
        **_tracking(rec, tracking),  # type: ignore[arg-type]
    )


def _tracking(rec: Record, tracking: Tracking | None) -> dict[str, object]:
    """A mission's tracking fields of the Summary; none when there is no reference to score against."""
    if tracking is None or not rec.reference.stamps:
        return {}
    odom = rec.odom.values
    f = tracking_figures(rec.odom.t, odom[:, :3], rec.reference.t, rec.reference.values, tracking)
    return {
        "tracking_from_s": f.settle_time,
        "position_rms_error_m": f.position_rms_error,
        "position_max_error_m": f.position_max_error,
        "altitude_max_error_m": f.altitude_max_error,
        "path_length_m": f.path_length,
        "reference_path_length_m": f.reference_path_length,
        "settling_radius_m": tracking.settling_radius,
        "settled_for_s": tracking.settled_for,
        "waypoints_settled": sum(w.settling_time is not None for w in f.waypoints[1:]) if f.waypoints else None,
        "waypoint_settling_s": [w.settling_time for w in f.waypoints] if f.waypoints else None,
        "waypoint_final_error_m": [w.final_error for w in f.waypoints] if f.waypoints else None,
    }


def summary_lines(s: Summary, namespace: str = "") -> list[str]:
    """What fly prints of a run: a mission's tracking, or the paper's altitude and roll, then the pace."""
    lines = [f"{namespace}:"] if namespace else []
    lines += _tracking_lines(s) if s.path_length_m is not None else _attitude_lines(s)
    lines.append(f"rotor speed {s.rotor_speed_min_rpm:.0f} - {s.rotor_speed_max_rpm:.0f} RPM")
    lines.append(
        f"{s.steps} steps, {s.sim_time:.2f} s sim in {s.wall_time:.2f} s wall = {s.real_time_factor:.2f}x real time"
    )
    return lines


def _attitude_lines(s: Summary) -> list[str]:
    lines = [
        f"altitude: {s.altitude_start:.3f} -> {s.altitude_setpoint:.3f} m, rise time "
        + (f"{s.altitude_rise_time:.2f} s" if s.altitude_rise_time is not None else "n/a")
        + f", overshoot {s.altitude_overshoot_percent:.1f} %, final error {s.altitude_final_error * 100:.1f} cm",
    ]
    for seg in s.roll_segments:
        lines.append(
            f"roll {seg.setpoint_deg:+.1f} deg on [{seg.start:.2f}, {seg.end:.2f}) s: peak {seg.peak_deg:+.2f} deg"
        )
    lines.append(
        f"roll tracking rms {s.roll_rms_error_deg:.2f} deg; filter vs truth rms "
        + (f"{s.filter_roll_rms_error_deg:.2f} deg" if s.filter_roll_rms_error_deg is not None else "n/a")
    )
    return lines


def _tracking_lines(s: Summary) -> list[str]:
    if s.position_rms_error_m is None or s.position_max_error_m is None or s.altitude_max_error_m is None:
        lines = [f"position error: n/a (the flight ended before {s.tracking_from_s:.2f} s)"]
    else:
        lines = [
            f"position error after {s.tracking_from_s:.2f} s: rms {s.position_rms_error_m * 100:.2f} cm, "
            f"max {s.position_max_error_m * 100:.2f} cm; altitude within {s.altitude_max_error_m * 100:.2f} cm"
        ]
    lines.append(f"path {s.path_length_m:.2f} m flown, {s.reference_path_length_m:.2f} m of reference")
    for i, settled in enumerate(s.waypoint_settling_s or []):
        final = (s.waypoint_final_error_m or [])[i]
        if i == 0:
            lines.append(f"waypoint 0: the start, not scored (as in RotorS), final error {final * 100:.1f} cm")
            continue
        shown = f"settled in {settled:.2f} s" if settled is not None else "did not settle"
        lines.append(
            f"waypoint {i}: {shown} (within {s.settling_radius_m:g} m for {s.settled_for_s:g} s), "
            f"final error {final * 100:.1f} cm"
        )
    return lines
