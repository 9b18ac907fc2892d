"""``quadsim`` argument parsing and error mapping, without ROS: nothing here starts a process or rclpy."""

from __future__ import annotations

import subprocess
import time
from pathlib import Path

import pytest
import rclpy

from quad_tools.cli import fly as fly_module
from quad_tools.cli.main import build_parser, main
from quad_tools.flight import flight as flight_module

BANNER = "quadsim: ROS_DOMAIN_ID="


@pytest.fixture
def no_ros(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Path:
    """Fail loudly if anything tries to start rclpy or a process; work in an empty directory."""

    def forbidden(*args: object, **kwargs: object) -> None:
        raise AssertionError("must not start rclpy or a process before the scenario is validated")

    monkeypatch.setattr(rclpy, "init", forbidden)
    monkeypatch.setattr(flight_module.rclpy, "init", forbidden)
    monkeypatch.setattr(subprocess, "Popen", forbidden)
    monkeypatch.chdir(tmp_path)
    return tmp_path


# --- parsing -------------------------------------------------------------------------------------


def test_fly_defaults() -> None:
    args = build_parser().parse_args(["fly"])
    assert args.verb == "fly"
    assert args.func is fly_module.main
    assert args.scenario is None  # the paper's test, unless --waypoints makes it a mission
    assert args.duration is None
    assert args.realtime is None  # lockstep
    assert args.seed == 0
    assert args.attitude_source == "filter"
    assert args.params_file == ""
    assert args.lockstep_timeout == 20.0
    assert args.out is None and not args.gui and not args.quiet


def test_fly_scenario_duration_realtime_without_factor() -> None:
    args = build_parser().parse_args(["fly", "--scenario", "paper", "--duration", "2", "--realtime"])
    assert args.scenario == "paper"
    assert args.duration == 2.0 and isinstance(args.duration, float)
    assert args.realtime == 1.0


def test_fly_realtime_factor_and_seed() -> None:
    args = build_parser().parse_args(["fly", "--realtime", "2.5", "--seed", "3"])
    assert args.realtime == 2.5
    assert args.seed == 3 and isinstance(args.seed, int)


def test_fly_other_options() -> None:
    args = build_parser().parse_args(
        ["fly", "--out", "runs/x", "--attitude-source", "ground_truth", "--gui", "--quiet", "--lockstep-timeout", "5"]
    )
    assert args.out == Path("runs/x")
    assert args.attitude_source == "ground_truth"
    assert args.gui and args.quiet
    assert args.lockstep_timeout == 5.0


def test_fly_one_vehicle_by_default_and_a_swarm_when_asked() -> None:
    args = build_parser().parse_args(["fly"])
    assert (args.vehicles, args.formation, args.spacing, args.stagger) == (1, "line", 1.0, 0.0)
    args = build_parser().parse_args(
        ["fly", "--vehicles", "4", "--formation", "grid", "--spacing", "2", "--stagger", "0.5"]
    )
    assert (args.vehicles, args.formation, args.spacing, args.stagger) == (4, "grid", 2.0, 0.5)


def test_run_keeps_the_remainder() -> None:
    args = build_parser().parse_args(["run", "quad_sim", "sim_node", "--ros-args", "-p", "x:=1"])
    assert (args.verb, args.package, args.executable) == ("run", "quad_sim", "sim_node")
    assert args.argv == ["--ros-args", "-p", "x:=1"]
    assert build_parser().parse_args(["run", "quad_sim", "sim_node"]).argv == []


@pytest.mark.parametrize(
    ("argv", "complaint"),
    [
        (["hover"], "invalid choice: 'hover'"),
        ([], "the following arguments are required: VERB"),
        (["fly", "--duration", "abc"], "argument --duration: not a number: 'abc'"),
        (["fly", "--duration", "nan"], "argument --duration: must be a finite number > 0, got nan"),
        (["fly", "--lockstep-timeout", "inf"], "argument --lockstep-timeout: must be a finite number > 0, got inf"),
        (["fly", "--gyro-noise", "-1"], "argument --gyro-noise: must be a finite number >= 0, got -1"),
        (["fly", "--seed", "1.5"], "argument --seed: invalid int value: '1.5'"),
        (["fly", "--realtime", "fast"], "argument --realtime: not a number: 'fast'"),
        (["fly", "--attitude-source", "gps"], "argument --attitude-source: invalid choice: 'gps'"),
        (["fly", "--bogus"], "unrecognized arguments: --bogus"),
        (["fly", "--vehicles", "0"], "argument --vehicles: must be at least 1, got 0"),
        (["fly", "--vehicles", "2.5"], "argument --vehicles: not a whole number: '2.5'"),
        (["fly", "--formation", "circle"], "argument --formation: invalid choice: 'circle'"),
        (["fly", "--spacing", "0"], "argument --spacing: must be a finite number > 0, got 0"),
        (["fly", "--stagger", "-0.5"], "argument --stagger: must be a finite number >= 0, got -0.5"),
        (["run", "quad_sim"], "the following arguments are required: executable"),
    ],
)
def test_bad_command_lines_exit_2_with_usage_and_no_traceback(
    argv: list[str], complaint: str, capsys: pytest.CaptureFixture[str], no_ros: Path
) -> None:
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.count("usage: quadsim") == 1  # one usage message (argparse may wrap it)
    last = err.rstrip("\n").splitlines()[-1]
    assert last.startswith("quadsim") and ": error: " in last and complaint in last
    assert "Traceback" not in err


# --- main(): errors found before anything starts -------------------------------------------------


def _error_lines(err: str) -> list[str]:
    assert "Traceback" not in err
    assert BANNER not in err  # the ROS environment is announced only once the graph starts
    return err.splitlines()


def test_missing_scenario_is_one_line_and_exit_2(capsys: pytest.CaptureFixture[str], no_ros: Path) -> None:
    started = time.monotonic()
    code = main(["fly", "--scenario", "nope"])
    elapsed = time.monotonic() - started
    assert code == 2
    assert elapsed < 1.0
    out, err = capsys.readouterr()
    assert out == ""
    assert "Traceback" not in err
    assert _error_lines(err) == [
        "quadsim fly: error: no scenario named 'nope' "
        "(available: circle, figure8, hold, hover, pad_hover, paper, square, takeoff)"
    ]
    assert not rclpy.ok()
    assert list(no_ros.iterdir()) == []  # not even a run directory


def test_missing_scenario_file_path(capsys: pytest.CaptureFixture[str], no_ros: Path) -> None:
    assert main(["fly", "--scenario", str(no_ros / "mine.yaml")]) == 2
    lines = _error_lines(capsys.readouterr().err)
    assert lines == [f"quadsim fly: error: {no_ros / 'mine.yaml'}: no such scenario file"]


@pytest.mark.parametrize("duration", ["0", "-1"])
def test_non_positive_duration(duration: str, capsys: pytest.CaptureFixture[str], no_ros: Path) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["fly", "--duration", duration])
    assert exc.value.code == 2
    assert f"argument --duration: must be a finite number > 0, got {duration}" in capsys.readouterr().err


