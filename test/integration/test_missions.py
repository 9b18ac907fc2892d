"""Missions over the real graph: the position loop follows a circle, a square of waypoints, a hover in wind.

Each check reads the bag with the independent mcap reader and computes what it asserts with
its own arithmetic (the circle's own equation, RotorS's settling rule written again here), so
the summary code is checked, not trusted.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from bagsupport import read_mcap, topic_digests
from rosharness import fresh_domain

pytestmark = pytest.mark.integration

QUADSIM = str(Path(sys.executable).with_name("quadsim"))


def fly(out: Path, *args: str) -> dict[str, Any]:
    command = [QUADSIM, "fly", "--out", str(out), "--quiet", "--no-plot", *args]
    proc = subprocess.run(command, capture_output=True, text=True, timeout=900, env=dict(os.environ))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    summary: dict[str, Any] = json.loads((out / "summary.json").read_text())
    return summary


def positions(bag: Path, topic: str = "/odom") -> tuple[np.ndarray, np.ndarray]:
    """(t s, xyz) of every odometry stamp, first of each (re-sends left out)."""
    read = read_mcap(next(bag.glob("*.mcap")), decode=[topic])
    seen: dict[int, tuple[float, float, float]] = {}
    for msg in read.decoded[topic]:
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        p = msg.pose.pose.position
        seen.setdefault(stamp, (p.x, p.y, p.z))
    stamps = sorted(seen)
    return np.array(stamps) * 1e-9, np.array([seen[s] for s in stamps])


def test_circle_tracks_the_circles_own_equation(tmp_path: Path) -> None:
    """circle.yaml: radius 1 m around (0, 0) at 1.5 m, 1 m/s anticlockwise, a 2 s smooth start."""
    summary = fly(tmp_path / "circle", "--scenario", "circle")
    t, p = positions(tmp_path / "circle" / "bag")
    assert t[0] == 0.0 and t[-1] == pytest.approx(20.0)
    ramp, speed, radius = 2.0, 1.0, 1.0
    omega = speed / radius
    first_lap = 2.0 * math.pi / omega + ramp / 2.0  # the phase omega (t - ramp / 2) reaches 2 pi
    late = t >= first_lap
    phase = omega * (t[late] - ramp / 2.0)
    expected = np.column_stack([radius * np.cos(phase), radius * np.sin(phase), np.full(phase.size, 1.5)])
    error = np.linalg.norm(p[late] - expected, axis=1)
    rms = float(np.sqrt(np.mean(error**2)))
    assert rms <= 0.05, f"position rms {rms * 100:.2f} cm after the first lap"
    assert np.abs(p[late, 2] - 1.5).max() <= 0.03
    # Anticlockwise seen from above: the angular momentum about z is positive.
    v = np.diff(p[late, :2], axis=0)
    assert np.all(p[late][:-1, 0] * v[:, 1] - p[late][:-1, 1] * v[:, 0] > 0.0)
    # The summary says the same as this test's own arithmetic.
    assert summary["status"] == "ok"
    assert summary["tracking_from_s"] == pytest.approx(first_lap)
    assert summary["position_rms_error_m"] == pytest.approx(rms, rel=0.05, abs=2e-4)
    assert summary["path_length_m"] == pytest.approx(float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))))


def rotors_settling(t: np.ndarray, error: np.ndarray, radius: float, hold: float) -> float | None:
    """rotors_evaluation's settling_time: the first entry into the ball after which it stays in for ``hold`` s."""
    bounded: float | None = None
    for ti, ei in zip(t, error, strict=True):
        if ei <= radius and bounded is None:
            bounded = ti
        elif ei <= radius and bounded is not None and ti - bounded >= hold:
            return bounded - t[0]
        elif ei > radius:
            bounded = None
    return None


SQUARE = [(2.0, (1.0, 1.0)), (8.0, (-1.0, 1.0)), (8.0, (-1.0, -1.0)), (8.0, (1.0, -1.0)), (8.0, (1.0, 1.0))]


