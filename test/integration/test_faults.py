"""Faults during a ``quadsim fly`` run: a stalled controller under each policy, a dead simulator,
Ctrl-C at start-up, mid-run and shutdown, fly itself killed.

Each test starts its own fly (whose processes carry a tag, test/support/flyprocs.py),
injects the fault into a process that run started, and afterwards lists the
tagged processes: none may be left. Timeouts are hang guards, never pass criteria.
"""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from bagsupport import read_mcap
from clockwatch import ClockWatcher
from flyprocs import FlyRun, tagged
from rosharness import RosHarness, wait_for

pytestmark = pytest.mark.integration

GUARD = 300.0  # s: hang guard of one run


class Runs(list[FlyRun]):
    """The runs a test started, and a reader of their /clock (clockwatch.py): when each is flying."""

    def __init__(self, clock: ClockWatcher) -> None:
        super().__init__()
        self.clock = clock


@pytest.fixture
def runs(ros: RosHarness) -> Iterator[Runs]:
    started = Runs(ros.add(ClockWatcher))  # type: ignore[arg-type]
    try:
        yield started
    finally:
        for run in started:
            run.kill_all()


def start(runs: Runs, out: Path, *args: str) -> FlyRun:
    # One process per node: a fault here is a process that stalls, dies or is interrupted.
    run = FlyRun(out, ("--isolated", *args)).start()
    runs.append(run)
    return run


def flying(runs: Runs, run: FlyRun, wall_seconds: float) -> None:
    """Wait until the run is stepping, then let it go on for ``wall_seconds``: when the fault comes.

    Stepping, not started: a loaded machine once held step 0 for seconds (clockwatch.py)."""

    def up() -> bool:
        assert run.proc.poll() is None, run.proc.communicate()
        return runs.clock.latest_ns > 0

    wait_for(up, timeout=GUARD, what="the simulator to step")
    time.sleep(wall_seconds)
    assert run.proc.poll() is None, run.proc.communicate()


def assert_nothing_left(run: FlyRun) -> None:
    wait_for(lambda: not tagged(run.tag), timeout=15, what="every process of the run to end")


def assert_bag_holds_what_was_published(run: FlyRun) -> dict[str, int]:
    counts = read_mcap(next((run.out / "bag").glob("*.mcap"))).counts
    for topic, n in run.published().items():
        assert counts.get(topic, 0) == n, (topic, counts, run.published())
    return counts


def stall(run: FlyRun, module: str) -> None:
    """SIGSTOP one node of the run: alive, matched, and silent, as a controller stuck in a loop."""
    pid = run.node_pid(module)
    assert pid is not None, tagged(run.tag)
    os.kill(pid, signal.SIGSTOP)


TIMEOUT = ("--lockstep-timeout", "2")


def test_a_stalled_controller_stops_the_run_and_is_named(runs: Runs, tmp_path: Path) -> None:
    run = start(runs, tmp_path, "--duration", "30", "--no-plot", *TIMEOUT)
    flying(runs, run, 2.0)
    stall(run, "quad_controller.pid_node")
    assert run.wait(GUARD) == 3, run.stderr
    assert "pid_node stopped answering" in run.stderr
    assert "the simulator stopped the run (on_timeout=stop)" in run.stderr
    assert "Traceback" not in run.stderr
    summary = run.summary()
    assert summary["status"] == "controller_timeout"
    assert [e["name"] for e in summary["events"]] == ["controller_timeout"]
    codes = summary["node_exit_codes"]
    assert codes["sim_node"] == 3
    assert {codes[n] for n in ("filter_node", "setpoint_node")} == {0}  # stopped cleanly by fly
    counts = assert_bag_holds_what_was_published(run)
    assert counts["/sim/events"] == 1
    assert_nothing_left(run)


