"""sim_node in-process, without spinning: what it does with each kind of command and live parameter.

The command callback and the parameter callback are called as the executor
would call them, so each rule of the contract is checked one by one; the
integration tests drive the same node over DDS.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterator

import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter
from rosharness import fresh_domain

from quad_msgs_bridge import conversions
from quad_sim.node.sim_node import SimNode
from quad_sim.node.sim_settings import TimeoutPolicy

HOVER = 411.64  # rad/s, near the Hummingbird's hover speed


def make_node(*params: str) -> Iterator[SimNode]:
    fresh_domain()
    context = Context()
    args = ["--ros-args"] + [a for p in params for a in ("-p", p)] if params else []
    rclpy.init(args=args, context=context)
    try:
        node = SimNode(context=context)
        try:
            yield node
        finally:
            node.fleet.close()
            node.destroy_node()
    finally:
        rclpy.shutdown(context=context)


@pytest.fixture
def lockstep() -> Iterator[SimNode]:
    yield from make_node("initial_position:=[0.0, 0.0, 1.0]", f"initial_rotor_speed:={HOVER}")


@pytest.fixture
def free() -> Iterator[SimNode]:
    yield from make_node("lockstep:=false", "initial_position:=[0.0, 0.0, 1.0]", f"initial_rotor_speed:={HOVER}")


def command(node: SimNode, stamp_ns: int, speeds: list[float] | None = None) -> None:
    msg = conversions.speeds_msg(stamp_ns=stamp_ns, names=node.links[0].names, speeds=[0.0] * 4)
    msg.velocity = list(speeds if speeds is not None else [HOVER + 10.0] * 4)
    node.links[0].on_command(msg)


def advance(node: SimNode, steps: int = 1) -> None:
    for _ in range(steps):
        node.fleet.step([link.command for link in node.links])


def test_a_command_for_the_current_step_is_applied(lockstep: SimNode) -> None:
    command(lockstep, 0)
    assert lockstep.links[0].answered_ns == 0
    np.testing.assert_allclose(lockstep.links[0].command, [HOVER + 10.0] * 4)


def test_a_command_from_the_future_is_ignored(lockstep: SimNode) -> None:
    command(lockstep, 2_000_000)
    assert lockstep.links[0].answered_ns == -1
    np.testing.assert_allclose(lockstep.links[0].command, [HOVER] * 4)
    assert lockstep.log.counts == {"future": 1}


def test_a_command_from_the_past_is_ignored_in_lockstep(lockstep: SimNode) -> None:
    advance(lockstep, 2)
    command(lockstep, 2_000_000)  # answers a step that is gone
    assert lockstep.links[0].answered_ns == -1
    assert lockstep.log.counts == {"stale": 1}


def test_free_running_takes_late_commands_but_not_out_of_order(free: SimNode) -> None:
    advance(free, 5)
    command(free, 6_000_000, [HOVER + 1.0] * 4)  # late (sim is at 10 ms): normal when free-running
    np.testing.assert_allclose(free.links[0].command, [HOVER + 1.0] * 4)
    command(free, 4_000_000, [HOVER + 2.0] * 4)  # older than the one applied
    np.testing.assert_allclose(free.links[0].command, [HOVER + 1.0] * 4)
    assert free.log.counts == {"order": 1}
    command(free, 12_000_000)
    assert free.log.counts == {"order": 1, "future": 1}


@pytest.mark.parametrize(
    ("speeds", "text"),
    [
        ([math.nan, HOVER, HOVER, HOVER], "rotor speeds hold NaN or Inf"),
        ([math.inf, HOVER, HOVER, HOVER], "rotor speeds hold NaN or Inf"),
        ([HOVER] * 3, "expected 4 rotor speeds, got 3"),
        ([HOVER] * 6, "expected 4 rotor speeds, got 6"),
        ([HOVER, -1.0, HOVER, HOVER], "rotor speeds must be >= 0 rad/s"),
    ],
)
def test_a_malformed_command_is_rejected_and_the_last_valid_one_held(
    lockstep: SimNode, speeds: list[float], text: str, capfd: pytest.CaptureFixture[str]
) -> None:
    command(lockstep, 0, [HOVER + 5.0] * 4)
    command(lockstep, 0, speeds)
    np.testing.assert_allclose(lockstep.links[0].command, [HOVER + 5.0] * 4)
    assert f"command rejected, holding the last: {text}" in capfd.readouterr().err
    assert lockstep.links[0].answered_ns == 0  # a rejected answer still answers: the run does not stall on it


def test_wrong_rotor_names_are_rejected(lockstep: SimNode, capfd: pytest.CaptureFixture[str]) -> None:
    msg = conversions.speeds_msg(stamp_ns=0, names=list(reversed(lockstep.links[0].names)), speeds=[HOVER + 3.0] * 4)
    lockstep.links[0].on_command(msg)
    np.testing.assert_allclose(lockstep.links[0].command, [HOVER] * 4)
    assert "command rejected, holding the last: rotor names must be" in capfd.readouterr().err


def test_a_command_above_the_maximum_is_clamped_by_the_motors(lockstep: SimNode) -> None:
    top = lockstep.vehicle.max_speed
    command(lockstep, 0, [10 * top] * 4)
    assert lockstep.log.counts == {"clamped": 1}
    for _ in range(200):  # 0.4 s: many motor time constants
        frame = lockstep.fleet.step([lockstep.links[0].command])[0]
    np.testing.assert_allclose(frame.motor_speeds, [top] * 4, rtol=1e-6)


def test_a_flood_of_bad_commands_is_logged_once(lockstep: SimNode) -> None:
    for _ in range(10_000):
        command(lockstep, 0, [math.nan] * 4)
    kind = next(iter(lockstep.log.counts))
    assert lockstep.log.counts[kind] == 10_000
    assert lockstep.log.logged[kind] == 1  # rate-limited: one line per second of wall time at most
    np.testing.assert_allclose(lockstep.links[0].command, [HOVER] * 4)


def test_after_a_timeout_with_hold_commands_are_ignored(lockstep: SimNode) -> None:
    lockstep.links[0].controller_lost = True
    command(lockstep, 0)
    np.testing.assert_allclose(lockstep.links[0].command, [HOVER] * 4)
    assert lockstep.log.counts == {"lost": 1}


# -- live parameters --------------------------------------------------------------------


def set_one(node: SimNode, name: str, value: object) -> tuple[bool, str]:
    result = node.set_parameters([Parameter(name, value=value)])[0]
    return result.successful, result.reason


@pytest.mark.parametrize(
    ("name", "value", "check"),
    [
        ("crash_speed", 3.5, lambda n: n.links[0].detector.limits.crash_speed == 3.5),
        ("flip_tilt", 45.0, lambda n: math.isclose(n.links[0].detector.limits.flip_tilt, math.pi / 4)),
        ("lockstep_timeout", 2.5, lambda n: n.settings.lockstep_timeout == 2.5),
        ("resend_period", 0.05, lambda n: n.settings.resend_period == 0.05),
        ("real_time_factor", 3.0, lambda n: n.settings.real_time_factor == 3.0),
        ("on_timeout", "motors_off", lambda n: n.settings.on_timeout is TimeoutPolicy.MOTORS_OFF),
        ("end_on", "flip", lambda n: {k.value for k in n.settings.end_on} == {"flip"}),
        ("end_on", "none", lambda n: n.settings.end_on == frozenset()),
    ],
)
def test_a_valid_live_change_takes_effect(
    lockstep: SimNode, name: str, value: object, check: Callable[[SimNode], bool]
) -> None:
    assert set_one(lockstep, name, value) == (True, "")
    assert check(lockstep)
    assert lockstep.get_parameter(name).value == value


@pytest.mark.parametrize(
    ("name", "value", "reason"),
    [
        ("crash_speed", -1.0, r"crash_speed must be > 0"),
        ("crash_speed", math.nan, r"crash_speed must be a finite number"),
        ("flip_tilt", 0.0, r"flip_tilt must be in \(0, 180\] deg"),
        ("flip_tilt", 200.0, r"flip_tilt must be in \(0, 180\] deg"),
        ("lockstep_timeout", 0.0, r"lockstep_timeout must be > 0"),
        ("real_time_factor", math.inf, r"real_time_factor must be a finite number"),
        ("on_timeout", "panic", r"on_timeout: unknown policy 'panic' \(allowed: stop, hold, motors_off\)"),
        ("end_on", "crash,landing", r"end_on: unknown event 'landing'"),
        ("sensor_rate", 100.0, r"read-only"),
        ("backend", "reference", r"read-only"),
    ],
)
def test_an_invalid_live_change_is_refused_with_a_reason(
    lockstep: SimNode, name: str, value: object, reason: str
) -> None:
    before = lockstep.settings
    ok, why = set_one(lockstep, name, value)
    assert not ok
    assert re.search(reason, why), why
    assert lockstep.settings == before


def test_a_wrong_type_is_refused_by_rclpy(lockstep: SimNode) -> None:
    ok, why = set_one(lockstep, "crash_speed", "fast")
    assert not ok and "Wrong parameter type" in why


class IdleExecutor:
    """What the start-up wait spins: nobody subscribes."""

    def spin_once(self, timeout_sec: float | None = None) -> None:
        pass


def test_a_reader_that_never_appears_ends_the_start_up_with_its_own_code(monkeypatch: pytest.MonkeyPatch) -> None:
    from quad_msgs_bridge.runtime import EXIT_STARTUP, RunFailed

    for node in make_node("wait_for_subscribers:=2", "startup_timeout:=0.2", "resend_period:=0.05"):
        monkeypatch.setattr(node, "_running", lambda: True)  # its own context, not rclpy's default one
        with pytest.raises(RunFailed, match=r"^start-up: only 0 of 2 subscribers of odom appeared within 0\.2 s") as e:
            node.run(IdleExecutor())  # type: ignore[arg-type]
        assert e.value.code == EXIT_STARTUP
        assert node.published["odom"] >= 2  # step 0 was re-sent while it waited
        assert node.cost["steps"] == 0


def _running(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def test_destroy_node_stops_the_camera_workers() -> None:
    nodes = make_node("sensors:=camera", "camera_workers:=2")
    node = next(nodes)
    assert node.cameras is not None and node.cameras.workers == 2 and node.cameras.delay_steps == 33
    pids = [getattr(r, "pid", None) for r in node.cameras.renderers]
    assert all(pid is not None and _running(pid) for pid in pids)
    nodes.close()  # make_node's way out: destroy_node
    assert not any(pid is not None and _running(pid) for pid in pids)


def test_no_camera_workers_renders_in_process_on_each_frames_own_step() -> None:
    for node in make_node("sensors:=camera", "camera_workers:=0"):
        assert node.cameras is not None and node.cameras.workers == 0 and node.cameras.delay_steps == 0


def test_a_bad_camera_workers_is_refused_with_its_line() -> None:
    from quad_msgs_bridge.errors import ConfigError

    with pytest.raises(ConfigError, match=r"camera_workers must be an integer in \[0, 8\], got 9"):
        for _ in make_node("sensors:=camera", "camera_workers:=9"):
            pass
