"""The sweep SPEC: its points, the fly arguments of each, and one clear line for every mistake."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from quad_controller.position_gains import PARAMETER_NAMES
from quad_tools.campaign.spec import CAMPAIGN_NAMES, GAIN_NAMES, POSITION_NAMES, load_sweep, sweep_from_mapping
from quad_tools.cli.sweep import check_flight, fly_option_names
from quad_tools.errors import CliError

FLY = fly_option_names()
BASE: dict[str, Any] = {"scenario": "paper", "grid": {"roll.kp": [20, 25, 30], "roll.kd": [4, 6]}}


def sweep(**changes: Any) -> Any:
    return sweep_from_mapping(BASE | changes, source="spec.yaml", fly_options=FLY)


def test_the_grid_times_the_seeds_in_a_fixed_order() -> None:
    points = sweep(seeds=[0, 1, 2]).points()
    assert len(points) == 3 * 2 * 3
    assert [p.index for p in points] == list(range(18))
    assert points[0].gains == {"roll.kp": 20.0, "roll.kd": 4.0} and points[0].seed == 0
    assert points[1].seed == 1 and points[3].gains == {"roll.kp": 20.0, "roll.kd": 6.0}
    assert len({p.name for p in points}) == 18  # one directory each
    assert points[5].name == "0005_roll.kp=20_roll.kd=6_seed=2"


def test_each_flight_is_a_quiet_lockstep_fly_with_the_spec_options() -> None:
    s = sweep(duration=2, fly={"sensors": "adis16448", "attitude-source": "ground_truth"})
    argv = s.fly_argv(s.points()[0])
    assert argv[:6] == ["--scenario", "paper", "--seed", "0", "--quiet", "--no-plot"]
    assert ["--duration", "2"] == argv[6:8] and "--no-record" in argv
    assert argv[-4:] == ["--sensors", "adis16448", "--attitude-source", "ground_truth"]
    assert "--no-record" not in sweep(record=True).fly_argv(sweep().points()[0])


def test_a_file_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    path.write_text("scenario: hover\nduration: 1.5\ngrid:\n  altitude.kp: [10, 16]\nseeds: [3]\n")
    s = load_sweep(path, fly_options=FLY)
    assert (s.scenario, s.duration, dict(s.grid), list(s.seeds)) == ("hover", 1.5, {"altitude.kp": [10.0, 16.0]}, [3])


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"grd": {}}, r"unknown key 'grd'"),
        ({"grid": {}}, r"grid: expected gain names with lists of values"),
        ({"grid": {"roll.kq": [1]}}, r"grid: unknown gain 'roll.kq'"),
        (
            {"grid": {"position.kd": [1]}},
            r"grid: unknown gain 'position.kd' \(the pid_node's: .*; the position_node's: "
            r"position.kp, position.vel_kp, position.vel_ki, position.vel_kd, position.max_speed, position.max_tilt\)$",
        ),
        ({"grid": {"position.vel_integral_limit": [1]}}, r"grid: unknown gain 'position.vel_integral_limit'"),
        ({"grid": {"position.kp": [-0.5]}}, r"grid: position.kp: a gain is a finite number >= 0, got -0.5"),
        ({"grid": {"roll.kp": []}}, r"grid: roll.kp: expected a non-empty list"),
        ({"grid": {"roll.kp": [20, -1]}}, r"grid: roll.kp: a gain is a finite number >= 0, got -1"),
        ({"grid": {"roll.kp": [20, 20]}}, r"grid: roll.kp: a value appears twice"),
        ({"seeds": []}, r"seeds: expected a non-empty list"),
        ({"seeds": [0, -2]}, r"seeds: a seed is an integer >= 0, got -2"),
        ({"duration": 0}, r"duration: expected a number of seconds > 0"),
        ({"record": "yes"}, r"record: expected true or false"),
        ({"fly": {"sensor": "ideal"}}, r"fly: unknown option 'sensor'"),
        ({"fly": {"gains": "x.yaml"}}, r"fly: gains: not in a sweep \(the grid sets the gains\)"),
        ({"fly": {"realtime": 1.0}}, r"fly: realtime: not in a sweep"),
        ({"fly": {"position-gains": "x.yaml"}}, r"fly: position-gains: not in a sweep \(the grid sets the gains"),
        ({"fly": {"sensors": ["a", "b"]}}, r"fly: sensors: expected one value"),
    ],
)
def test_every_mistake_is_one_line_naming_the_key(changes: dict[str, Any], match: str) -> None:
    with pytest.raises(CliError, match=r"^spec\.yaml: " + match):
        sweep(**changes)


def test_a_missing_or_broken_file(tmp_path: Path) -> None:
    with pytest.raises(CliError, match="cannot read"):
        load_sweep(tmp_path / "none.yaml", fly_options=FLY)
    (tmp_path / "bad.yaml").write_text("grid: [\n")
    with pytest.raises(CliError, match=r"bad\.yaml: invalid YAML \(while parsing"):
        load_sweep(tmp_path / "bad.yaml", fly_options=FLY)


def test_the_gain_names_are_the_pid_nodes_live_parameters() -> None:
    assert len(GAIN_NAMES) == 12 and "altitude.ki" in GAIN_NAMES and "yaw.kd" in GAIN_NAMES


def test_the_grid_takes_the_position_nodes_live_gains_too() -> None:
    assert POSITION_NAMES == PARAMETER_NAMES and CAMPAIGN_NAMES == GAIN_NAMES + PARAMETER_NAMES
    s = sweep(scenario="circle", grid={"position.kp": [0.8, 0.95], "position.max_tilt": [20], "roll.kp": [25]})
    first = s.points()[0]
    assert first.gains == {"position.kp": 0.8, "position.max_tilt": 20.0, "roll.kp": 25.0}
    assert first.pid_gains == {"roll.kp": 25.0}
    assert first.position_gains == {"position.kp": 0.8, "position.max_tilt": 20.0}
    assert first.name == "0000_position.kp=0.8_position.max_tilt=20_roll.kp=25_seed=0"
    assert sweep().points()[0].position_gains == {}  # a pid grid: the position loop as position.yaml has it
    check_flight(s)  # values the loader takes, and the circle within the least max_tilt


@pytest.mark.parametrize(
    ("scenario", "grid", "match"),
    [
        ("paper", {"position.kp": [0.8]}, r"grid: position.kp: the position loop flies a mission, and 'paper' flies"),
        ("circle", {"position.max_tilt": [0, 25]}, r"grid: position.max_tilt must be in \(0, 90\) deg, got 0 deg"),
        (
            "circle",
            {"position.max_speed": [0.5, 3]},
            r"grid: position.max_speed 0.5: .*circle.yaml: .*above the position loop.s max_speed 0.5 m/s",
        ),
    ],
)
def test_position_gains_a_flight_could_not_fly_are_refused_before_any_flight(
    scenario: str, grid: dict[str, list[float]], match: str
) -> None:
    with pytest.raises(CliError, match=r"^spec\.yaml: " + match):
        check_flight(sweep(scenario=scenario, grid=grid))