def test_a_stalled_setpoint_source_is_named_not_the_pid_behind_it(runs: Runs, tmp_path: Path) -> None:
    run = start(runs, tmp_path, "--duration", "30", "--no-plot", "--no-record", *TIMEOUT)
    flying(runs, run, 2.0)
    stall(run, "quad_controller.setpoint_node")
    assert run.wait(GUARD) == 3, run.stderr
    assert "setpoint_node stopped answering" in run.stderr
    assert "pid_node stopped" not in run.stderr
    assert_nothing_left(run)


@pytest.mark.parametrize("node", ["trajectory_node", "position_node"])
def test_a_missions_stalled_node_is_named_not_the_nodes_behind_it(runs: Runs, tmp_path: Path, node: str) -> None:
    run = start(runs, tmp_path, "--scenario", "circle", "--duration", "30", "--no-plot", "--no-record", *TIMEOUT)
    flying(runs, run, 2.0)
    stall(run, f"quad_controller.{node}")
    assert run.wait(GUARD) == 3, run.stderr
    assert f"{node} stopped answering" in run.stderr
    others = {"trajectory_node", "position_node", "pid_node", "setpoint_node"} - {node}
    assert not any(f"{other} stopped" in run.stderr for other in others), run.stderr
    assert_nothing_left(run)


def test_motors_off_after_a_stall_ends_in_a_crash(runs: Runs, tmp_path: Path) -> None:
    run = start(runs, tmp_path, "--duration", "30", "--no-plot", "--on-timeout", "motors_off", *TIMEOUT)
    flying(runs, run, 2.0)
    stall(run, "quad_controller.pid_node")
    assert run.wait(GUARD) == 4, run.stderr
    summary = run.summary()
    assert summary["status"] == "crash"
    names = [e["name"] for e in summary["events"]]
    assert names == ["controller_timeout", "crash"]
    timeout_at, crash_at = (e["stamp"] for e in summary["events"])
    # From about 1.5 m with the rotors idle: a fall of roughly sqrt(2 h / a) = 0.5-0.6 s.
    assert 0.3 < crash_at - timeout_at < 1.0, summary["events"]
    assert "pid_node stopped answering" in run.stderr and "the run ended on crash" in run.stderr
    assert summary["node_exit_codes"]["sim_node"] == 4
    assert_bag_holds_what_was_published(run)
    assert_nothing_left(run)


def test_hold_after_a_stall_flies_on_to_the_end_and_says_so(runs: Runs, tmp_path: Path) -> None:
    # Hover, not the paper's doublet: holding a command from the middle of a roll manoeuvre
    # flips the vehicle (measured: 0.9 s after a hold at 1.67 s), which is physics, not this test.
    args = ("--scenario", "hover", "--duration", "4", "--no-plot", "--on-timeout", "hold", *TIMEOUT)
    run = start(runs, tmp_path, *args)
    flying(runs, run, 2.0)
    stall(run, "quad_controller.pid_node")
    assert run.wait(GUARD) == 3, run.stderr
    assert "the run went on with on_timeout=hold" in run.stderr
    summary = run.summary()
    assert summary["status"] == "controller_timeout"
    assert summary["node_exit_codes"]["sim_node"] == 0  # the simulator reached --duration
    assert summary["steps"] == 4 * 500 + 1
    assert summary["nan_values"] == 0
    assert [e["name"] for e in summary["events"]] == ["controller_timeout"]
    assert_nothing_left(run)


def test_the_simulator_dying_stops_everything_cleanly(runs: Runs, tmp_path: Path) -> None:
    run = start(runs, tmp_path, "--duration", "30", "--no-plot")
    flying(runs, run, 2.0)
    pid = run.node_pid("quad_sim.node.sim_node")
    assert pid is not None
    os.kill(pid, signal.SIGKILL)
    assert run.wait(GUARD) == 1, run.stderr
    assert "sim_node exited with code -9" in run.stderr
    summary = run.summary()
    assert summary["status"] == "node_died"
    codes = summary["node_exit_codes"]
    assert codes["sim_node"] == -9
    assert {codes[n] for n in ("filter_node", "pid_node", "setpoint_node")} == {0}
    assert (run.out / "bag" / "metadata.yaml").is_file()
    assert_nothing_left(run)


