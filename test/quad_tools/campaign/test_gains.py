"""Gains files written for campaign flights read back as the gains asked for, units kept."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from quad_controller.gains import default_gains_path, load_gains
from quad_controller.position_gains import default_position_gains_path, load_position_gains
from quad_tools.campaign.gains import write_gains, write_position_gains
from quad_tools.errors import CliError


def test_the_overrides_and_nothing_else_change(tmp_path: Path) -> None:
    base = load_gains(default_gains_path())
    gains = write_gains(tmp_path / "g.yaml", {"roll.kp": 40.0, "altitude.kd": 8.5})
    assert gains.roll.kp == 40.0 and gains.altitude.kd == 8.5
    assert gains.roll.kd == base.roll.kd and gains.pitch == base.pitch and gains.max_tilt == base.max_tilt
    assert load_gains(tmp_path / "g.yaml") == gains  # the file alone says it: fly --gains flies it again
    assert "value: 40.0" in (tmp_path / "g.yaml").read_text()


def test_no_overrides_is_table_two(tmp_path: Path) -> None:
    assert write_gains(tmp_path / "g.yaml", {}) == load_gains(default_gains_path())


def test_a_gain_the_file_does_not_have_is_refused(tmp_path: Path) -> None:
    with pytest.raises(CliError, match=r"has no gain 'thrust.kp'"):
        write_gains(tmp_path / "g.yaml", {"thrust.kp": 1.0})


def test_a_value_the_controller_refuses_is_refused(tmp_path: Path) -> None:
    with pytest.raises(CliError, match=r"g\.yaml.*roll"):
        write_gains(tmp_path / "g.yaml", {"roll.kp": -1.0})


def test_position_gains_are_written_in_the_files_units_and_read_back(tmp_path: Path) -> None:
    base = load_position_gains(default_position_gains_path())
    path = tmp_path / "p.yaml"
    gains = write_position_gains(path, {"position.kp": 0.8, "position.vel_kp": 2.2, "position.max_tilt": 20.0})
    assert load_position_gains(path) == gains  # the file alone says it: fly --position-gains flies it again
    assert (gains.kp, gains.vel_kp) == (0.8, 2.2)
    assert gains.max_tilt == pytest.approx(math.radians(20.0))  # the file's unit (deg) kept
    assert "value: 20.0" in path.read_text() and "unit: deg" in path.read_text()
    assert (gains.vel_ki, gains.max_speed, gains.vel_integral_limit) == (base.vel_ki, base.max_speed, 2.0)
    assert gains.disturbance_observer == base.disturbance_observer and gains.lag_damping == base.lag_damping
    assert write_position_gains(tmp_path / "q.yaml", {}) == base


def test_a_position_gain_the_file_does_not_have_or_the_loader_refuses(tmp_path: Path) -> None:
    with pytest.raises(CliError, match=r"position.yaml: has no gain 'position.kd' to set"):
        write_position_gains(tmp_path / "p.yaml", {"position.kd": 1.0})
    with pytest.raises(CliError, match=r"p\.yaml: position.max_speed must be > 0 m/s"):
        write_position_gains(tmp_path / "p.yaml", {"position.max_speed": 0.0})
