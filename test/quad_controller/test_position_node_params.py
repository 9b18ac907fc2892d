"""position_node's gains are live parameters, and trajectory_node refuses a reference it cannot fly."""

from __future__ import annotations

import math
import os
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest
from clisim import QUADSIM, quadsim, stop
from rclpy.context import Context
from rclpy.parameter import Parameter
from rosharness import fresh_domain, wait_for

from quad_controller.position import PositionState
from quad_controller.position_node import PositionNode
from quad_controller.reference import ReferencePoint
from quad_controller.trajectory_node import TrajectoryNode
from quad_msgs_bridge.errors import ConfigError
from quad_msgs_bridge.paths import resolve


@pytest.fixture
def node(context: Context) -> Iterator[PositionNode]:
    n = PositionNode(context=context)
    yield n
    n.destroy_node()


def pitch_for_an_error_ahead(n: PositionNode) -> float:
    n.controller.reset()
    ahead = ReferencePoint((1.0, 0.0, 1.5), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0)
    return n.controller.update(ahead, PositionState((0.0, 0.0, 1.5), (0.0, 0.0, 0.0), 0.0), 0.0).pitch


def test_gains_are_declared_with_the_files_values(node: PositionNode) -> None:
    assert node.get_parameter("position.kp").value == 0.95
    assert node.get_parameter("position.vel_kp").value == 1.8
    assert node.get_parameter("position.max_tilt").value == pytest.approx(25.0)  # deg


def test_a_valid_gain_takes_effect_at_the_next_step(node: PositionNode) -> None:
    before = pitch_for_an_error_ahead(node)
    assert node.set_parameters([Parameter("position.kp", value=1.5)])[0].successful
    after = pitch_for_an_error_ahead(node)
    assert after > before > 0.0  # a stiffer position loop tilts further towards the error
    assert node.set_parameters([Parameter("position.max_tilt", value=5.0)])[0].successful
    assert pitch_for_an_error_ahead(node) == pytest.approx(math.radians(5.0))  # the tilt limit holds it


@pytest.mark.parametrize(
    ("name", "value", "reason"),
    [
        ("position.vel_kp", -1.0, "position.vel_kp must be a finite number >= 0"),
        ("position.kp", math.nan, "position.kp must be a finite number >= 0"),
        ("position.max_tilt", 95.0, "position.max_tilt must be in (0, 90) deg"),
        ("position.max_speed", 0.0, "position.max_speed must be > 0 m/s"),
        ("state_topic", "other", "state_topic is read at start-up only"),
    ],
)
def test_a_bad_value_is_refused_with_its_reason(node: PositionNode, name: str, value: object, reason: str) -> None:
    result = node.set_parameters([Parameter(name, value=value)])[0]
    assert not result.successful and reason in result.reason
    assert node.controller.gains.kp == 0.95 and node.controller.gains.vel_kp == 1.8


def test_trajectory_node_refuses_a_reference_beyond_the_limits(context: Context, tmp_path: Path) -> None:
    fast = tmp_path / "fast.yaml"
    fast.write_text(
        resolve("scenarios", "circle").read_text().replace("{value: 1.0, unit: m/s}", "{value: 2.9, unit: m/s}")
    )
    with pytest.raises(ConfigError, match=r"fast\.yaml: the reference needs up to 40\.\d deg of tilt"):
        TrajectoryNode(context=context, cli_args=["--ros-args", "-p", f"scenario:={fast}"])
    low = tmp_path / "low.txt"
    low.write_text("2 0 0 1 0\n3 1 0 -1 0\n")
    with pytest.raises(ConfigError, match=r"low\.txt:2: z = -1 m is below the ground"):
        TrajectoryNode(context=context, cli_args=["--ros-args", "-p", f"waypoints:={low}"])


def test_param_set_from_the_command_line(tmp_path: Path) -> None:
    fresh_domain()
    log = (tmp_path / "position.log").open("wb")
    proc = subprocess.Popen(
        [QUADSIM, "run", "quad_controller", "position_node"], stdout=log, stderr=subprocess.STDOUT,
        env=dict(os.environ), start_new_session=True,
    )  # fmt: skip
    try:
        wait_for(lambda: "position loop on" in (tmp_path / "position.log").read_text(), timeout=60, what="position")
        bad = quadsim("param", "set", "/position_node", "position.vel_ki", "-0.5")
        assert bad.code != 0 and "position.vel_ki must be a finite number >= 0" in bad.stderr
        good = quadsim("param", "set", "/position_node", "position.vel_ki", "0.6")
        assert good.code == 0 and "Set parameter successful" in good.stdout, good.stderr
        got = quadsim("param", "get", "/position_node", "position.vel_ki")
        assert "Double value is: 0.6" in got.stdout
    finally:
        stop(proc)
        log.close()
    assert "position gains now {'vel_ki': 0.6}" in (tmp_path / "position.log").read_text()