@pytest.mark.parametrize("after", [0.2, 0.8, 1.5])
def test_ctrl_c_during_start_up(runs: Runs, tmp_path: Path, after: float) -> None:
    run = start(runs, tmp_path, "--duration", "30", "--no-plot")
    time.sleep(after)  # importing, starting the nodes, waiting for them: what is reached varies, the result not
    run.proc.send_signal(signal.SIGINT)
    assert run.wait(GUARD) == 130, run.stderr
    assert "Traceback" not in run.stderr
    if (run.out / "bag").exists():
        assert (run.out / "bag" / "metadata.yaml").is_file()
        read_mcap(next((run.out / "bag").glob("*.mcap")))  # readable
    assert_nothing_left(run)


def test_ctrl_c_mid_run_keeps_every_message_published(runs: Runs, tmp_path: Path) -> None:
    run = start(runs, tmp_path, "--duration", "30", "--no-plot")
    flying(runs, run, 3.0)
    run.proc.send_signal(signal.SIGINT)
    assert run.wait(GUARD) == 130, run.stderr
    assert "interrupted" in run.stderr
    assert run.summary()["status"] == "interrupted"
    counts = assert_bag_holds_what_was_published(run)
    assert counts["/clock"] > 100
    assert_nothing_left(run)


def test_ctrl_c_during_shutdown(runs: Runs, tmp_path: Path) -> None:
    run = start(runs, tmp_path, "--duration", "1")  # with the figures: the longest shutdown
    wait_for(lambda: "reached 1.000 s" in run.sim_log(), timeout=GUARD, what="the simulator to finish")
    run.proc.send_signal(signal.SIGINT)
    code = run.wait(GUARD)
    assert code in (0, 130), run.stderr  # 0: fly was already done
    assert "Traceback" not in run.stderr
    assert_bag_holds_what_was_published(run)
    assert_nothing_left(run)


def test_killing_fly_leaves_no_orphans(runs: Runs, tmp_path: Path) -> None:
    run = start(runs, tmp_path, "--duration", "30", "--no-plot")
    flying(runs, run, 2.0)
    nodes = {pid for pid, cmd in tagged(run.tag).items() if " -m quad_" in cmd}
    assert len(nodes) == 4, tagged(run.tag)
    run.proc.kill()  # SIGKILL: fly cannot stop anything itself
    run.proc.communicate()
    # Each node notices its parent is gone and ends itself.
    assert_nothing_left(run)


def test_a_start_up_that_cannot_complete_ends_fly_with_its_status(runs: Runs, tmp_path: Path) -> None:
    """A node that never subscribes (SIGSTOPped before its Python is up): fly ends, names it, keeps a summary."""
    run = start(runs, tmp_path, "--duration", "5", "--no-plot", "--startup-timeout", "3")
    started = time.monotonic()

    def stopped() -> bool:
        pid = run.node_pid("quad_controller.pid_node")
        if pid is None:
            return False
        os.kill(pid, signal.SIGSTOP)  # a few ms after fly started it: long before it imports rclpy
        return True

    wait_for(stopped, timeout=GUARD, what="the pid_node process", poll=0.002)
    assert run.wait(GUARD) == 5, run.stderr
    # The bound is the feature under test: the start-up timeout and a few seconds to stop the others.
    assert time.monotonic() - started < 3.0 + 30.0
    assert "start-up: only 2 of 3 subscribers of odom appeared within 3 s (startup_timeout)" in run.stderr
    assert "Traceback" not in run.stderr
    summary = run.summary()
    assert summary["status"] == "startup_timeout"
    assert summary["node_exit_codes"]["sim_node"] == 5
    assert "summary_error" in summary  # no step was flown
    assert_nothing_left(run)
