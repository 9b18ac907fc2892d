"""The sweep SPEC: its points, the fly arguments of each, and one clear line for every mistake."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from quad_controller.position_gains import PARAMETER_NAMES
from quad_tools.campaign.spec import CAMPAIGN_NAMES, GAIN_NAMES, POSITION_NAMES, load_sweep, sweep_from_mapping
from quad_tools.cli.sweep import check_flight, fly_option_names
from quad_tools.errors import CliError
from quad_tools.trajectory.align import Alignment
from quad_tools.trajectory.scoring import Frame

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
            r"position.kp, position.vel_kp, position.vel_ki, position.vel_kd, position.max_speed, position.max_tilt; "
            r"the camera's: camera.width, camera.colour_noise, camera.depth_noise\)$",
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


CAMERA_SWEEP: dict[str, Any] = {
    "scenario": "circle",
    "fly": {"sensors": "camera", "position-source": "vo"},
    "grid": {"camera.width": [160, 320], "camera.colour_noise": [0, 4]},
}


def test_the_grid_sweeps_the_camera_of_the_suite() -> None:
    s = sweep(**CAMERA_SWEEP, seeds=[0, 1])
    points = s.points()
    assert len(points) == 8
    first = points[0]
    assert first.camera == {"camera.width": 160.0, "camera.colour_noise": 0.0}
    assert first.pid_gains == {} and first.position_gains == {}  # Table II and position.yaml
    assert first.name == "0000_camera.width=160_camera.colour_noise=0_seed=0"
    assert sweep(scenario="hover", grid={"camera.depth_noise": [0.001]}).points()[0].camera == {
        "camera.depth_noise": 0.001
    }
    check_flight(s)  # 160x120 and 320x240 from camera.yaml's 320x240


def test_eval_takes_a_topic_a_mapping_or_a_list() -> None:
    assert [(e.estimate, e.align, e.frame) for e in sweep(eval="/vo/odom").eval] == [
        ("vo/odom", Alignment.NONE, Frame.BODY)
    ]
    both = sweep(eval=[{"estimate": "vo/odom", "align": "se3"}, "estimate/odom"]).eval
    assert [(e.estimate, e.align) for e in both] == [("vo/odom", Alignment.SE3), ("estimate/odom", Alignment.NONE)]
    assert sweep(eval={"estimate": "fiducial/pose", "frame": "camera"}).eval[0].frame is Frame.CAMERA
    assert sweep().eval == ()


def test_a_scored_flight_keeps_its_bag_until_it_is_scored() -> None:
    s = sweep(eval="vo/odom")
    assert "--no-record" not in s.fly_argv(s.points()[0]) and not s.record


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"grid": {"camera.rate": [15]}}, r"grid: unknown gain 'camera.rate' \(.*; the camera's: camera.width, "),
        (
            {"grid": {"camera.width": [160.5]}},
            r"grid: camera.width: a width is a whole number of pixels >= 1, got 160.5",
        ),
        ({"grid": {"camera.width": [0]}}, r"grid: camera.width: a width is a whole number of pixels >= 1, got 0"),
        ({"grid": {"camera.colour_noise": [-1]}}, r"grid: camera.colour_noise: a value is a finite number >= 0"),
        ({"eval": []}, r"eval: expected an estimate topic"),
        ({"eval": 3}, r"eval: expected a topic or \{estimate: TOPIC, ...\}, got 3"),
        ({"eval": {"topic": "vo/odom"}}, r"eval: unknown key 'topic' \(allowed: estimate, align, frame\)"),
        ({"eval": {"align": "se3"}}, r"eval: estimate: expected a topic, got None"),
        ({"eval": "/"}, r"eval: estimate: expected a topic"),
        ({"eval": {"estimate": "vo/odom", "align": "SE3"}}, r"eval: align: expected one of none, se3, sim3, posyaw"),
        (
            {"eval": {"estimate": "vo/odom", "frame": "world"}},
            r"eval: frame: expected one of body, camera, got 'world'",
        ),
        ({"eval": ["vo/odom", "/vo/odom"]}, r"eval: an estimate appears twice"),
    ],
)
def test_every_camera_or_eval_mistake_is_one_line(changes: dict[str, Any], match: str) -> None:
    with pytest.raises(CliError, match=r"^spec\.yaml: " + match):
        sweep(**changes)


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        (
            {"scenario": "hover", "grid": {"camera.width": [160]}},
            r"grid: camera.width: .*ideal.yaml: the grid sets camera.width, and this suite has no camera "
            r"\(set fly: \{sensors: camera\}\)$",
        ),
        (
            {**CAMERA_SWEEP, "grid": {"camera.width": [160, 150]}},
            r"grid: camera.width: camera.width 150: the suite's 320x240 image at that width is 112.5 pixels high",
        ),
        (
            {**CAMERA_SWEEP, "grid": {"camera.width": [9000]}},
            r"grid: camera.width: .*camera.width = 9000 pixels is out",
        ),
        (
            {**CAMERA_SWEEP, "grid": {"camera.colour_noise": [300]}},
            r"grid: camera.colour_noise: .*camera.colour_noise = 300 levels is out of range",
        ),
        (
            {**CAMERA_SWEEP, "fly": {"sensors": "camera"}, "eval": "vo/odom"},
            r"eval: vo/odom: no flight publishes it; rgbd_odometry_node runs in a flight that closes its loop on it "
            r"\(fly: \{position_source: vo\}\)",
        ),
        (
            {**CAMERA_SWEEP, "fly": {"sensors": "camera"}, "eval": "estimate/odom"},
            r"eval: estimate/odom: fusion_node runs in a flight that closes its loop on an estimate",
        ),
        (
            {**CAMERA_SWEEP, "fly": {**CAMERA_SWEEP["fly"], "vehicles": 2}, "eval": "vo/odom"},
            r"eval: scores a lone vehicle's estimate, and fly: sets vehicles 2",
        ),
    ],
)
def test_camera_values_and_estimates_no_flight_could_have_are_refused_before_any_flight(
    changes: dict[str, Any], match: str
) -> None:
    with pytest.raises(CliError, match=r"^spec\.yaml: " + match):
        check_flight(sweep(**changes))
