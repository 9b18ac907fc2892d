"""A scenario's trajectory: and tracking: sections (trajectory_spec.py): each type read into its reference, and
each mistake one ConfigError line naming the scenario file and the key."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from quad_controller.scenario import load_scenario, scenario_path
from quad_controller.trajectories import MinimumSnap, PeriodicCurve, SmoothedWaypoints, WaypointSteps
from quad_controller.trajectory_spec import Tracking, reference_from_mapping, tracking_from_mapping
from quad_msgs_bridge.errors import ConfigError
from quad_msgs_bridge.paths import resolve


def q(value: object, unit: str) -> dict:
    return {"value": value, "unit": unit}


CIRCLE = {
    "type": "circle",
    "center": q([1.0, -1.0], "m"),
    "radius": q(150.0, "cm"),
    "altitude": q(1.5, "m"),
    "speed": q(1.0, "m/s"),
    "direction": "clockwise",
    "ramp": q(2.0, "s"),
    "yaw": q(90.0, "deg"),
}
EIGHT = {
    "type": "figure8",
    "center": q([0.0, 0.0], "m"),
    "width": q(3.0, "m"),
    "altitude": q(1.5, "m"),
    "speed": q(1.0, "m/s"),
    "ramp": q(2.0, "s"),
}
MIN_SNAP = {
    "type": "min_snap",
    "waypoints": q([[0, 0, 1], [100, 100, 150], [200, 0, 100]], "cm"),
    "speed": q(0.5, "m/s"),
}


def scenario(trajectory: object, **extra: object) -> dict:
    data = {
        "name": "mission",
        "initial_state": {"position": q([1.0, 0.0, 1.5], "m"), "rotor_speed": "hover"},
        "duration": q(20.0, "s"),
        "trajectory": trajectory,
    }
    data.update(extra)
    return data


def write(tmp_path: Path, data: object, name: str = "scn.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_circle_section_is_its_circle() -> None:
    c = reference_from_mapping(CIRCLE, where="w", duration=20.0, base=None)
    assert isinstance(c, PeriodicCurve)
    # It goes round for as long as the flight lasts, not just the scenario's 20 s (fly --duration may be longer).
    assert (c.rate, c.ramp, c.duration, c.yaw) == (pytest.approx(-1.0 / 1.5), 2.0, math.inf, pytest.approx(math.pi / 2))
    assert c.at(25.0).velocity != (0.0, 0.0, 0.0)
    assert c.at(0.0).position == pytest.approx((2.5, -1.0, 1.5))  # centre + radius in x, in m from cm
    assert c.at(10.0).position[2] == 1.5
    assert math.dist(c.at(10.0).position[:2], (1.0, -1.0)) == pytest.approx(1.5)


def test_a_figure8_section_is_its_figure_eight() -> None:
    e = reference_from_mapping(EIGHT, where="w", duration=25.0, base=None)
    assert isinstance(e, PeriodicCurve) and e.duration == math.inf and e.yaw == 0.0
    assert e.at(0.0).position == (0.0, 0.0, 1.5)


def test_a_min_snap_section_passes_through_its_waypoints_and_lasts_at_least_its_path() -> None:
    m = reference_from_mapping(MIN_SNAP, where="w", duration=3.0, base=None)
    assert isinstance(m, MinimumSnap)
    # The pieces' straight lengths over 0.5 m/s.
    lengths = [math.dist((0, 0, 0.01), (1, 1, 1.5)), math.dist((1, 1, 1.5), (2, 0, 1))]
    assert m.path.times == pytest.approx((0.0, lengths[0] / 0.5, sum(lengths) / 0.5))
    assert m.duration == pytest.approx(sum(lengths) / 0.5)  # longer than the scenario's 3 s
    assert reference_from_mapping(MIN_SNAP, where="w", duration=60.0, base=None).duration == 60.0
    for t, point in zip(m.path.times, [(0, 0, 0.01), (1, 1, 1.5), (2, 0, 1)], strict=True):
        assert m.at(t).position == pytest.approx(point, abs=1e-9)


def test_a_waypoints_section_is_steps_or_smoothed(tmp_path: Path) -> None:
    steps = reference_from_mapping({"type": "waypoints", "file": "square"}, where="w", duration=None, base=None)
    assert isinstance(steps, WaypointSteps) and steps.duration == 34.0
    smooth = reference_from_mapping(
        {"type": "waypoints", "file": "square", "smooth_speed": q(0.5, "m/s")}, where="w", duration=None, base=None
    )
    assert isinstance(smooth, SmoothedWaypoints)
    assert smooth.duration == pytest.approx(2.0 + 4 * 2.0 / 0.5 + 8.0)
    same = reference_from_mapping(
        {"type": "waypoints", "file": "square", "smooth_speed": None}, where="w", duration=None, base=None
    )
    assert isinstance(same, WaypointSteps)


def test_a_waypoint_file_is_found_beside_the_scenario(tmp_path: Path) -> None:
    (tmp_path / "mine.txt").write_text("3 0 0 1 0\n4 1 0 1 90\n")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "deep.txt").write_text("5 2 2 2 0\n")
    mine = reference_from_mapping({"type": "waypoints", "file": "mine.txt"}, where="w", duration=None, base=tmp_path)
    assert mine.duration == 7.0 and mine.at(3.5).position == (1.0, 0.0, 1.0)
    deep = reference_from_mapping(
        {"type": "waypoints", "file": "sub/deep.txt"}, where="w", duration=None, base=tmp_path
    )
    assert deep.at(0.0).position == (2.0, 2.0, 2.0)
    # Through a scenario file, the base is the scenario's folder.
    s = load_scenario(write(tmp_path, scenario({"type": "waypoints", "file": "mine.txt"})))
    assert s.reference is not None and s.reference.duration == 7.0


@pytest.mark.parametrize(
    ("trajectory", "match"),
    [
        (
            {"type": "spiral"},
            r"trajectory\.type: unknown trajectory type 'spiral' \(allowed: circle, figure8, min_snap, ",
        ),
        ({"radius": 1}, r"trajectory: expected a mapping with a type \(circle, figure8, min_snap, waypoints\)"),
        ([1, 2], r"trajectory: expected a mapping with a type"),
        ({**CIRCLE, "height": q(1.0, "m")}, r"trajectory: unknown key 'height' \(allowed: center, radius, altitude"),
        ({k: v for k, v in CIRCLE.items() if k != "radius"}, r"trajectory: missing key 'radius'"),
        ({k: v for k, v in EIGHT.items() if k != "width"}, r"trajectory: missing key 'width'"),
        ({**EIGHT, "radius": q(1.0, "m")}, r"trajectory: unknown key 'radius' \(allowed: center, width, altitude"),
        (
            {**CIRCLE, "direction": "ccw"},
            r"trajectory\.direction: expected one of counter_clockwise, clockwise, got 'ccw'",
        ),
        ({**CIRCLE, "radius": q(0.0, "m")}, r"trajectory\.radius: must be > 0, got 0"),
        ({**CIRCLE, "radius": q(-1.0, "m")}, r"trajectory\.radius: must be > 0, got -1"),
        ({**CIRCLE, "radius": q(1.0, "s")}, r"trajectory\.radius: unit 's' is not a length unit"),
        ({**CIRCLE, "radius": q([1.0, 2.0], "m")}, r"trajectory\.radius: expected a single number"),
        ({**EIGHT, "width": q(0.0, "m")}, r"trajectory\.width: must be > 0, got 0"),
        ({**CIRCLE, "altitude": q(-0.5, "m")}, r"trajectory\.altitude: -0\.5 m is below the ground \(z = 0\)"),
        ({**EIGHT, "altitude": q(-1.0, "cm")}, r"trajectory\.altitude: -0\.01 m is below the ground"),
        ({**CIRCLE, "speed": q(0.0, "m/s")}, r"trajectory\.speed: must be > 0, got 0"),
        ({**CIRCLE, "ramp": q(-1.0, "s")}, r"trajectory\.ramp: must be >= 0, got -1"),
        ({**CIRCLE, "center": q([0.0, 0.0, 1.0], "m")}, r"trajectory\.center: expected 2 lengths"),
        ({**CIRCLE, "yaw": q(90.0, "m")}, r"trajectory\.yaw: unit 'm' is not a angle unit"),
        ({**MIN_SNAP, "speed": q(-1.0, "m/s")}, r"trajectory\.speed: must be > 0, got -1"),
        (
            {**MIN_SNAP, "waypoints": q([[0, 0, 1], [1, 0, -0.5]], "m")},
            r"trajectory\.waypoints\[1\]: z = -0\.5 m is below the ground \(z = 0\)",
        ),
        ({**MIN_SNAP, "waypoints": q([[0, 0, 1]], "m")}, r"trajectory\.waypoints: expected at least two points"),
        ({**MIN_SNAP, "waypoints": q([[0, 0, 1], [1, 0]], "m")}, r"trajectory\.waypoints\[1\]: expected \[x, y, z\]"),
        (
            {**MIN_SNAP, "waypoints": q([[0, 0, 1], [1, 0, math.nan]], "m")},
            r"trajectory\.waypoints\[1\]: expected finite numbers",
        ),
        (
            {**MIN_SNAP, "waypoints": q([[0, 0, 1], [1, 0, 1]], "s")},
            r"trajectory\.waypoints: unit 's' is not a length unit",
        ),
        ({**MIN_SNAP, "waypoints": [[0, 0, 1], [1, 0, 1]]}, r"trajectory\.waypoints: expected \{value: \[\[x, y, z\]"),
        (
            {**MIN_SNAP, "waypoints": q([[0, 0, 1], [1, 0, 1], [1, 0, 1]], "m")},
            r"trajectory: two consecutive waypoints are the same point \(1\.0, 0\.0, 1\.0\)",
        ),
        ({"type": "waypoints", "file": ""}, r"trajectory\.file: expected a waypoint file's name or path, got ''"),
        ({"type": "waypoints", "file": 3}, r"trajectory\.file: expected a waypoint file's name or path, got 3"),
        (
            {"type": "waypoints", "file": "nope"},
            r"trajectory\.file: no waypoint named 'nope' \(available: hold, pad, square\)",
        ),
        ({"type": "waypoints", "file": "gone.txt"}, r"trajectory\.file: \S*gone\.txt: no such waypoint file"),
        (
            {"type": "waypoints", "file": "square", "smooth_speed": q(0.0, "m/s")},
            r"trajectory\.smooth_speed: must be > 0, got 0",
        ),
        ({"type": "waypoints", "file": "square", "speed": q(1.0, "m/s")}, r"trajectory: unknown key 'speed'"),
    ],
)
def test_each_mistake_is_one_line_naming_the_scenario_and_the_key(
    tmp_path: Path, trajectory: object, match: str
) -> None:
    path = write(tmp_path, scenario(trajectory))
    with pytest.raises(ConfigError, match=match) as info:
        load_scenario(path)
    assert str(info.value).startswith(f"{path}: trajectory")
    assert "\n" not in str(info.value)


def test_a_periodic_path_needs_the_scenario_s_duration(tmp_path: Path) -> None:
    data = scenario(CIRCLE)
    del data["duration"]
    path = write(tmp_path, data)
    with pytest.raises(ConfigError, match=rf"^{path}: trajectory: a circle needs the scenario's duration$"):
        load_scenario(path)


def test_a_bad_waypoint_file_named_by_a_scenario_names_its_own_line(tmp_path: Path) -> None:
    (tmp_path / "bad.txt").write_text("1 0 0 1 0\n1 0 0 -1 0\n")
    with pytest.raises(ConfigError, match=r"bad\.txt:2: z = -1 m is below the ground"):
        load_scenario(write(tmp_path, scenario({"type": "waypoints", "file": "bad.txt"})))


# -- tracking -----------------------------------------------------------------------------------


def test_tracking_defaults_follow_the_reference() -> None:
    circle = reference_from_mapping(CIRCLE, where="w", duration=20.0, base=None)
    t = tracking_from_mapping(None, where="w", reference=circle)
    assert t == Tracking(settle_time=pytest.approx(2 * math.pi * 1.5 + 1.0), settling_radius=0.1, settled_for=3.0)
    steps = reference_from_mapping({"type": "waypoints", "file": "square"}, where="w", duration=None, base=None)
    assert tracking_from_mapping(None, where="w", reference=steps) == Tracking(0.0, 0.1, 3.0)
    given = tracking_from_mapping(
        {"settle_time": q(500.0, "ms"), "settled_for": q(1.0, "s")}, where="w", reference=circle
    )
    assert given == Tracking(settle_time=0.5, settling_radius=0.1, settled_for=1.0)
    assert tracking_from_mapping({"settling_radius": q(5.0, "cm")}, where="w", reference=steps).settling_radius == 0.05


@pytest.mark.parametrize(
    ("tracking", "match"),
    [
        (
            {"settle": q(1.0, "s")},
            r"tracking: unknown key 'settle' \(allowed: settle_time, settling_radius, settled_for\)",
        ),
        ([1], r"tracking: expected a mapping with some of settle_time, settling_radius, settled_for"),
        ("soon", r"tracking: expected a mapping with some of"),
        ({"settle_time": q(-1.0, "s")}, r"tracking\.settle_time: must be >= 0, got -1"),
        ({"settled_for": q(-0.1, "s")}, r"tracking\.settled_for: must be >= 0, got -0\.1"),
        ({"settling_radius": q(0.0, "m")}, r"tracking\.settling_radius: must be > 0 m"),
        ({"settling_radius": q(-1.0, "m")}, r"tracking\.settling_radius: must be >= 0, got -1"),
        ({"settling_radius": q(0.1, "s")}, r"tracking\.settling_radius: unit 's' is not a length unit"),
        ({"settle_time": q(1.0, "m")}, r"tracking\.settle_time: unit 'm' is not a time unit"),
        ({"settle_time": 2.0}, r"tracking\.settle_time: expected a mapping \{value: \.\.\., unit: \.\.\.\}"),
    ],
)
def test_each_tracking_mistake_names_the_scenario_and_the_key(tmp_path: Path, tracking: object, match: str) -> None:
    path = write(tmp_path, scenario(CIRCLE, tracking=tracking))
    with pytest.raises(ConfigError, match=match) as info:
        load_scenario(path)
    assert str(info.value).startswith(f"{path}: tracking")


def test_the_bundled_waypoint_files_are_where_the_square_and_hold_say() -> None:
    for name in ("square", "hold"):
        data = yaml.safe_load(scenario_path(name).read_text())
        assert resolve("waypoints", data["trajectory"]["file"], suffix=".txt").is_file()
