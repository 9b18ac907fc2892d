"""``quadsim fly`` as a user runs it: summary.json, a dead node named, Ctrl-C stopping everything."""

from __future__ import annotations

import ast
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from rosharness import RosHarness, wait_for

from quad_msgs_bridge import contract

pytestmark = pytest.mark.integration

QUADSIM = str(Path(sys.executable).with_name("quadsim"))


def descendants(pid: int) -> list[int]:
    """Every live process whose parent chain leads to pid (from /proc, no psutil needed)."""
    parents: dict[int, int] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            fields = stat.rsplit(")", 1)[1].split()
            if fields[0] != "Z":
                parents[int(entry.name)] = int(fields[1])
    found, frontier = [], [pid]
    while frontier:
        parent = frontier.pop()
        kids = [p for p, pp in parents.items() if pp == parent]
        found += kids
        frontier += kids
    return found


def fly(*args: str, out: Path) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [QUADSIM, "fly", "--out", str(out), "--quiet", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        env=dict(os.environ),
    )


def fly_to_end(*args: str, out: Path, timeout: float = 600) -> tuple[int, str, str]:
    """Run ``quadsim fly`` to its end; (exit code, stdout, stderr). Killed if the test fails first."""
    proc = fly(*args, out=out)
    try:
        stdout, stderr = proc.communicate(timeout=timeout)
    finally:
        proc.kill()
    return proc.returncode, stdout, stderr


