"""Graph: parameter rendering, node commands, and starting/stopping real (tiny, ROS-free) processes."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from quad_msgs_bridge.paths import config_dir
from quad_msgs_bridge.runtime import DISCOVERY_VAR, PARENT_PID_VAR, PROFILES_VAR
from quad_tools.flight.graph import Graph, NodeSpec, graph_env, node_command, ros_value

# A stand-in node: says it is ready (after setting up its signals), then sleeps until told to stop.
SLEEPER = textwrap.dedent(
    """
    import signal
    import sys
    import time

    params = dict(a.split(":=", 1) for a in sys.argv[1:] if ":=" in a)
    ignore = params.get("ignore", "''").strip("'")
    if "int" in ignore.split("+"):
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    if "term" in ignore.split("+"):
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
    exit_code = int(params.get("exit_code", "-1"))
    if exit_code >= 0:
        print("ready", params.get("__node"), flush=True)
        print("leaving early", flush=True)
        sys.exit(exit_code)
    try:
        # "ready" inside the try: a SIGINT right after it must reach the handler.
        print("ready", params.get("__node"), flush=True)
        while True:
            time.sleep(0.02)
    except KeyboardInterrupt:
        print("bye", flush=True)
    """
)


# --- rendering -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("value", "text"),
    [
        (True, "true"),
        (False, "false"),
        (3, "3"),
        (0, "0"),
        (-2, "-2"),
        (1.0, "1.0"),  # stays a double for ROS
        (0.002, "0.002"),
        (1e-7, "1e-07"),
        (500.0, "500.0"),
        ("paper", "'paper'"),
        ("true", "'true'"),  # a string that looks like a bool stays a string
        ("1.5", "'1.5'"),
        ("it's", "'it''s'"),  # YAML single-quote escape
        ("/tmp/a b/c.yaml", "'/tmp/a b/c.yaml'"),
        ("", "''"),
        ([0.0, 0.0, 1.0], "[0.0, 0.0, 1.0]"),
        ((1, 2), "[1, 2]"),
        ([True, False], "[true, false]"),
        (["a", "b"], "['a', 'b']"),
    ],
)
def test_ros_value(value: object, text: str) -> None:
    assert ros_value(value) == text


def test_node_command() -> None:
    spec = NodeSpec("sim_node", "quad_sim.node.sim_node", {"use_sim_time": True, "duration": 2.0, "seed": 3, "s": "x"})
    assert node_command(spec) == [
        sys.executable,
        "-m",
        "quad_sim.node.sim_node",
        "--ros-args",
        "-r",
        "__node:=sim_node",
        "-p",
        "use_sim_time:=true",
        "-p",
        "duration:=2.0",
        "-p",
        "seed:=3",
        "-p",
        "s:='x'",
    ]
    assert node_command(NodeSpec("n", "m")) == [sys.executable, "-m", "m", "--ros-args", "-r", "__node:=n"]


def test_a_namespaced_node_is_placed_under_its_namespace() -> None:
    spec = NodeSpec("pid_node", "quad_controller.pid_node", {}, "PidNode", "quad1")
    assert spec.key == "quad1/pid_node"
    assert node_command(spec)[3:] == ["--ros-args", "-r", "__node:=pid_node", "-r", "__ns:=/quad1"]
    assert NodeSpec("sim_node", "m").key == "sim_node"


def test_graph_env() -> None:
    env = graph_env({"ROS_LOCALHOST_ONLY": "1", "PATH": "/bin"})
    assert env == {
        "PATH": "/bin",
        DISCOVERY_VAR: "LOCALHOST",
        PROFILES_VAR: str(config_dir() / "dds" / "fastdds.xml"),
        "PYTHONUNBUFFERED": "1",
        "RCUTILS_COLORIZED_OUTPUT": "0",
        PARENT_PID_VAR: str(os.getpid()),  # the nodes end themselves when this process is gone
    }
    assert graph_env({DISCOVERY_VAR: "SUBNET", "PYTHONUNBUFFERED": "0"})[DISCOVERY_VAR] == "SUBNET"
    assert graph_env({"PYTHONUNBUFFERED": "0"})["PYTHONUNBUFFERED"] == "0"


# --- processes -----------------------------------------------------------------------------------


@pytest.fixture
def env(tmp_path: Path) -> dict[str, str]:
    modules = tmp_path / "modules"
    modules.mkdir()
    (modules / "sleeper_node.py").write_text(SLEEPER)
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(modules), os.environ.get("PYTHONPATH", "")])}


def spec(name: str, **params: object) -> NodeSpec:
    return NodeSpec(name, "sleeper_node", params)


def wait_ready(graph: Graph, timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    for r in graph.running:
        while "ready" not in r.log_path.read_text():
            assert r.process.poll() is None, r.log_path.read_text()
            assert time.monotonic() < deadline, f"{r.spec.name} never got ready"
            time.sleep(0.01)


def gone(proc: subprocess.Popen[bytes]) -> bool:
    if proc.returncode is None:
        return False
    try:
        os.kill(proc.pid, 0)  # reaped by wait(): the pid must be free
    except ProcessLookupError:
        return True
    return False


def test_entering_starts_every_node_and_stop_ends_them_by_sigint(tmp_path: Path, env: dict[str, str]) -> None:
    graph = Graph([spec("a"), spec("b", x=1.5)], log_dir=tmp_path / "logs", env=env)
    with graph:
        wait_ready(graph)
        assert [r.spec.name for r in graph.running] == ["a", "b"]
        assert graph.exited() == []
        assert graph.get("b").process.poll() is None
        assert graph.env[DISCOVERY_VAR] == os.environ[DISCOVERY_VAR]
        started = time.monotonic()
        graph.stop(grace=5.0)
        assert time.monotonic() - started < 3.0  # SIGINT was enough, no escalation
    for r in graph.running:
        assert gone(r.process)
        assert r.process.returncode == 0  # the KeyboardInterrupt handler ran: it was SIGINT
        assert r.log.closed
        assert r.log_path.read_text().splitlines() == ["ready " + r.spec.name, "bye"]
    assert graph.get("a").tail() == "ready a\nbye"  # readable after the graph stopped


def test_stop_runs_when_the_body_raises(tmp_path: Path, env: dict[str, str]) -> None:
    graph = Graph([spec("a")], log_dir=tmp_path / "logs", env=env)
    with pytest.raises(RuntimeError, match="boom"), graph:
        wait_ready(graph)
        raise RuntimeError("boom")
    proc = graph.get("a").process
    assert gone(proc)
    assert proc.returncode == 0


def test_stop_twice_is_harmless(tmp_path: Path, env: dict[str, str]) -> None:
    with Graph([spec("a")], log_dir=tmp_path / "logs", env=env) as graph:
        wait_ready(graph)
        graph.stop()
    graph.stop()
    assert gone(graph.get("a").process)


def test_a_node_ignoring_sigint_gets_sigterm_after_the_grace(tmp_path: Path, env: dict[str, str]) -> None:
    with Graph([spec("stubborn", ignore="int"), spec("polite")], log_dir=tmp_path / "logs", env=env) as graph:
        wait_ready(graph)
        started = time.monotonic()
        graph.stop(grace=0.3)
        elapsed = time.monotonic() - started
    assert 0.3 <= elapsed < 2.0
    stubborn, polite = graph.get("stubborn").process, graph.get("polite").process
    assert gone(stubborn) and stubborn.returncode == -15  # SIGTERM
    assert gone(polite) and polite.returncode == 0
    # Each node's own time to exit from the first signal (fly's summary.json: node_stop_s).
    assert set(graph.stop_seconds) == {"stubborn", "polite"}
    assert graph.stop_seconds["stubborn"] >= 0.3  # it left at the SIGTERM, after the grace


def test_a_node_ignoring_sigint_and_sigterm_gets_sigkill(tmp_path: Path, env: dict[str, str]) -> None:
    with Graph([spec("deaf", ignore="int+term")], log_dir=tmp_path / "logs", env=env) as graph:
        wait_ready(graph)
        started = time.monotonic()
        graph.stop(grace=0.2)
        elapsed = time.monotonic() - started
    # grace for SIGINT, then the fixed 2 s for SIGTERM, then SIGKILL.
    assert 2.2 <= elapsed < 4.5
    proc = graph.get("deaf").process
    assert gone(proc) and proc.returncode == -9


def test_exited_and_tail_report_a_node_that_died(tmp_path: Path, env: dict[str, str]) -> None:
    with Graph([spec("quitter", exit_code=3), spec("stayer")], log_dir=tmp_path / "logs", env=env) as graph:
        deadline = time.monotonic() + 10.0
        while not graph.exited():
            assert time.monotonic() < deadline
            time.sleep(0.01)
        [dead] = graph.exited()
        assert dead.spec.name == "quitter"
        assert dead.process.returncode == 3
        assert dead.tail() == "ready quitter\nleaving early"
        assert dead.tail(lines=1) == "leaving early"
        assert graph.get("stayer").process.poll() is None
    assert gone(graph.get("stayer").process)


def test_a_failed_start_stops_the_nodes_already_running(tmp_path: Path, env: dict[str, str]) -> None:
    logs = tmp_path / "logs"
    (logs / "second.log").mkdir(parents=True)  # the second node's log cannot be opened
    graph = Graph([spec("first"), spec("second")], log_dir=logs, env=env)
    with pytest.raises(IsADirectoryError), graph:
        pytest.fail("the body must not run")
    [first] = graph.running
    assert gone(first.process)
    assert first.log.closed


def test_missing_module_shows_up_in_the_log(tmp_path: Path, env: dict[str, str]) -> None:
    with Graph([NodeSpec("ghost", "no_such_module_here")], log_dir=tmp_path / "logs", env=env) as graph:
        proc = graph.get("ghost").process
        proc.wait(timeout=10)
        assert graph.exited()[0].spec.name == "ghost"
        assert proc.returncode == 1
        assert "No module named no_such_module_here" in graph.get("ghost").tail()
