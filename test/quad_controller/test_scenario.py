import math
from pathlib import Path

import pytest
import yaml

from quad_controller.errors import ControllerError
from quad_controller.scenario import load_scenario, scenario_path
from quad_controller.trajectories import PeriodicCurve, WaypointSteps
from quad_controller.trajectory_spec import Tracking
from quad_msgs_bridge.errors import ConfigError
from quad_msgs_bridge.vehicle import VehicleParams

DEG = math.pi / 180.0


@pytest.fixture()
def good() -> dict:
    return yaml.safe_load(scenario_path("paper").read_text())


def write(tmp_path: Path, data: object) -> Path:
    path = tmp_path / "scn.yaml"
    path.write_text(yaml.safe_dump(data) if not isinstance(data, str) else data)
    return path


def test_paper(params: VehicleParams) -> None:
    s = load_scenario(scenario_path("paper"))
    assert s.name == "paper"
    assert s.initial_position == (0.0, 0.0, 1.0)
    assert s.initial_rotor_speed(params) == pytest.approx(411.64, abs=0.01)
    assert s.duration == 6.0
    for t, roll in (
        (0.0, 0.0),
        (0.999, 0.0),
        (1.0, 10.0),
        (1.499, 10.0),
        (1.5, -10.0),
        (1.999, -10.0),
        (2.0, 0.0),
        (9.0, 0.0),
    ):
        sp = s.setpoint_at(t)
        assert sp.roll == pytest.approx(roll * DEG), t
        assert (sp.z, sp.pitch, sp.yaw) == (1.5, 0.0, 0.0)


def test_takeoff(params: VehicleParams) -> None:
    s = load_scenario(scenario_path("takeoff"))
    assert s.initial_position[2] == 0.0
    assert s.initial_rotor_speed(params) == pytest.approx(params.min_speed)
    assert s.setpoint_at(0.0).z == 1.0
    assert s.duration == 6.0


def test_numeric_rotor_speed(tmp_path: Path, good: dict, params: VehicleParams) -> None:
    good["initial_state"]["rotor_speed"] = {"value": 3900.0, "unit": "RPM"}
    s = load_scenario(write(tmp_path, good))
    assert s.initial_rotor_speed(params) == pytest.approx(3900.0 * 2 * math.pi / 60)
    good["initial_state"]["rotor_speed"] = {"value": 9000.0, "unit": "RPM"}
    s = load_scenario(write(tmp_path, good))
    with pytest.raises(ConfigError, match=r"scn\.yaml: initial_state\.rotor_speed 942\.5 rad/s is outside"):
        s.initial_rotor_speed(params)


def seg(t: float, v: float, unit: str = "deg") -> dict:
    return {"from": {"value": t, "unit": "s"}, "value": {"value": v, "unit": unit}}


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda d: d.update(speed=1), r"scn\.yaml: unknown key 'speed' \(allowed: name, initial_state"),
        (lambda d: d["setpoints"].pop("yaw"), r"scn\.yaml: setpoints: missing key 'yaw'"),
        (lambda d: d["setpoints"].update(thrust=[]), r"setpoints: unknown key 'thrust'"),
        (
            lambda d: d["setpoints"].update(roll=[seg(0, 0), seg(1.0, 10), seg(1.0, -10)]),
            r"setpoints\.roll\[2\]\.from: times must strictly increase, got 1\.0 s after 1\.0 s",
        ),
        (
            lambda d: d["setpoints"].update(roll=[seg(0.5, 0)]),
            r"setpoints\.roll\[0\]\.from: the first segment must start at 0 s",
        ),
        (
            lambda d: d["setpoints"].update(altitude=[seg(0, 1.5, "deg")]),
            r"setpoints\.altitude\[0\]\.value: unit 'deg' is not a length unit",
        ),
        (lambda d: d["setpoints"].update(pitch=[]), r"setpoints\.pitch: expected a non-empty list"),
        (
            lambda d: d["setpoints"]["roll"][1].update(at=1),
            r"setpoints\.roll\[1\]: unknown key 'at' \(allowed: from, value\)",
        ),
        (lambda d: d["initial_state"].update(rotor_speed="fast"), r"initial_state\.rotor_speed: expected hover, idle"),
        (
            lambda d: d["initial_state"].update(position={"value": [0, 0], "unit": "m"}),
            r"initial_state\.position: expected three lengths",
        ),
        (
            lambda d: d["initial_state"].update(position={"value": [0, 0, -1], "unit": "m"}),
            r"initial_state\.position: z must be >= 0",
        ),
        (lambda d: d.update(duration={"value": 0, "unit": "s"}), r"scn\.yaml: duration: must be > 0 s"),
        (lambda d: d.update(duration={"value": 6, "unit": "min"}), r"duration: unit 'min' is not a time unit"),
        (lambda d: d.update(name=""), r"scn\.yaml: name: expected a non-empty string"),
    ],
)
def test_bad_files(tmp_path: Path, good: dict, mutate, message: str) -> None:
    mutate(good)
    with pytest.raises(ConfigError, match=message):
        load_scenario(write(tmp_path, good))


