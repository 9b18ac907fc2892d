"""pid_node's gains are live parameters: a valid set takes effect at the next step, a bad one is refused."""

from __future__ import annotations

import math
import os
import subprocess
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from clisim import QUADSIM, quadsim, stop
from rclpy.context import Context
from rclpy.parameter import Parameter
from rosharness import fresh_domain, wait_for

from quad_controller.controller import ControllerInput, Setpoint
from quad_controller.pid_node import PidNode


@pytest.fixture
def node(context: Context) -> Iterator[PidNode]:
    n = PidNode(context=context)
    yield n
    n.destroy_node()


def roll_output(n: PidNode) -> np.ndarray:
    n.controller.reset()
    state = ControllerInput(roll=0.0, pitch=0.0, yaw=0.0, p=0.0, q=0.0, r=0.0, z=1.0, vz=0.0)
    return n.controller.update(Setpoint(z=1.0, roll=math.radians(5), pitch=0.0, yaw=0.0), state, 0.002)


def test_gains_are_declared_with_table_ii_defaults(node: PidNode) -> None:
    assert node.get_parameter("roll.kp").value == 25.0
    assert node.get_parameter("roll.kd").value == 6.0
    assert node.get_parameter("altitude.ki").value == 1.0


def test_a_valid_gain_takes_effect_at_the_next_step(node: PidNode) -> None:
    before = roll_output(node)
    result = node.set_parameters([Parameter("roll.kp", value=40.0)])[0]
    assert result.successful
    assert node.controller.roll_pid.kp == 40.0
    after = roll_output(node)
    # More roll gain, more differential thrust between left (1) and right (3).
    assert after[1] - after[3] > before[1] - before[3] > 0


@pytest.mark.parametrize("value", [-1.0, math.inf, math.nan])
def test_an_invalid_gain_is_refused_with_a_reason(node: PidNode, value: float) -> None:
    result = node.set_parameters([Parameter("pitch.kd", value=value)])[0]
    assert not result.successful
    assert "pitch.kd must be a finite number >= 0" in result.reason
    assert node.controller.pitch_pid.kd == 6.0
    assert node.get_parameter("pitch.kd").value == 6.0


def test_start_up_parameters_cannot_change_in_flight(node: PidNode) -> None:
    result = node.set_parameters([Parameter("attitude_source", value="ground_truth")])[0]
    assert not result.successful and "start-up only" in result.reason


def test_param_set_from_the_command_line(tmp_path: Path) -> None:
    fresh_domain()
    log = (tmp_path / "pid.log").open("wb")
    proc = subprocess.Popen(
        [QUADSIM, "run", "quad_controller", "pid_node"], stdout=log, stderr=subprocess.STDOUT,
        env=dict(os.environ), start_new_session=True,
    )  # fmt: skip
    try:
        wait_for(lambda: "PID on" in (tmp_path / "pid.log").read_text(), timeout=60, what="pid_node")
        bad = quadsim("param", "set", "/pid_node", "roll.kp", "-3.0")
        assert bad.code != 0
        assert "Setting parameter failed: roll.kp must be a finite number >= 0, got -3.0" in bad.stderr
        good = quadsim("param", "set", "/pid_node", "roll.kp", "30.0")
        assert good.code == 0 and "Set parameter successful" in good.stdout, good.stderr
        got = quadsim("param", "get", "/pid_node", "roll.kp")
        assert "Double value is: 30.0" in got.stdout
    finally:
        stop(proc)
        log.close()
    assert "roll gains now kp=30.0" in (tmp_path / "pid.log").read_text()
