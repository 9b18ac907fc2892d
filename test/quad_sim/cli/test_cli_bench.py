"""quadsim bench: argument errors, the summary statistics and the Markdown report (no timings asserted)."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from quad_sim import bench as core
from quad_sim.cli import bench
from quad_sim.cli.errors import CliError
from quad_sim.cli.main import build_parser


def test_stat_of_values() -> None:
    s = core.Stat.of([3.0, 1.0, 2.0, 10.0, 4.0])
    assert (s.median, s.min, s.max, s.n) == (3.0, 1.0, 10.0, 5)
    assert s.text(1) == "3.0 (1.0 - 10.0, n=5)"
    with pytest.raises(ValueError, match="no values"):
        core.Stat.of([])


def test_per_step_split_is_parsed_from_the_simulators_line() -> None:
    line = "[INFO] [sim_node]: per step: physics 266 us, publish 1463 us, wait 1031 us (500 steps)"
    match = core.PER_STEP.search(line)
    assert match is not None and match.groups() == ("266", "1463", "1031")


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--repeats", "0"], r"--repeats must be >= 1, got 0"),
        (["--duration", "0"], r"--duration, --swarm-duration and --physics-seconds must be > 0"),
        (["--swarm-duration", "-1"], r"--duration, --swarm-duration and --physics-seconds must be > 0"),
    ],
)
def test_bad_arguments(argv: list[str], match: str, tmp_path: Path) -> None:
    args = build_parser().parse_args(["bench", *argv, "--out", str(tmp_path)])
    with pytest.raises(CliError, match=match):
        bench.bench(args)


def fake_report() -> dict[str, object]:
    stat = {"median": 2.0, "min": 1.5, "max": 2.5, "n": 5}
    report: dict[str, object] = {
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
        "repeats": 5,
        "duration": 6.0,
        "physics_steps_per_second": {"simulator, ADIS16448 IMU": stat, "RotorPy Multirotor.step": None},
        "graph": {
            m: {
                "real_time_factor": stat,
                "startup_time": None,
                "peak_memory_mb": stat,
                "physics_us": stat,
                "publish_us": stat,
                "wait_us": stat,
            }
            for m in bench.MODES
        },
        "period_split_us": {"step": stat, "engine": stat, "sensors": stat},
        "swarm_duration": 2.0,
        "swarm": {"1": {"real_time_factor": stat}, "4": {"real_time_factor": stat}},  # 16 not measured
    }
    report["targets"] = [
        {**t.__dict__, "met": t.met}
        for t in bench._targets(report, core.Target)  # type: ignore[arg-type]
    ]
    return report


def test_the_report_says_which_targets_are_missed_and_why() -> None:
    text = bench.render_markdown(fake_report())
    assert "Machine: Test CPU, 2 cores, 1 GiB" in text
    assert "| simulator, ADIS16448 IMU | 2 (2 - 2) |" in text  # digits 0
    assert "| RotorPy Multirotor.step | not installed |" in text
    assert "| multi-process, recorder on | 2.00 (1.50 - 2.50) | - |" in text
    assert "| multi-process lockstep, recorder on | 2.00 | >= 3 x real time | no | each step crosses" in text
    assert "| rate kept with the recorder on (multi-process) | 1.00 | >= 0.75 of recorder off | yes |  |" in text
    assert "| 16 vehicles, composed lockstep, recorder on | not measured | >= 1 x real time | - |" in text
    assert "recorder on, 2 s of sim time" in text
    assert "| the sensors: IMU average and noise, state and frame records | 2.0 (1.5 - 2.5) |" in text
    assert "| 4 | 2.00 (1.50 - 2.50) | - | - | - / - / - |" in text
    assert "gym-pybullet-drones" in text


def test_physics_only_run_writes_both_files(tmp_path: Path) -> None:
    args = argparse.Namespace(
        repeats=1, duration=1.0, physics_seconds=0.05, swarm_duration=1.0, out=tmp_path, skip_graph=True
    )
    assert bench.bench(args) == 0
    text = (tmp_path / "benchmarks.md").read_text()
    assert "| bare PyBullet stepSimulation |" in text and text.count("(not run: --skip-graph)") == 2
    assert (tmp_path / "benchmarks.json").read_text().startswith("{")


def test_the_period_split_has_its_three_parts() -> None:
    split = core.period_split_us(periods=20)
    assert set(split) == {"step", "engine", "sensors"}
    assert all(v > 0.0 for v in split.values())
