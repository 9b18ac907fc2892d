"""Loopback discovery by default, exit codes, and run_node's mapping of errors (no node created)."""

from __future__ import annotations

from collections.abc import Callable

import pytest
import rclpy
from rclpy.node import Node

from quad_msgs_bridge import runtime
from quad_msgs_bridge.errors import BridgeError, ConfigError
from quad_msgs_bridge.paths import config_dir
from quad_msgs_bridge.runtime import DISCOVERY_VAR, PROFILES_VAR, RateLimitedLog, RunFailed, localhost_default

PROFILE = str(config_dir() / "dds" / "fastdds.xml")


def test_sets_localhost_when_unset() -> None:
    env: dict[str, str] = {"PATH": "/usr/bin"}
    localhost_default(env)
    assert env == {"PATH": "/usr/bin", DISCOVERY_VAR: "LOCALHOST", PROFILES_VAR: PROFILE}


def test_drops_the_deprecated_variable_when_it_sets_the_new_one() -> None:
    env = {"ROS_LOCALHOST_ONLY": "1"}
    localhost_default(env)
    assert env == {DISCOVERY_VAR: "LOCALHOST", PROFILES_VAR: PROFILE}


@pytest.mark.parametrize("choice", ["SUBNET", "OFF", "LOCALHOST", "SYSTEM_DEFAULT", ""])
def test_leaves_a_users_choice_alone(choice: str) -> None:
    env = {DISCOVERY_VAR: choice, "ROS_LOCALHOST_ONLY": "0"}
    localhost_default(env)
    assert env == {DISCOVERY_VAR: choice, "ROS_LOCALHOST_ONLY": "0", PROFILES_VAR: PROFILE}


def test_is_idempotent() -> None:
    env = {"ROS_LOCALHOST_ONLY": "1"}
    localhost_default(env)
    localhost_default(env)
    assert env == {DISCOVERY_VAR: "LOCALHOST", PROFILES_VAR: PROFILE}


def test_exit_codes_are_distinct() -> None:
    codes = (
        runtime.EXIT_OK,
        runtime.EXIT_ERROR,
        runtime.EXIT_CONFIG,
        runtime.EXIT_LOCKSTEP_TIMEOUT,
        runtime.EXIT_VEHICLE_EVENT,
        runtime.EXIT_STARTUP,
    )
    assert codes == (0, 1, 2, 3, 4, 5)


def test_run_failed_carries_its_code() -> None:
    exc = RunFailed("controller silent for 20 s", runtime.EXIT_LOCKSTEP_TIMEOUT)
    assert exc.code == 3
    assert str(exc) == "controller silent for 20 s"
    assert isinstance(exc, BridgeError)
    assert RunFailed("x").code == runtime.EXIT_ERROR
    with pytest.raises(RunFailed, match=r"^boom$") as info:
        raise RunFailed("boom", code=7)
    assert info.value.code == 7


# --- run_node: the factory fails before any node exists ------------------------------------------


def _raise(exc: BaseException) -> Callable[[], Node]:
    def factory() -> Node:
        raise exc

    return factory


@pytest.mark.parametrize(
    ("exc", "code"),
    [
        (ConfigError("v.yaml: mass must be > 0, got -1"), runtime.EXIT_CONFIG),
        (RunFailed("lockstep timeout", runtime.EXIT_LOCKSTEP_TIMEOUT), runtime.EXIT_LOCKSTEP_TIMEOUT),
        (RunFailed("failed"), runtime.EXIT_ERROR),
    ],
)
def test_run_node_maps_errors_to_exit_codes(exc: BaseException, code: int, capsys: pytest.CaptureFixture[str]) -> None:
    assert runtime.run_node(_raise(exc), args=[]) == code
    assert capsys.readouterr().err == f"error: {exc}\n"
    assert not rclpy.ok()  # always shut down


def test_run_node_treats_ctrl_c_as_a_clean_exit() -> None:
    assert runtime.run_node(_raise(KeyboardInterrupt()), args=[]) == runtime.EXIT_OK
    assert not rclpy.ok()


def test_run_node_lets_a_programming_error_through() -> None:
    with pytest.raises(ZeroDivisionError):
        runtime.run_node(_raise(ZeroDivisionError()), args=[])
    assert not rclpy.ok()


# --- RateLimitedLog ------------------------------------------------------------------------------


class _Logger:
    def __init__(self) -> None:
        self.lines: list[str] = []

    def warning(self, message: str) -> None:
        self.lines.append(message)


class _Node:
    def __init__(self) -> None:
        self.logger = _Logger()

    def get_logger(self) -> _Logger:
        return self.logger


def test_rate_limited_log(monkeypatch: pytest.MonkeyPatch) -> None:
    now = [100.0]
    monkeypatch.setattr(runtime.time, "monotonic", lambda: now[0])
    node = _Node()
    log = RateLimitedLog(node, period=1.0)  # type: ignore[arg-type]
    log.warn("late", "command late")
    log.warn("late", "command late")
    log.warn("nan", "NaN in command")
    now[0] += 0.5
    log.warn("late", "command late")
    now[0] += 0.5
    log.warn("late", "command late")
    assert node.logger.lines == ["command late", "NaN in command", "command late (4 so far)"]
    assert log.counts == {"late": 4, "nan": 1}
