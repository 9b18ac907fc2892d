"""quadsim bench: argument errors, the statistics, the targets as ratios within a repeat, the Markdown
report and the per-step split (no timings asserted)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import pytest

from quad_tools.bench import measure as core
from quad_tools.bench.report import render_markdown
from quad_tools.cli import bench
from quad_tools.cli.main import build_parser
from quad_tools.errors import CliError
from quad_tools.flight.step_split import PER_STEP


def test_stat_of_values() -> None:
    s = core.Stat.of([3.0, 1.0, 2.0, 10.0, 4.0])
    assert (s.median, s.min, s.max, s.n) == (3.0, 1.0, 10.0, 5)
    assert s.text(1) == "3.0 (1.0 - 10.0, n=5)"
    with pytest.raises(ValueError, match="no values"):
        core.Stat.of([])


def test_the_simulators_per_step_line_is_parsed() -> None:
    line = "[INFO] [sim_node]: per step: physics 266 us, publish 1463 us, wait 1031 us (500 steps)"
    match = PER_STEP.search(line)
    assert match is not None and match.groups() == ("266", "1463", "1031", "500")


def test_the_replica_s_figure_is_parsed() -> None:
    assert core._replica_figure(0, "x\nreplica: 3000 steps, 95.5 us per step\n", "") == 95.5
    with pytest.raises(RuntimeError, match="bench_replica exited with 1"):
        core._replica_figure(1, "", "boom")


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--repeats", "0"], r"--repeats and --campaign-workers must be >= 1, got 0, 2"),
        (["--campaign-workers", "0"], r"--repeats and --campaign-workers must be >= 1, got 5, 0"),
        (["--duration", "0"], r"--duration, --swarm-duration and --physics-seconds must be > 0"),
        (["--swarm-duration", "-1"], r"--duration, --swarm-duration and --physics-seconds must be > 0"),
    ],
)
def test_bad_arguments(argv: list[str], match: str, tmp_path: Path) -> None:
    args = build_parser().parse_args(["bench", *argv, "--out", str(tmp_path)])
    with pytest.raises(CliError, match=match):
        bench.main(args)


def split(physics: float, wait: float, nodes: dict[str, float]) -> dict[str, Any]:
    return {"physics": physics, "publish": 50.0, "wait": wait, "steps": 3000, "nodes": nodes, "serialize": 30.0}


def fake_run(scale: float) -> dict[str, Any]:
    """One repeat: a machine `scale` times slower than the first, the same ratios."""
    nodes = {"/filter_node": 20.0, "/pid_node": 40.0, "/setpoint_node": 10.0, "/quadsim_monitor": 15.0}
    mission = {"/filter_node": 25.0, "/pid_node": 40.0, "/position_node": 30.0, "/trajectory_node": 15.0}
    graph = {
        m: {
            "us_per_step": us * scale,
            "real_time_factor": 2000 / (us * scale),
            "startup_time": 0.2,
            "peak_memory_mb": 170,
        }
        for m, us in zip(
            (*bench.MODES, bench.VIEW, bench.FOXGLOVE),
            (400.0, 250.0, 1500.0, 1600.0, 1500.0, 300.0, 440.0, 500.0),
            strict=True,
        )
    }
    return {
        "physics_step_us": {"1": 80.0 * scale, "4": 300.0 * scale, "16": 1000.0 * scale},
        "graph": graph,
        "replica_us": dict(zip(bench.REPLICAS, (1500.0 * scale, 1400.0 * scale, 90.0, 40.0), strict=True)),
        "swarm": {"1": {"us_per_step": 420.0 * scale, "real_time_factor": 4.0}},  # 4 and 16 not measured
        "split_us": {
            bench.DEFAULT_OFF: split(80.0 * scale, 120.0, {k: v * scale for k, v in nodes.items()}),
            bench.ISOLATED_ON: {"physics": 100.0, "publish": 900.0, "wait": 500.0, "steps": 3000},
            bench.MISSION: split(80.0 * scale, 200.0, {k: v * scale for k, v in mission.items()}),
        },
    }


def test_targets_are_ratios_within_each_repeat() -> None:
    runs = [fake_run(1.0), fake_run(3.5)]  # a fast day and a slow one: the same ratios
    found = {t.name: t for t in bench.targets(runs, core)}
    default_on = found["default layout, recorder on"]
    assert default_on.ratio is not None and default_on.ratio.median == pytest.approx(5.0)
    assert default_on.met is True  # at most 5
    assert found["default layout, recorder off"].ratio.median == pytest.approx(250 / 80)  # type: ignore[union-attr]
    assert found["default layout, recorder off"].met is False
    assert found["one process per node, recorder on"].ratio.median == pytest.approx(1600 / 1500)  # type: ignore[union-attr]
    assert found["16 vehicles, default layout, recorder on"].ratio is None  # not measured
    assert found["16 vehicles, default layout, recorder on"].met is None
    controller = found["the controller side"]
    assert controller.ratio is not None and controller.ratio.median == pytest.approx(70 / 80)
    assert controller.absolute == "158 us / 180 us"  # medians of the day, beside the ratio
    # A mission's controller side counts the position loop and its reference too.
    mission = found["the controller side of a mission"]
    assert mission.ratio is not None and mission.ratio.median == pytest.approx(110 / 80)
    assert mission.met is False
    # A viewer's cost is what it adds to the default layout's step, in physics steps.
    view, foxglove = found["the live view (fly --view)"], found["the Foxglove bridge (fly --foxglove), no client"]
    assert view.ratio is not None and view.ratio.median == pytest.approx(40 / 80) and view.met is True
    assert foxglove.ratio is not None and foxglove.ratio.median == pytest.approx(100 / 80) and foxglove.met is False


def test_the_viewers_fly_on_ports_of_their_own() -> None:
    modes = bench.viewers()
    view, bridge = modes[bench.VIEW], modes[bench.FOXGLOVE]
    assert view[0] == "--view" and "--view-linger" in view and bridge[0] == "--foxglove"
    ports = {view[view.index("--web-port") + 1], view[view.index("--grpc-port") + 1], bridge[1]}
    assert len(ports) == 3 and all(p.isdigit() for p in ports)


def test_the_view_section_shows_both_cases_beside_the_physics_step() -> None:
    from quad_tools.bench.report import view_section

    stat = {"median": 40.0, "min": 38.0, "max": 45.0, "n": 2}
    ratio = {"median": 0.2, "min": 0.19, "max": 0.23, "n": 2}
    lines = view_section({"no camera": {"view_us": stat, "physics_us": stat, "ratio": ratio, "dropped_frames": [0, 0]}})
    assert any(line.startswith("| no camera | 40.0 (38.0 - 45.0) |") and "0.20 (0.19 - 0.23)" in line for line in lines)
    assert view_section(None)[-1] == "Not run (--skip-graph)."


def test_the_split_groups_every_vehicle_s_nodes_by_role() -> None:
    s = split(100.0, 200.0, {"/quad0/pid_node": 30.0, "/quad1/pid_node": 32.0, "/sim_node": 5.0, "(time sources)": 9})
    grouped = bench.grouped_split(s)
    assert grouped is not None
    assert grouped["pid_node"] == 62.0 and grouped["simulator: commands in"] == 5.0
    assert grouped["the rest of the wait: executor, hand-over"] == pytest.approx(200.0 - 62.0 - 5.0 - 9.0)
    assert bench.controller_side_us(s) == 62.0
    assert bench.grouped_split({"physics": 1.0, "publish": 1.0, "wait": 1.0}) is None  # isolated: no nodes


def fake_report() -> dict[str, Any]:
    runs = [fake_run(1.0), fake_run(1.25)]
    stat = {"median": 2.0, "min": 1.5, "max": 2.5, "n": 2}
    report: dict[str, Any] = {
        "machine": {
            "cpu": "Test CPU",
            "cores": "2",
            "memory": "1 GiB",
            "os": "Linux",
            "python": "3.11",
            "pybullet": "3.2.7",
            "rclpy": "7.1.6",
            "date": "2026-12-13",
        },
        "repeats": 2,
        "duration": 6.0,
        "swarm_duration": 2.0,
        "physics_steps_per_second": {"simulator, ADIS16448 IMU": stat, "RotorPy Multirotor.step": None},
        "period_split_us": {"step": stat, "engine": stat, "sensors": stat},
    }
    for key in ("physics_step_us", "graph", "replica_us", "swarm"):
        report[key] = bench._stats(runs, key, core.Stat)
    report["split_us"] = bench._splits(runs, core.Stat)
    report["targets"] = [
        {**t.__dict__, "met": t.met, "ratio": t.ratio and t.ratio.__dict__} for t in bench.targets(runs, core)
    ]
    return report


def test_the_report_leads_with_the_targets_and_shows_the_figures_behind_them() -> None:
    text = render_markdown(fake_report(), ("a peer",))
    assert "Machine: Test CPU, 2 cores, 1 GiB" in text
    assert "| default layout, recorder on | 5.00 | 5 | yes | 450 us / 90 us |" in text
    assert "| default layout, recorder off | 3.12 | 3 | **no** |" in text
    assert "| 16 vehicles, default layout, recorder on | not measured | 5 | - | - |" in text
    assert "Missed: default layout, recorder off: see the per-step split" in text
    assert "| 1 | 90.0 (80.0 - 100.0) |" in text  # the unit, per vehicles
    assert "| composed (default), recorder on | 450 (400 - 500) |" in text
    assert "| pid_node | 45.0 |" in text  # the split, by role
    assert "| isolated, recorder on | 1688 (1500 - 1875) |" in text  # the replica
    assert "| 1 | 472 (420 - 525) | 4.00 | 5.2x |" in text  # many vehicles, per physics step of as many
    assert "| simulator, ADIS16448 IMU | 2 (2 - 2) |" in text and "| RotorPy Multirotor.step | not installed |" in text
    assert "- a peer" in text


def test_physics_only_run_writes_both_files(tmp_path: Path) -> None:
    args = argparse.Namespace(
        repeats=1, duration=1.0, physics_seconds=0.05, swarm_duration=1.0, out=tmp_path, skip_graph=True,
        skip_campaign=False, campaign_workers=2, skip_camera=True, camera_only=False, camera_frames=1,
        soak_flights=1,
    )  # fmt: skip
    assert bench.main(args) == 0
    text = (tmp_path / "benchmarks.md").read_text()
    assert "| bare PyBullet stepSimulation |" in text and "(not run: --skip-graph)" in text
    assert "## A long campaign in one process (`quad_tools.bench.soak`)\n\nNot run (--skip-graph)." in text
    assert "(not run: --skip-campaign or --skip-graph)" in text
    assert "## Camera\n\n(not run: --skip-camera)" in text
    assert "| default layout, recorder on | not measured |" in text
    assert (tmp_path / "benchmarks.json").read_text().startswith("{")


def test_the_period_split_has_its_three_parts() -> None:
    split = core.period_split_us(periods=20)
    assert set(split) == {"step", "engine", "sensors"}
    assert all(v > 0.0 for v in split.values())


@pytest.mark.parametrize("vehicles", [1, 2])
def test_the_physics_step_is_measured_for_one_and_many(vehicles: int) -> None:
    assert core.physics_step_us(vehicles=vehicles, periods=20) > 0.0


def test_the_campaign_table_gives_both_ways_and_their_ratio() -> None:
    report = fake_report()
    run = {"flights": 27, "ok": 27}
    report["campaign"] = {
        "workers": 2,
        "sweep": run | {"wall_time_s": 90.0, "flights_per_minute": 18.0},
        "loop": run | {"wall_time_s": 270.0, "flights_per_minute": 6.0},
        "speedup": 3.0,
        "parallel_speedup": [1.9, 1.8],
    }
    text = render_markdown(report)
    assert "| `quadsim sweep --workers 2` (Ray) | 27 (27) | 90.0 | 18.0 |" in text
    assert "| a shell loop of `quadsim fly`, one after the other | 27 (27) | 270.0 | 6.0 |" in text
    assert "The sweep took 0.33 of the loop's time (3.00x as many flights per minute)." in text
    assert "2 CPU-bound processes at once did 1.90x and 1.80x the work of one" in text