def test_fly_writes_a_summary(tmp_path: Path) -> None:
    code, out, err = fly_to_end("--duration", "2.5", "--isolated", out=tmp_path, timeout=600)
    assert code == 0, err
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["steps"] == 2.5 * 500 + 1, summary["messages"]
    assert summary["clock_strictly_increasing"] and summary["clock_skipped_steps"] == 0
    assert summary["nan_values"] == 0
    assert [round(s["setpoint_deg"]) for s in summary["roll_segments"]] == [10, -10]
    assert summary["roll_segments"][0]["peak_deg"] > 8.0
    assert summary["altitude_rise_time"] > 0.0
    assert summary["real_time_factor"] > 0.0
    assert "real time" in out
    assert "ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST" in err
    assert summary["layout"] == "isolated" and summary["intra_process"] is False
    assert sorted(p.name for p in (tmp_path / "logs").iterdir()) == [
        "filter_node.log",
        "pid_node.log",
        "setpoint_node.log",
        "sim_node.log",
    ]
    # Recorded and plotted by default.
    for name in ("fig7_motors.png", "fig8_states.png", "filter_vs_truth.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "bag" / "metadata.yaml").is_file()


def published_counts(sim_log: Path) -> dict[str, int]:
    """The simulator's own account of what it published (its last log line of the run)."""
    return published_counts_in(sim_log.read_text())


def published_counts_in(text: str) -> dict[str, int]:
    match = re.search(r"published (\{.*\})", text)
    assert match, text
    counts = ast.literal_eval(match.group(1))  # a dict literal the simulator wrote; never eval
    return {("/" + k.lstrip("/")): int(v) for k, v in counts.items()}


@pytest.mark.parametrize("layout", ["--isolated", "--composed"])
def test_fly_records_every_message_published(tmp_path: Path, layout: str) -> None:
    """Over DDS (isolated) and on the intra-process path (composed, the default) alike."""
    code, _, err = fly_to_end("--duration", "2", "--no-plot", layout, out=tmp_path, timeout=600)
    assert code == 0, err
    # Read back with the independent mcap library, not our code path.
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    counts: dict[str, int] = {}
    stamps: dict[str, set[int]] = {}
    first_odom = None
    with next((tmp_path / "bag").glob("*.mcap")).open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic in ("/tf", "/tf_static", "/robot_description"):
                continue  # no header of their own (a String; a list of stamped transforms)
            stamp = msg.clock if channel.topic == "/clock" else msg.header.stamp
            stamps.setdefault(channel.topic, set()).add(stamp.sec * 10**9 + stamp.nanosec)
            if channel.topic == "/odom" and first_odom is None:
                first_odom = msg
    sim_log = tmp_path / "logs" / "sim_node.log"
    # Composed, the simulator logs to fly's stderr.
    published = published_counts(sim_log) if layout == "--isolated" else published_counts_in(err)
    assert published["/odom"] >= 1001
    assert published["/tf"] == published["/odom"] and published["/tf_static"] == published["/robot_description"] == 1
    for topic, n in published.items():
        assert counts.get(topic, 0) == n, (topic, counts, published)  # lockstep: nothing lost, re-sends included
    for topic in ("/imu/data", "/setpoint", "/command/motor_speed"):
        assert len(stamps[topic]) >= 1000, topic  # every step answered (the last state may be unanswered)
    assert first_odom is not None and first_odom.pose.pose.position.z == 1.0
    summary = json.loads((tmp_path / "summary.json").read_text())
    # The recorder also lists sim/events, subscribed with nothing on it in a run without faults.
    assert {t: n for t, n in summary["bag"]["counts"].items() if n} == counts
    # fly's own listener too, on each of the simulator's topics it subscribes (issue 21 item 2).
    listener = summary["listener"]
    assert set(listener) == {"/clock", "/odom", "/motor_speeds", "/sim/events"}
    assert listener == {t: {"published": published[t], "received": published[t]} for t in listener}
    assert summary["listener_missing"] == {} and summary["status"] == "ok"
    assert not list(tmp_path.glob("*.png"))  # --no-plot


def test_fly_no_record(tmp_path: Path) -> None:
    code, _, err = fly_to_end("--duration", "0.5", "--no-record", out=tmp_path, timeout=600)
    assert code == 0, err
    assert not (tmp_path / "bag").exists()
    assert json.loads((tmp_path / "summary.json").read_text())["bag"] is None


def test_fly_with_a_gains_file(tmp_path: Path) -> None:
    """--gains reaches the controller: Table II's own file flies the default flight, a stiffer roll loop another."""
    from quad_msgs_bridge.paths import resolve

    table = resolve("controller", "pid").read_text()
    same, stiff = tmp_path / "same.yaml", tmp_path / "stiff.yaml"
    same.write_text(table)
    stiff.write_text(table.replace("kp: {value: 25.0", "kp: {value: 40.0", 1))  # roll is the first 25
    peaks = {}
    for name, extra in (("default", []), ("same", ["--gains", str(same)]), ("stiff", ["--gains", str(stiff)])):
        proc = fly("--duration", "2", "--no-record", *extra, out=tmp_path / name)
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 0, err
        summary = json.loads((tmp_path / name / "summary.json").read_text())
        peaks[name] = [seg["peak_deg"] for seg in summary["roll_segments"]]
    assert peaks["same"] == peaks["default"]
    assert abs(peaks["stiff"][0] - peaks["default"][0]) > 0.1


def test_fly_in_the_checkerboard_world_is_the_same_flight_where_it_touches_nothing(tmp_path: Path) -> None:
    """--world adds bodies the paper's flight never touches: the same figures as the bare ground, bit for bit."""
    figures = {}
    for world in ("empty", "checkerboard"):
        proc = fly("--duration", "2", "--no-record", "--world", world, out=tmp_path / world)
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 0, err
        summary = json.loads((tmp_path / world / "summary.json").read_text())
        figures[world] = (summary["roll_segments"], summary["altitude_overshoot_percent"], summary["steps"])
    assert figures["checkerboard"] == figures["empty"]
    code, _, err = fly_to_end("--world", "moon", "--duration", "1", out=tmp_path / "moon", timeout=120)
    assert code == 2 and "no world named 'moon' (available: checkerboard, empty, fiducials)" in err


def test_fly_refuses_a_bad_vehicle_before_starting(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: broken\nmass: {value: -1.0, unit: kg}\n")
    code, _, err = fly_to_end("--params-file", str(bad), "--duration", "1", out=tmp_path / "run", timeout=300)
    assert code == 2
    assert f"{bad}: missing key" in err
    assert "Traceback" not in err
    assert not (tmp_path / "run" / "logs").exists()


def node_pid(fly_pid: int, module: str) -> int | None:
    for pid in descendants(fly_pid):
        try:
            if module in Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace"):
                return pid
        except OSError:
            continue
    return None


def test_fly_names_the_node_that_died(tmp_path: Path) -> None:
    proc = fly("--duration", "600", "--isolated", out=tmp_path)
    try:
        wait_for(lambda: node_pid(proc.pid, "quad_controller.pid_node") is not None, timeout=60, what="pid_node")
        log = tmp_path / "logs" / "sim_node.log"
        wait_for(lambda: log.exists() and "lockstep" in log.read_text(), timeout=60, what="the simulator to start")
        time.sleep(1.0)
        others = descendants(proc.pid)
        victim = node_pid(proc.pid, "quad_controller.pid_node")
        assert victim is not None
        os.kill(victim, signal.SIGKILL)  # a process this test started (through fly)
        _, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 1, err
    assert "pid_node exited with code -9" in err
    assert "Traceback" not in err
    assert all(not Path(f"/proc/{pid}").exists() or _zombie(pid) for pid in others)
    assert (tmp_path / "summary.json").is_file()


def test_ctrl_c_stops_every_process(tmp_path: Path) -> None:
    proc = fly("--duration", "600", "--isolated", out=tmp_path)
    try:
        wait_for(lambda: len(descendants(proc.pid)) >= 4, timeout=60, what="the four node processes")
        # Let it fly a little, then interrupt as a terminal would.
        log = tmp_path / "logs" / "sim_node.log"
        wait_for(lambda: log.exists() and "lockstep" in log.read_text(), timeout=60, what="the simulator to start")
        time.sleep(2.0)
        children = descendants(proc.pid)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert "interrupted" in err
    # Ctrl-C closes the bag properly: metadata written, the MCAP summary readable.
    info = subprocess.run([QUADSIM, "bag", "info", str(tmp_path / "bag")], capture_output=True, text=True, timeout=120)
    assert info.returncode == 0, info.stderr
    assert "Topic: /odom | Type: nav_msgs/msg/Odometry" in info.stdout
    assert all(not Path(f"/proc/{pid}").exists() or _zombie(pid) for pid in children)
    assert (tmp_path / "summary.json").is_file()


def _zombie(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z"
    except OSError:
        return True


def scenario_flying_on(tmp_path: Path) -> Path:
    """The paper's test with end_on: [] so that a crash does not end it: what the run ends on is not the point."""
    from quad_msgs_bridge.paths import config_dir

    path = tmp_path / "paper_to_the_end.yaml"
    path.write_text((config_dir() / "scenarios" / "paper.yaml").read_text() + "\nend_on: []\n")
    return path


def test_fly_free_running_applies_commands_as_they_come_and_says_how_late(tmp_path: Path) -> None:
    """At 1x; what holds whatever the machine's speed, and the flight's figures if it kept up."""
    scenario = scenario_flying_on(tmp_path)
    code, _, err = fly_to_end("--realtime", "--duration", "2", "--scenario", str(scenario), out=tmp_path, timeout=300)
    assert code == 0, err
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["lockstep"] is False and summary["requested_real_time_factor"] == 1.0
    assert summary["steps"] == 2 * 500 + 1  # every step is still published, paced by the wall clock
    assert summary["clock_skipped_steps"] == 0
    assert summary["nan_values"] == 0
    late = summary["command_latency"]
    assert 0 < late["commands"] <= summary["steps"]
    assert late["commands"] + late["steps_without_command"] == summary["messages"]["clock"]["unique"]
    assert 0.0 <= late["steps_median"] <= late["steps_p95"] <= late["steps_max"]
    assert late["ms_median"] is not None and late["ms_median"] >= 0.0
    if late["late_commands"] == 0 and late["steps_without_command"] < 20:
        # The graph kept up: then the controller must have closed the loop on the way up.
        assert summary["altitude_rise_time"] is not None


def test_fly_free_running_that_cannot_keep_up_says_so(tmp_path: Path) -> None:
    """50x real time over DDS, one process per node: no machine keeps up (a DDS hop alone is longer than a step)."""
    scenario = scenario_flying_on(tmp_path)
    args = ("--realtime", "50", "--isolated", "--duration", "2", "--no-plot", "--scenario", str(scenario))
    code, _, err = fly_to_end(*args, out=tmp_path, timeout=300)
    assert code == 0, err
    assert "warning at" in err and "free-running falls behind:" in err
    summary = json.loads((tmp_path / "summary.json").read_text())
    late = summary["command_latency"]
    # How far behind depends on the machine (CI's kept 64 % of the commands, ours 30 %): what must
    # hold anywhere is that the summary shows one of the signs the warning named.
    slow_world = summary["real_time_factor"] < 0.9 * 50.0
    lost_commands = late["steps_without_command"] > 0.1 * summary["steps"]
    assert slow_world or lost_commands, (summary["real_time_factor"], late)


def stamp_ns(stamp: object) -> int:
    return int(stamp.sec) * 10**9 + int(stamp.nanosec)  # type: ignore[attr-defined]


def test_bag_play_of_a_flown_bag_delivers_every_message_in_order(tmp_path: Path, ros: RosHarness) -> None:
    code, _, err = fly_to_end("--duration", "1", "--no-plot", out=tmp_path, timeout=600)
    assert code == 0, err
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with next((tmp_path / "bag").glob("*.mcap")).open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        recorded = [
            (stamp_ns(m.header.stamp), m.pose.pose.position.z)
            for _, _, _, m in reader.iter_decoded_messages(topics=["/odom"])
        ]

    class Listener(Node):
        def __init__(self, context: Context) -> None:
            super().__init__("fly_bag_listener", context=context)
            self.odom: list[tuple[int, float]] = []
            self.clock: list[int] = []
            self.create_subscription(
                Odometry,
                "/odom",
                lambda m: self.odom.append(
                    (m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, m.pose.pose.position.z)
                ),
                contract.OBSERVER,
            )
            self.create_subscription(
                Clock, "/clock", lambda m: self.clock.append(m.clock.sec * 10**9 + m.clock.nanosec), 10
            )

    listener = ros.add(Listener)
    assert isinstance(listener, Listener)
    play = subprocess.run(
        [QUADSIM, "bag", "play", str(tmp_path / "bag"), "--topics", "/odom", "--clock", "100",
         "--rate", "4", "--wait-for-subscribers", "1"],
        capture_output=True, text=True, timeout=300, env=dict(os.environ),
    )  # fmt: skip
    assert play.returncode == 0, play.stderr
    wait_for(lambda: len(listener.odom) >= len(recorded), timeout=60, what="every recorded odometry message")
    assert listener.odom == recorded  # every message, in the recorded order, re-sent steps included
    assert len(listener.clock) >= 2 and all(b >= a for a, b in zip(listener.clock, listener.clock[1:], strict=False))
    assert listener.clock[-1] > listener.clock[0]  # /clock advanced
    # The bag is on sim time, so the player's clock is the flight's: 0 to 1 s, not an epoch.
    # (An epoch would be ~1.8e18 ns; the last tick may run a few ms past the last message.)
    assert 900_000_000 <= listener.clock[-1] <= 1_100_000_000, listener.clock[-1]


def test_bag_info_of_the_papers_test_says_6_s(tmp_path: Path) -> None:
    """What `make fly` records: a bag on sim time, as long as the flight (it was 1.4 s of wall time)."""
    code, _, err = fly_to_end("--no-plot", out=tmp_path, timeout=600)
    assert code == 0, err
    info = subprocess.run(
        [QUADSIM, "bag", "info", str(tmp_path / "bag")],
        capture_output=True,
        text=True,
        timeout=120,
        env=dict(os.environ),
    )
    assert info.returncode == 0, info.stderr
    assert "Duration:          6.000000000s" in info.stdout, info.stdout
    assert "Start:             Jan  1 1970 00:00:00.000000000 (0.000000000)" in info.stdout
