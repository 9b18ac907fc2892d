"""Loopback discovery by default, exit codes, and run_node's mapping of errors (no node created)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest
import rclpy
from rclpy.duration import Duration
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


# --- a node's way out: the bounded flush, and the steps of a shutdown -------------------------------


class _Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


class _Publisher:
    """wait_for_all_acked as DDS answers it: True once acknowledged, else it waits the whole timeout."""

    def __init__(self, topic: str, clock: _Clock, *, acked_at: float = 0.0) -> None:
        self.topic_name = topic
        self.clock = clock
        self.acked_at = acked_at  # when its last reader acknowledges (inf: never)
        self.asked = 0

    def wait_for_all_acked(self, timeout: Duration) -> bool:
        self.asked += 1
        end = self.clock.now + timeout.nanoseconds / 1e9
        if self.acked_at <= end:
            self.clock.now = max(self.clock.now, self.acked_at)
            return True
        self.clock.now = end
        return False


class _Context:
    def ok(self) -> bool:
        return True


class _FlushNode:
    def __init__(self, *pubs: _Publisher) -> None:
        self.publishers = list(pubs)
        self.context = _Context()


def _flush(node: _FlushNode, clock: _Clock, gone: dict[str, list[int]], **kw: Any) -> runtime.Flush:
    import unittest.mock

    with unittest.mock.patch.object(runtime, "gone_readers", lambda _node, topic: gone.get(topic, [])):
        return runtime.flush_publishers(node, clock=clock, **kw)  # type: ignore[arg-type]


def test_a_flush_whose_readers_acknowledge_says_nothing() -> None:
    clock = _Clock()
    node = _FlushNode(_Publisher("/odom", clock, acked_at=0.05), _Publisher("/clock", clock))
    result = _flush(node, clock, {})
    assert result.gone == {} and result.unacknowledged == [] and result.notes == []
    assert result.waited == pytest.approx(0.05)


def test_a_live_reader_that_never_acknowledges_is_waited_for_the_whole_budget_and_named() -> None:
    clock = _Clock()
    node = _FlushNode(_Publisher("/odom", clock, acked_at=float("inf")), _Publisher("/clock", clock))
    result = _flush(node, clock, {}, budget=2.0)
    assert result.unacknowledged == ["/odom"] and result.gone == {}
    assert result.waited == pytest.approx(2.0)
    assert result.notes == ["flush: not acknowledged within 2 s: /odom"]


def test_a_reader_whose_process_is_gone_is_given_up_after_the_grace_the_others_still_waited_for() -> None:
    # A reader killed mid-run stays matched until its DDS lease runs out (5 s): it held a node's
    # shutdown that long (issue 21 item 3). Now only for the grace, and the line names its pid.
    clock = _Clock()
    ghost = _Publisher("/odom", clock, acked_at=5.0)  # acknowledged "at" 5 s: when the lease drops the reader
    slow = _Publisher("/clock", clock, acked_at=0.5)  # a live reader that takes its time
    result = _flush(_FlushNode(ghost, slow), clock, {"/odom": [4242]}, budget=10.0, grace=0.2)
    assert result.gone == {"/odom": [4242]} and result.unacknowledged == []
    assert 0.2 <= result.waited < 1.0  # the live reader's 0.5 s, not the lease's 5 s
    assert slow.acked_at <= clock.now  # the live one was waited for to the end
    assert result.notes == [
        "flush: stopped waiting for /odom: a reader's process is gone (pid 4242), matched until its DDS lease runs out"
    ]


def test_a_flush_skips_the_topics_it_is_told_to() -> None:
    clock = _Clock()
    stalled = _Publisher("/odom", clock, acked_at=float("inf"))
    result = _flush(_FlushNode(stalled, _Publisher("/clock", clock)), clock, {}, skip=lambda t: t == "/odom")
    assert stalled.asked == 0 and result.notes == [] and result.waited == 0.0


def test_the_shutdown_line_names_each_step_with_its_duration() -> None:
    steps = runtime.ShutdownLog()
    for name in ("flush", "executor", "destroy", "rclpy.shutdown"):
        with steps.step(name):
            pass
    steps.notes.append("flush: not acknowledged within 2 s: /odom")
    line = steps.line()
    assert line.startswith("shutdown: flush 0.00 s, executor 0.00 s, destroy 0.00 s, rclpy.shutdown 0.00 s; ")
    assert line.endswith("; flush: not acknowledged within 2 s: /odom")


def test_shut_down_flushes_then_stops_the_executor_then_destroys_the_node(monkeypatch: pytest.MonkeyPatch) -> None:
    done: list[str] = []

    class Node_:
        context = _Context()
        publishers = ()

        def get_name(self) -> str:
            return "fake"

        def destroy_node(self) -> None:
            done.append("destroy")

    class Executor_:
        def get_nodes(self) -> list[Any]:
            return [node]

        def remove_node(self, n: Any) -> None:
            done.append("remove")

        def shutdown(self, timeout_sec: float | None = None) -> bool:
            done.append(f"shutdown {timeout_sec:g}")
            return True

    def flush(n: Any) -> runtime.Flush:
        done.append("flush")
        return runtime.Flush()

    node = Node_()
    monkeypatch.setattr(runtime, "flush_publishers", flush)
    steps = runtime.shut_down(node, Executor_())  # type: ignore[arg-type]
    assert done == ["flush", "remove", f"shutdown {runtime.SHUTDOWN_WAIT:g}", "destroy"]
    assert [name for name, _ in steps.steps] == ["flush", "executor", "destroy", "rclpy.shutdown"]


def test_a_second_ctrl_c_while_flushing_still_shuts_rclpy_down(monkeypatch: pytest.MonkeyPatch) -> None:
    def flush(n: Any) -> runtime.Flush:
        raise KeyboardInterrupt

    class Node_:
        context = _Context()

        def get_name(self) -> str:
            return "fake"

    monkeypatch.setattr(runtime, "flush_publishers", flush)
    steps = runtime.shut_down(Node_(), None)  # type: ignore[arg-type]
    assert [name for name, _ in steps.steps] == ["flush", "rclpy.shutdown"]
    assert steps.notes == ["a second Ctrl-C during flush: left without the rest"]