def test_invalid_yaml_and_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"scn\.yaml: invalid YAML"):
        load_scenario(write(tmp_path, "a: {b\n"))
    with pytest.raises(ConfigError, match=r"scn\.yaml: expected a mapping"):
        load_scenario(write(tmp_path, "[1, 2]\n"))
    with pytest.raises(ConfigError, match=r"nope\.yaml: cannot read scenario file"):
        load_scenario(tmp_path / "nope.yaml")
    with pytest.raises(ConfigError, match=r"no scenario named 'nope'"):
        scenario_path("nope")


@pytest.mark.parametrize("t", [-0.1, math.nan])
def test_bad_time(t: float) -> None:
    with pytest.raises(ControllerError, match="scenario time must be a finite number >= 0"):
        load_scenario(scenario_path("paper")).setpoint_at(t)


def test_end_on_defaults_to_crash_flip_and_collision() -> None:
    assert load_scenario(scenario_path("paper")).end_on == ("crash", "flip", "collision")


@pytest.mark.parametrize(("value", "expected"), [([], ()), (["flip"], ("flip",)), (["crash", "crash"], ("crash",))])
def test_end_on_is_read(tmp_path: Path, good: dict, value: list[str], expected: tuple[str, ...]) -> None:
    assert load_scenario(write(tmp_path, {**good, "end_on": value})).end_on == expected


