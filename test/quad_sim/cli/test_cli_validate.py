"""quadsim validate: options, errors, exit code and the table."""

import argparse

import pytest

from quad_sim.cli.errors import CliError
from quad_sim.cli.validate import add_arguments, validate


def _parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    return parser.parse_args(argv)


def test_arguments() -> None:
    args = _parse([])
    assert args.case is None and args.dt == 1e-3
    args = _parse(["--case", "hover", "--case", "spin", "--dt", "0.0005"])
    assert args.case == ["hover", "spin"] and args.dt == 5e-4


def test_unknown_case_lists_the_allowed() -> None:
    with pytest.raises(CliError, match=r"unknown case 'loop' \(allowed: hover, climb, roll_pulse, yaw_pulse"):
        validate(_parse(["--case", "loop"]))


@pytest.mark.parametrize("dt", ["0", "-1", "nan", "0.1"])
def test_bad_dt(dt: str) -> None:
    with pytest.raises(CliError, match=r"--dt must be a step in \(0, 0.01\] s"):
        validate(_parse(["--dt", dt]))


def test_dt_not_whole_ns_is_a_cli_error() -> None:
    with pytest.raises(CliError, match=r"case hover: .*whole number of"):
        validate(_parse(["--case", "hover", "--dt", "0.0003333333333"]))


def test_hover_passes(capsys: pytest.CaptureFixture[str]) -> None:
    assert validate(_parse(["--case", "hover", "--dt", "0.002"])) == 0
    out = capsys.readouterr().out
    assert "|dp| m" in out and "bound (p/v/att/w)" in out
    row = next(line for line in out.splitlines() if line.startswith("hover"))
    assert row.endswith("PASS")
