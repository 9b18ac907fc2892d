"""fly's warning while free-running: said for each of the three signs of falling behind, never in lockstep."""

from __future__ import annotations

import argparse

import pytest

from quad_tools.flight import flight as fly


class StubMonitor:
    """What _falling_behind reads of the listener: sim time, vehicles, the lateness since last asked."""

    def __init__(self) -> None:
        self.sim_time = 0.0
        self.last_wall: float | None = None  # wall time of the newest step seen
        self.period_ns = 2_000_000  # the 500 Hz step
        self.records = {"": object()}
        self.entries: list[tuple[int, float, float | None]] = []

    def recent_lateness(self) -> list[tuple[int, float, float | None]]:
        out, self.entries = self.entries, []
        return out


@pytest.fixture
def clock(monkeypatch: pytest.MonkeyPatch) -> list[float]:
    now = [100.0]
    monkeypatch.setattr(fly.time, "monotonic", lambda: now[0])
    return now


def run(
    realtime: float | None, *, sim: float, commands: int, late: float, clock: list[float], capsys: pytest.CaptureFixture
) -> str:
    """Three checks 0.5 s apart: the start-up window (never judged), then two of flight."""
    monitor, outcome = StubMonitor(), fly.Outcome()
    args = argparse.Namespace(realtime=realtime, quiet=True)
    for first in (True, False, False):
        clock[0] += 0.5
        monitor.sim_time += sim
        monitor.last_wall = clock[0]
        monitor.entries = [(i, late, 0.1) for i in range(commands)]
        fly._falling_behind(monitor, args, outcome)  # type: ignore[arg-type]
        if first:
            assert capsys.readouterr().err == ""
    return str(capsys.readouterr().err)


def test_keeping_up_says_nothing(clock: list[float], capsys: pytest.CaptureFixture) -> None:
    assert run(1.0, sim=0.5, commands=250, late=0.0, clock=clock, capsys=capsys) == ""


def test_a_slow_world_is_named_once_per_period(clock: list[float], capsys: pytest.CaptureFixture) -> None:
    out = run(2.0, sim=0.5, commands=250, late=0.0, clock=clock, capsys=capsys)
    assert "free-running falls behind: the world runs at 1.00x real time of the 2x asked" in out
    assert out.count("warning at") == 1


def test_steps_without_a_command_are_named(clock: list[float], capsys: pytest.CaptureFixture) -> None:
    out = run(1.0, sim=0.5, commands=100, late=0.0, clock=clock, capsys=capsys)
    assert "60% of steps get no new command" in out


def test_late_commands_are_named(clock: list[float], capsys: pytest.CaptureFixture) -> None:
    out = run(1.0, sim=0.5, commands=250, late=2.0, clock=clock, capsys=capsys)
    assert "commands arrive up to 2 steps after their step" in out


def test_lockstep_never_warns(clock: list[float], capsys: pytest.CaptureFixture) -> None:
    assert run(None, sim=0.1, commands=10, late=5.0, clock=clock, capsys=capsys) == ""


def test_the_time_after_the_last_step_is_not_falling_behind(clock: list[float], capsys: pytest.CaptureFixture) -> None:
    """The last window of a 1x flight: its last step on time, then the drain's wall time with sim time standing."""
    monitor, outcome = StubMonitor(), fly.Outcome()
    args = argparse.Namespace(realtime=1.0, quiet=True)
    for _ in range(3):  # on pace: 0.5 s of sim per 0.5 s of wall
        clock[0] += 0.5
        monitor.sim_time += 0.5
        monitor.last_wall = clock[0]
        monitor.entries = [(i, 0.0, 0.1) for i in range(250)]
        fly._falling_behind(monitor, args, outcome)  # type: ignore[arg-type]
    clock[0] += 0.2  # the last step comes on time...
    monitor.sim_time += 0.2
    monitor.last_wall = clock[0]
    monitor.entries = [(i, 0.0, 0.1) for i in range(100)]
    clock[0] += 1.0  # ...and the check comes a second later, while the last messages drain
    fly._falling_behind(monitor, args, outcome)  # type: ignore[arg-type]
    assert capsys.readouterr().err == ""


class Record:
    def __init__(self, latency: list[tuple[int, float, float | None]]) -> None:
        self.latency = latency


def _whole(realtime: float | None, *, sim: float, wall: float, commands: int, warned: bool = False) -> str | None:
    monitor = StubMonitor()
    monitor.sim_time, monitor.first_wall, monitor.last_wall = sim, 10.0, 10.0 + wall  # type: ignore[attr-defined]
    monitor.records = {"": Record([(i, 0.0, 0.1) for i in range(commands)])}
    pace = fly.Pace(warned=5.0 if warned else float("-inf"))
    return fly.fell_behind(pace, monitor, realtime)  # type: ignore[arg-type]


def test_a_flight_too_short_to_be_checked_is_judged_as_a_whole() -> None:
    """2 s of sim at 50x that took 0.4 s: no check while flying saw it, the end does (it was flaky beside a CPU hog)."""
    line = _whole(50.0, sim=2.0, wall=0.4, commands=1000)
    assert line is not None and "warning at 2.00 s: free-running falls behind: the world runs at 5.00x" in line


def test_the_whole_flight_names_lost_commands_too() -> None:
    line = _whole(1.0, sim=2.0, wall=2.0, commands=500)
    assert line is not None and "50% of steps get no new command" in line


def test_the_whole_flight_says_nothing_when_on_time_warned_already_or_in_lockstep() -> None:
    assert _whole(1.0, sim=2.0, wall=2.0, commands=1000) is None
    assert _whole(50.0, sim=2.0, wall=0.4, commands=1000, warned=True) is None
    assert _whole(None, sim=2.0, wall=10.0, commands=10) is None
