"""The mission options of `quadsim fly` and the graph they build, without starting it; each bad input is one line."""

from __future__ import annotations

from pathlib import Path

import pytest

from quad_msgs_bridge.paths import resolve
from quad_tools.cli.main import build_parser
from quad_tools.errors import CliError
from quad_tools.flight.flight import FlightPlan
from quad_tools.flight.options import plan_from_args


def plan(tmp_path: Path, *argv: str) -> FlightPlan:
    args = build_parser().parse_args(["fly", "--out", str(tmp_path / "run"), *argv])
    return plan_from_args(args)


def keys(p: FlightPlan) -> list[str]:
    return [s.key for s in p.specs]


def test_a_trajectory_scenario_flies_the_position_loop_instead_of_setpoints(tmp_path: Path) -> None:
    p = plan(tmp_path, "--scenario", "circle")
    assert keys(p) == ["sim_node", "filter_node", "pid_node", "position_node", "trajectory_node"]
    sim, filt, _, position, reference = (s.parameters for s in p.specs)
    assert sim["initial_position"] == [1.0, 0.0, 1.5]  # at rest on the circle's start
    assert sim["wait_for_subscribers"] == 5  # pid, position, filter (compensating), monitor, recorder
    assert filt["acceleration_compensation"] == "odom"
    assert position["wait_for_reference"] is True
    assert reference["scenario"] == str(resolve("scenarios", "circle"))
    assert p.duration == 20.0 and p.tracking is not None and p.tracking.settle_time == pytest.approx(7.2832, abs=1e-4)


def test_the_papers_test_is_unchanged(tmp_path: Path) -> None:
    p = plan(tmp_path)
    assert keys(p) == ["sim_node", "filter_node", "pid_node", "setpoint_node"]
    assert p.specs[0].parameters["wait_for_subscribers"] == 3
    assert "acceleration_compensation" not in p.specs[1].parameters
    assert p.tracking is None


def test_the_filter_compensation_can_be_turned_off(tmp_path: Path) -> None:
    p = plan(tmp_path, "--scenario", "circle", "--filter-compensation", "none", "--no-record")
    assert p.specs[1].parameters["acceleration_compensation"] == "none"
    assert p.specs[0].parameters["wait_for_subscribers"] == 3  # pid, position, monitor


def test_waypoints_start_hovering_at_the_first_and_last_their_wait_times(tmp_path: Path) -> None:
    p = plan(tmp_path, "--waypoints", "square")
    sim = p.specs[0].parameters
    assert sim["initial_position"] == [1.0, 1.0, 1.5] and p.duration == 34.0
    assert p.specs[-1].parameters["waypoints"] == str(resolve("waypoints", "square", suffix=".txt"))
    assert plan(tmp_path, "--waypoints", "square", "--duration", "5").duration == 5.0
    # A scenario gives the initial state; the waypoints still give the reference and the duration.
    p = plan(tmp_path, "--waypoints", "square", "--scenario", "hover")
    assert p.specs[0].parameters["initial_position"] == [0.0, 0.0, 1.0] and p.duration == 34.0


def test_smoothing_passes_its_speed_and_needs_waypoints(tmp_path: Path) -> None:
    p = plan(tmp_path, "--waypoints", "square", "--smooth", "0.8")
    assert p.specs[-1].parameters["smooth_speed"] == 0.8
    with pytest.raises(CliError, match="--smooth is for --waypoints"):
        plan(tmp_path, "--scenario", "circle", "--smooth", "1")


