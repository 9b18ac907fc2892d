"""A campaign flight's files and row, without flying: its gains files and fly arguments, its figures."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from synthetic_pose_bag import PoseBagSpec, write_pose_bag

from quad_controller.gains import default_gains_path, load_gains
from quad_controller.position_gains import load_position_gains
from quad_sim.sensors.sensor_config import load_sensors
from quad_tools.bag.bagfile import RUN_BAG
from quad_tools.campaign.flights import GAINS, POSITION_GAINS, gains_argv, score_flight, sensors_argv, summary_figures
from quad_tools.campaign.sensors import SENSORS
from quad_tools.campaign.spec import Point, Scoring, Sweep
from quad_tools.trajectory.align import Alignment
from quad_tools.trajectory.scoring import score


def test_a_point_with_position_gains_gets_both_files(tmp_path: Path) -> None:
    point = Point(0, {"position.kp": 0.8, "position.vel_kp": 2.2, "roll.kp": 30.0}, 0)
    argv = gains_argv(point, tmp_path)
    assert argv == ["--gains", str(tmp_path / GAINS), "--position-gains", str(tmp_path / POSITION_GAINS)]
    assert load_gains(tmp_path / GAINS).roll.kp == 30.0
    position = load_position_gains(tmp_path / POSITION_GAINS)
    assert (position.kp, position.vel_kp) == (0.8, 2.2)


def test_a_point_of_pid_gains_only_flies_as_before(tmp_path: Path) -> None:
    assert gains_argv(Point(0, {}, 0), tmp_path) == ["--gains", str(tmp_path / GAINS)]
    assert load_gains(tmp_path / GAINS) == load_gains(default_gains_path())  # Table II
    assert not (tmp_path / POSITION_GAINS).exists()


def test_the_row_has_every_scalar_and_each_roll_peak(tmp_path: Path) -> None:
    summary = {
        "status": "ok",
        "steps": 3001,
        "altitude_rise_time": None,
        "roll_segments": [{"peak_deg": 9.7}, {"peak_deg": -8.1}],
        "messages": {"odom": {"received": 3}},
        "tracking_from_s": None,
        "waypoint_settling_s": None,
    }
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    row = summary_figures(tmp_path / "summary.json")
    assert row == {"status": "ok", "steps": 3001, "altitude_rise_time": None, "tracking_from_s": None,
                   "roll_peak_1_deg": 9.7, "roll_peak_2_deg": -8.1}  # fmt: skip


def test_a_missions_row_has_its_tracking_and_each_waypoint_and_no_roll_peaks(tmp_path: Path) -> None:
    summary = {
        "status": "ok",
        "steps": 5001,
        "roll_segments": [{"peak_deg": 0.1 * i} for i in range(5000)],  # one per step: the position loop's
        "tracking_from_s": 7.28,
        "position_rms_error_m": 0.004,
        "position_max_error_m": 0.01,
        "altitude_max_error_m": 0.002,
        "path_length_m": 12.1,
        "reference_path_length_m": 12.0,
        "waypoints_settled": 1,
        "waypoint_settling_s": [None, 2.5, None],
        "waypoint_final_error_m": [0.0, 0.01, 0.3],
    }
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    row = summary_figures(tmp_path / "summary.json")
    tracking = ["tracking_from_s", "position_rms_error_m", "position_max_error_m", "altitude_max_error_m"]
    tracking += ["path_length_m", "reference_path_length_m", "waypoints_settled"]
    assert {k: row[k] for k in tracking} == {k: summary[k] for k in tracking}
    assert not any(k.startswith("roll_peak_") for k in row)
    # numbered as fly prints them: waypoint 0 is the start, not scored
    assert [row[f"waypoint_{i}_settling_s"] for i in range(3)] == [None, 2.5, None]
    assert [row[f"waypoint_{i}_final_error_m"] for i in range(3)] == [0.0, 0.01, 0.3]
    assert "messages" not in row and "waypoint_settling_s" not in row and "roll_segments" not in row


@pytest.mark.parametrize("waypoints", [None, []])
def test_a_flight_without_waypoints_has_no_waypoint_columns(tmp_path: Path, waypoints: list[float] | None) -> None:
    (tmp_path / "summary.json").write_text(json.dumps({"status": "ok", "waypoint_settling_s": waypoints}))
    assert summary_figures(tmp_path / "summary.json") == {"status": "ok"}


def test_a_missing_summary_is_a_status(tmp_path: Path) -> None:
    assert summary_figures(tmp_path / "summary.json") == {"status": "no_summary"}


def test_an_incomplete_flights_row_says_so_and_where(tmp_path: Path) -> None:
    summary = {
        "status": "incomplete",
        "steps": 3001,
        "missing": {"/odom": {"published": 3002, "recorded": 173}},
        "listener_missing": {"/clock": {"published": 3002, "received": 3001}},
    }
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    row = summary_figures(tmp_path / "summary.json")
    assert row["status"] == "incomplete"
    assert row["missing"] == "bag /odom 173 of 3002; listener /clock 3001 of 3002"
    (tmp_path / "summary.json").write_text(json.dumps({"status": "ok", "missing": {}, "listener_missing": {}}))
    assert "missing" not in summary_figures(tmp_path / "summary.json")


def test_outside_ray_a_flight_has_no_node_and_starts_no_cluster() -> None:
    from quad_tools.campaign import flights

    assert flights._node_id() == ""
    ray = sys.modules.get("ray")
    assert ray is None or not ray.is_initialized()  # asking used to start a local Ray (4.5 s, a dozen processes)


def scored_run(tmp_path: Path) -> Path:
    here = tmp_path / "0000_seed=0"
    write_pose_bag(here / RUN_BAG, PoseBagSpec(duration=4.0, yaw=0.3, offset=(0.2, 0.0, 0.0)))
    (here / "summary.json").write_text(json.dumps({"status": "ok", "steps": 2001}))
    return here


@pytest.mark.parametrize("record", [False, True])
def test_a_scored_flight_gets_quadsim_evals_numbers_as_columns(tmp_path: Path, record: bool) -> None:
    here = scored_run(tmp_path)
    reference = score(here / RUN_BAG, "/est", alignment=Alignment.SE3)[1].figures()
    s = Sweep("circle", None, {}, {"roll.kp": [25.0]}, record=record, eval=(Scoring("est", Alignment.SE3),))
    assert score_flight(s, here) == {}
    assert json.loads((here / "summary.json").read_text())["localisation"]["/est"] == reference
    row = summary_figures(here / "summary.json")
    assert row["/est.ape_translation_rmse_m"] == reference["ape_translation_rmse_m"] > 0.0
    assert row["/est.rpe_translation_rmse_m"] == reference["rpe_translation_rmse_m"]
    assert row["/est.alignment"] == "se3" and "/est.alignment_translation_m" not in row  # a list: no column
    assert (here / RUN_BAG).is_dir() is record  # the bag was kept for scoring only


def test_an_estimate_that_cannot_be_scored_is_a_column_saying_why(tmp_path: Path) -> None:
    here = scored_run(tmp_path)
    s = Sweep("circle", None, {}, {"roll.kp": [25.0]}, eval=(Scoring("vo/odom"), Scoring("est")))
    errors = score_flight(s, here)
    assert list(errors) == ["/vo/odom.eval_error"] and "/vo/odom" in errors["/vo/odom.eval_error"]
    assert list(json.loads((here / "summary.json").read_text())["localisation"]) == ["/est"]  # the other is scored
    assert not (here / RUN_BAG).exists()
    # A flight that left no bag (it never started) says so for each estimate, and is not an exception.
    assert list(score_flight(s, here)) == ["/vo/odom.eval_error", "/est.eval_error"]


def test_a_point_with_a_camera_flies_a_suite_of_its_own(tmp_path: Path) -> None:
    s = Sweep("circle", None, {"sensors": "camera"}, {"camera.width": [160.0]})
    point = s.points()[0]
    argv = s.fly_argv(point) + sensors_argv(s, point, tmp_path)
    assert argv[-2:] == ["--sensors", str(tmp_path / SENSORS)]  # after the suite's own --sensors: it counts
    assert load_sensors(tmp_path / SENSORS).camera.width == 160
    assert sensors_argv(s, Point(0, {"roll.kp": 20.0}, 0), tmp_path / "other") == []