@pytest.mark.parametrize(
    ("value", "match"),
    [
        (["crash", "landing"], r"scn.yaml: end_on: unknown event 'landing' \(allowed: crash, flip, collision\)"),
        ("crash", r"scn.yaml: end_on: expected a list of event names, e.g. \[crash, flip\], got 'crash'"),
        ([1], r"scn.yaml: end_on: expected a list of event names"),
    ],
)
def test_a_bad_end_on_names_the_key(tmp_path: Path, good: dict, value: object, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        load_scenario(write(tmp_path, {**good, "end_on": value}))


@pytest.mark.parametrize("name", ["paper", "takeoff", "hover"])
def test_held_over_is_where_setpoint_at_stays_the_same(name: str) -> None:
    scenario = load_scenario(scenario_path(name))
    starts = sorted(
        {seg.start for ch in (scenario.altitude, scenario.roll, scenario.pitch, scenario.yaw) for seg in ch}
    )
    for t in [0.0, 0.3, 0.999, 1.0, 1.25, 1.5, 2.0, 3.7, 10.0, 100.0]:
        start, end = scenario.held_over(t)
        assert start <= t < end
        assert start in starts  # it starts where some channel's segment starts
        assert end == math.inf or end in starts
        for u in (start, (start + min(end, start + 50.0)) / 2, min(end, start + 50.0) - 1e-9):
            assert scenario.setpoint_at(u) == scenario.setpoint_at(t), (t, u)
        # Nothing starts strictly inside the window.
        assert not [s for s in starts if start < s < end]


# -- mission scenarios (a trajectory instead of setpoints) --------------------------------------


def test_the_bundled_missions_load(params: VehicleParams) -> None:
    circle = load_scenario(scenario_path("circle"))
    assert circle.is_mission and isinstance(circle.reference, PeriodicCurve)
    assert (circle.initial_position, circle.duration) == ((1.0, 0.0, 1.5), 20.0)
    assert circle.initial_rotor_speed(params) == params.hover_speed
    # It starts where the vehicle does, on the circle, at rest.
    start = circle.reference.at(0.0)
    assert start.position == pytest.approx(circle.initial_position) and start.velocity == (0.0, 0.0, 0.0)
    assert circle.tracking == Tracking(
        settle_time=pytest.approx(2 * math.pi + 1.0), settling_radius=0.1, settled_for=3.0
    )
    assert (circle.altitude, circle.roll, circle.pitch, circle.yaw) == ((), (), (), ())
    eight = load_scenario(scenario_path("figure8"))
    assert isinstance(eight.reference, PeriodicCurve) and eight.duration == 25.0
    assert eight.reference.at(0.0).position == pytest.approx(eight.initial_position)
    # Waypoint missions last as long as their waits (no duration key).
    square = load_scenario(scenario_path("square"))
    assert isinstance(square.reference, WaypointSteps) and square.duration == 34.0
    assert square.reference.at(0.0).position == square.initial_position
    assert square.tracking == Tracking(settle_time=0.0, settling_radius=0.1, settled_for=3.0)
    hold = load_scenario(scenario_path("hold"))
    assert hold.duration == 12.0 and hold.tracking is not None and hold.tracking.settle_time == 2.0
    assert hold.reference is not None and hold.reference.at(11.0).position == hold.initial_position


def test_a_setpoint_scenario_is_not_a_mission() -> None:
    paper = load_scenario(scenario_path("paper"))
    assert not paper.is_mission and paper.reference is None and paper.tracking is None


def test_a_mission_has_no_setpoints() -> None:
    circle = load_scenario(scenario_path("circle"))
    with pytest.raises(ControllerError, match=r"^circle: a mission scenario has a trajectory, not setpoints$"):
        circle.setpoint_at(1.0)


@pytest.fixture()
def mission() -> dict:
    return yaml.safe_load(scenario_path("circle").read_text())


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (
            lambda d: d.update(setpoints={}),
            r"scn\.yaml: unknown key 'setpoints' \(allowed: name, initial_state, duration, trajectory, tracking\)",
        ),
        (lambda d: d.pop("initial_state"), r"scn\.yaml: missing key 'initial_state'"),
        (lambda d: d.update(name=3), r"scn\.yaml: name: expected a non-empty string"),
        (lambda d: d.update(duration={"value": -1.0, "unit": "s"}), r"scn\.yaml: duration: must be > 0 s"),
        (lambda d: d.update(trajectory=None), r"scn\.yaml: trajectory: expected a mapping with a type"),
        (lambda d: d.update(tracking={"settle_time": 1}), r"scn\.yaml: tracking\.settle_time: expected a mapping"),
        (lambda d: d.update(end_on=["landing"]), r"scn\.yaml: end_on: unknown event 'landing'"),
    ],
)
def test_a_bad_mission_file_names_the_key(tmp_path: Path, mission: dict, mutate, message: str) -> None:
    mutate(mission)
    with pytest.raises(ConfigError, match=message):
        load_scenario(write(tmp_path, mission))


def test_a_setpoint_scenario_takes_no_tracking_section(tmp_path: Path, good: dict) -> None:
    good["tracking"] = {"settle_time": {"value": 1.0, "unit": "s"}}
    with pytest.raises(
        ConfigError, match=r"scn\.yaml: unknown key 'tracking' \(allowed: name, initial_state, duration, setpoints\)"
    ):
        load_scenario(write(tmp_path, good))


def test_a_mission_keeps_its_end_on(tmp_path: Path, mission: dict) -> None:
    assert load_scenario(write(tmp_path, {**mission, "end_on": ["crash"]})).end_on == ("crash",)
