"""fly --position-source: the graph it builds (fusion_node, the estimator, the loops reading
estimate/odom), without starting it; and every bad combination is one line."""

from __future__ import annotations

from pathlib import Path

import pytest

from quad_tools.cli.main import build_parser
from quad_tools.errors import CliError
from quad_tools.flight.flight import FlightPlan
from quad_tools.flight.graph import node_command
from quad_tools.flight.options import plan_from_args


def plan(tmp_path: Path, *argv: str) -> FlightPlan:
    args = build_parser().parse_args(["fly", "--out", str(tmp_path / "run"), *argv])
    return plan_from_args(args)


def test_the_ground_truth_is_the_default(tmp_path: Path) -> None:
    p = plan(tmp_path, "--scenario", "hold")
    assert [s.name for s in p.specs] == ["sim_node", "filter_node", "pid_node", "position_node", "trajectory_node"]


def test_mocap_closes_both_loops_on_the_fused_estimate(tmp_path: Path) -> None:
    p = plan(tmp_path, "--scenario", "hold", "--position-source", "mocap", "--seed", "4")
    specs = {s.name: s for s in p.specs}
    assert list(specs) == [
        "sim_node", "filter_node", "fusion_node", "pid_node", "position_node", "trajectory_node", "mocap_node",
    ]  # fmt: skip
    assert specs["sim_node"].parameters["wait_for_subscribers"] == 3  # mocap, the monitor, the recorder
    assert specs["filter_node"].parameters["acceleration_compensation"] == "none"  # odom would be the truth
    fusion = specs["fusion_node"].parameters
    assert fusion["estimate_topic"] == "mocap/pose" and fusion["camera_rate"] == 30.0
    assert fusion["initial_position"] == [0.0, 0.0, 1.5] and fusion["wait_for_estimate"] is True
    position = specs["position_node"].parameters
    assert (position["state_topic"], position["state_type"]) == ("estimate/odom", "odometry")
    assert "odom:=estimate/odom" in node_command(specs["pid_node"])  # its altitude loop too
    assert specs["mocap_node"].parameters["seed"] == 4


def test_fiducial_waits_on_the_cameras_frames(tmp_path: Path) -> None:
    p = plan(
        tmp_path, "--scenario", "hold", "--position-source", "fiducial", "--sensors", "camera", "--world", "fiducials"
    )
    specs = {s.name: s for s in p.specs}
    assert specs["fusion_node"].parameters["estimate_topic"] == "fiducial/pose"
    assert specs["fusion_node"].parameters["camera_rate"] == 30.0
    assert specs["fiducial_node"].parameters["world"] == "fiducials"
    assert specs["sim_node"].parameters["wait_for_subscribers"] == 2  # no node of the chain reads the truth


def test_a_setpoint_flight_has_no_position_loop_to_close(tmp_path: Path) -> None:
    with pytest.raises(CliError, match="--position-source: 'paper' flies setpoints"):
        plan(tmp_path, "--position-source", "mocap")


def test_your_own_estimator_is_a_topic(tmp_path: Path) -> None:
    p = plan(tmp_path, "--scenario", "hold", "--position-source", "vo/pose", "--sensors", "camera")
    specs = {s.name: s for s in p.specs}
    assert specs["fusion_node"].parameters["estimate_topic"] == "vo/pose"
    assert "vo_node" not in specs and "fiducial_node" not in specs  # you start it


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--position-source", "fiducial"], "a vision estimate needs a camera, and the sensor suite 'ideal' has none"),
        (["--position-source", "fiducial", "--sensors", "camera"], "the world 'empty' has no AprilTags"),
        (["--position-source", "mocap", "--filter-compensation", "odom"], "--filter-compensation odom takes"),
    ],
)
def test_bad_combinations(tmp_path: Path, argv: list[str], match: str) -> None:
    with pytest.raises(CliError, match=match):
        plan(tmp_path, "--scenario", "hold", *argv)


@pytest.mark.parametrize(("workers", "delay"), [(None, 0), ("1", 16), ("2", 33)])
def test_fusion_waits_for_a_frame_as_late_as_the_simulator_publishes_it(
    tmp_path: Path, workers: str | None, delay: int
) -> None:
    """The render workers publish frame k a fixed number of steps after its own (frame_steps.publication_delay);
    fusion_node must not hold a step for an estimate of a frame not yet out."""
    extra = () if workers is None else ("--camera-workers", workers)
    p = plan(
        tmp_path,
        *("--scenario", "hold", "--position-source", "fiducial", "--sensors", "camera", "--world", "fiducials"),
        *extra,
    )
    specs = {s.name: s for s in p.specs}
    assert specs["fusion_node"].parameters["frame_delay_steps"] == delay
    assert specs["sim_node"].parameters["camera_workers"] == (0 if workers is None else int(workers))


def test_without_a_camera_no_frame_is_late(tmp_path: Path) -> None:
    p = plan(tmp_path, "--scenario", "hold", "--position-source", "mocap")
    assert {s.name: s for s in p.specs}["fusion_node"].parameters["frame_delay_steps"] == 0