def test_bad_vehicle_file_is_a_config_error_before_rclpy(capsys: pytest.CaptureFixture[str], no_ros: Path) -> None:
    assert main(["fly", "--params-file", str(no_ros / "v.yaml"), "--out", str(no_ros / "out")]) == 2
    lines = _error_lines(capsys.readouterr().err)
    assert len(lines) == 1
    assert lines[0].startswith(f"quadsim fly: error: {no_ros / 'v.yaml'}: cannot read vehicle file")


def test_run_errors_are_one_line_without_banner(
    capsys: pytest.CaptureFixture[str], no_ros: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(no_ros))
    monkeypatch.setenv("QUADSIM_CONFIG_DIR", str(no_ros / "config"))  # no ros_ws/install beside it
    assert main(["run", "no_such_package", "x"]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.splitlines() == [
        "quadsim run: error: package 'no_such_package' not found "
        "(searched AMENT_PREFIX_PATH; did `make setup` build ros_ws/?)"
    ]


def test_a_reader_that_goes_away_ends_the_verb_quietly(tmp_path: Path) -> None:
    """`quadsim eval RUN ... | head -1`: the pipe closes under the verb; exit 141 (SIGPIPE), no traceback."""
    import sys

    script = tmp_path / "verb.py"
    script.write_text(
        "import argparse, sys\n"
        "from quad_tools.cli import main as m\n"
        "def verb(args):\n"
        "    for _ in range(100000):\n"
        "        print('x' * 100)\n"
        "    return 0\n"
        "m.build_parser = lambda: argparse.ArgumentParser()\n"
        "argparse.ArgumentParser.parse_args = lambda self, a=None: argparse.Namespace(func=verb, verb='v')\n"
        "sys.exit(m.main([]))\n"
    )
    proc = subprocess.run(
        f"{sys.executable} {script} | head -1; echo \"${{PIPESTATUS[0]}}\"",
        shell=True, executable="/bin/bash", capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    lines = proc.stdout.splitlines()
    assert lines == ["x" * 100, "141"], proc.stdout[-300:]
    assert "Traceback" not in proc.stderr and "BrokenPipe" not in proc.stderr, proc.stderr