def test_square_reaches_every_corner_and_the_summary_settling_times_are_the_bags(tmp_path: Path) -> None:
    summary = fly(tmp_path / "square", "--scenario", "square")
    t, p = positions(tmp_path / "square" / "bag")
    start = 0.0
    settling: list[float | None] = []
    for i, (wait, (x, y)) in enumerate(SQUARE):
        window = (t >= start) & (t < start + wait) if i + 1 < len(SQUARE) else t >= start
        error = np.linalg.norm(p[window] - np.array([x, y, 1.5]), axis=1)
        assert error.min() <= 0.1, f"corner {i} ({x}, {y}) never within 0.1 m: closest {error.min():.3f} m"
        assert error[-1] <= 0.1, f"corner {i}: {error[-1]:.3f} m off when the next waypoint came"
        settling.append(None if i == 0 else rotors_settling(t[window], error, 0.1, 3.0))
        start += wait
    assert all(s is not None for s in settling[1:]), settling
    assert summary["waypoint_settling_s"] == pytest.approx(settling)
    assert summary["waypoints_settled"] == len(SQUARE) - 1


def test_position_hold_in_the_outdoor_wind_stays_within_20_cm_after_2_s(tmp_path: Path) -> None:
    summary = fly(tmp_path / "hold", "--scenario", "hold", "--aero", "outdoor")
    t, p = positions(tmp_path / "hold" / "bag")
    error = np.linalg.norm(p - np.array([0.0, 0.0, 1.5]), axis=1)
    assert error[t >= 2.0].max() <= 0.2, f"max {error[t >= 2.0].max():.3f} m after 2 s"
    assert error.max() > 0.02  # the wind did push: this is not a flight in still air
    assert summary["position_max_error_m"] == pytest.approx(error[t >= 2.0].max())


def test_a_mission_is_the_same_bytes_in_every_layout_and_again(tmp_path: Path) -> None:
    args = ("--scenario", "figure8", "--duration", "2", "--gyro-noise", "0.01", "--seed", "5")
    runs = {}
    for name, extra in (("isolated", ("--isolated",)), ("over_dds", ("--no-intra-process",)), ("a", ()), ("b", ())):
        fresh_domain()  # a run must not see the previous one's endpoints while their leases last
        summary = fly(tmp_path / name, *args, *extra)
        runs[name] = topic_digests(tmp_path / name / "bag")
        if name == "a":
            assert set(summary["node_exit_codes"]) == {
                "sim_node",
                "filter_node",
                "pid_node",
                "position_node",
                "trajectory_node",
            }
    assert "/command/trajectory" in runs["a"] and "/setpoint" in runs["a"]
    assert runs["isolated"] == runs["over_dds"] == runs["a"] == runs["b"]


def test_a_formation_flies_one_path_offset_by_each_place(tmp_path: Path) -> None:
    summary = fly(tmp_path / "pair", "--scenario", "circle", "--vehicles", "2", "--spacing", "3", "--duration", "9")
    bag = tmp_path / "pair" / "bag"
    t0, p0 = positions(bag, "/quad0/odom")
    t1, p1 = positions(bag, "/quad1/odom")
    assert np.array_equal(t0, t1)
    offset = p1 - p0  # the same path, 3 m along +x (the line formation)
    assert np.abs(offset - np.array([3.0, 0.0, 0.0])).max() < 0.02
    for ns in ("quad0", "quad1"):
        assert summary["vehicles"][ns]["position_rms_error_m"] < 0.05


def test_two_vehicles_sent_to_one_point_touch_and_that_is_an_event(tmp_path: Path) -> None:
    a, b = tmp_path / "a.txt", tmp_path / "b.txt"
    a.write_text("1 0 0 1.5 0\n6 1 0 1.5 0\n")
    b.write_text("1 2 0 1.5 0\n6 1 0 1.5 0\n")
    out = tmp_path / "crossing"
    command = [QUADSIM, "fly", "--out", str(out), "--quiet", "--no-plot", "--waypoints", str(a), str(b)]
    proc = subprocess.run(
        [*command, "--vehicles", "2"], capture_output=True, text=True, timeout=900, env=dict(os.environ)
    )
    assert proc.returncode == 4, proc.stdout + proc.stderr  # a vehicle event ends the run
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "collision"
    (event,) = summary["events"]
    assert event["name"] == "collision" and 1.0 < event["stamp"] < 7.0
    assert "quad0" in event["message"] and "quad1" in event["message"]