def test_a_formation_offsets_one_path_and_per_vehicle_files_start_each_vehicle_at_its_own(tmp_path: Path) -> None:
    p = plan(tmp_path, "--scenario", "circle", "--vehicles", "3", "--spacing", "2")
    offsets = [s.parameters["offset"] for s in p.specs if s.name == "trajectory_node"]
    assert offsets == [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [4.0, 0.0, 0.0]]
    a, b = tmp_path / "a.txt", tmp_path / "b.txt"
    a.write_text("5 0 0 1 0\n")
    b.write_text("5 3 2 1.2 90\n")
    p = plan(tmp_path, "--waypoints", str(a), str(b), "--vehicles", "2")
    assert p.specs[0].parameters["initial_positions"] == [0.0, 0.0, 1.0, 3.0, 2.0, 1.2]
    files = [s.parameters["waypoints"] for s in p.specs if s.name == "trajectory_node"]
    assert files == [str(a), str(b)]
    assert all("offset" not in s.parameters for s in p.specs if s.name == "trajectory_node")
    with pytest.raises(CliError, match=r"--waypoints: 2 files for 3 vehicles"):
        plan(tmp_path, "--waypoints", str(a), str(b), "--vehicles", "3")


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("2 0 0\n", r"wp\.txt:1: expected 5 numbers \(wait_time\[s\] x\[m\] y\[m\] z\[m\] yaw\[deg\]\), got 3"),
        ("2 0 0 1 0\n3 1 x 1 0\n", r"wp\.txt:2: y\[m\] is not a number: 'x'"),
        ("2 0 0 nan 0\n", r"wp\.txt:1: z\[m\] must be a finite number, got nan"),
        ("2 0 0 1 0\n0 1 0 1 0\n", r"wp\.txt:2: wait_time must be > 0 s, got 0"),
        ("2 0 0 -0.5 0\n", r"wp\.txt:1: z = -0.5 m is below the ground \(z = 0\)"),
        ("# nothing\n", r"wp\.txt: no waypoints"),
    ],
)
def test_a_bad_waypoint_file_is_one_line_naming_the_file_and_line(tmp_path: Path, text: str, match: str) -> None:
    bad = tmp_path / "wp.txt"
    bad.write_text(text)
    with pytest.raises(CliError, match=match) as caught:
        plan(tmp_path, "--waypoints", str(bad))
    assert "\n" not in str(caught.value)
    assert not (tmp_path / "run").exists()  # refused before anything started


def test_a_reference_beyond_the_vehicles_limits_is_refused_before_anything_starts(tmp_path: Path) -> None:
    text = resolve("scenarios", "circle").read_text()
    fast = tmp_path / "fast.yaml"
    fast.write_text(text.replace("speed: {value: 1.0, unit: m/s}", "speed: {value: 2.9, unit: m/s}"))
    # 2.9 m/s on a 1 m radius is 8.4 m/s^2 sideways: 40 deg of tilt, above max_tilt 25 deg.
    with pytest.raises(CliError, match=r"fast\.yaml: the reference needs up to 40\.\d deg of tilt, above the "):
        plan(tmp_path, "--scenario", str(fast))
    faster = tmp_path / "faster.yaml"
    faster.write_text(text.replace("speed: {value: 1.0, unit: m/s}", "speed: {value: 3.5, unit: m/s}"))
    with pytest.raises(CliError, match=r"moves at up to 3\.50 m/s, above the position loop's max_speed 3 m/s \(at t"):
        plan(tmp_path, "--scenario", str(faster))
    assert not (tmp_path / "run").exists()


def test_an_unknown_trajectory_type_names_the_key(tmp_path: Path) -> None:
    bad = tmp_path / "spiral.yaml"
    bad.write_text(resolve("scenarios", "circle").read_text().replace("type: circle", "type: spiral"))
    with pytest.raises(CliError, match=r"spiral\.yaml: trajectory\.type: unknown trajectory type 'spiral' "):
        plan(tmp_path, "--scenario", str(bad))


def test_position_gains_reach_both_mission_nodes_and_are_refused_for_setpoints(tmp_path: Path) -> None:
    gains = tmp_path / "pos.yaml"
    gains.write_text(resolve("controller", "position").read_text().replace("kp: {value: 0.95", "kp: {value: 0.8"))
    p = plan(tmp_path, "--scenario", "circle", "--position-gains", str(gains))
    files = {s.parameters["position_gains_file"] for s in p.specs if s.name in ("position_node", "trajectory_node")}
    assert files == {str(gains.resolve())}
    with pytest.raises(CliError, match="--position-gains: 'paper' flies setpoints"):
        plan(tmp_path, "--position-gains", str(gains))
    bad = tmp_path / "bad.yaml"
    bad.write_text(gains.read_text().replace("vel_kp: {value: 1.8, unit: 1/s}", "vel_kp: {value: 1.8, unit: m}"))
    with pytest.raises(CliError, match=r"bad\.yaml: position\.vel_kp: unit 'm' not allowed here"):
        plan(tmp_path, "--scenario", "circle", "--position-gains", str(bad))
