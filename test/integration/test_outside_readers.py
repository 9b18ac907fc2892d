"""Readers in other processes lose nothing of a lockstep flight (issue 21 item 1; docs/topics-and-lockstep.md).

Two readers start before ``quadsim fly`` (the default, composed layout), with a CPU-bound
process beside them: one reliable keep-all that sleeps on every message (slower than the
flight), one reliable transient-local keep-last 10000 on five topics. Each must hold every
message the simulator published, from step 0, in order, on each of three runs. Measured
before the fix: in one of two runs both lost the first 0.5-1.7 s of the flight.

Then a reader that dies mid-flight (SIGKILL, as a crash) is named in a warning, and the
flight finishes all the same.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from flyprocs import FlyRun
from mcap.reader import make_reader
from outside_reader import TYPES, stamp_of
from rclpy.serialization import deserialize_message

from quad_msgs_bridge.readers import pid_is_16_bits

pytestmark = pytest.mark.integration

READER = str(Path(__file__).parents[1] / "support" / "outside_reader.py")
GUARD = 300.0  # s: hang guard of each process, never reached by a run that works
STEP_NS = 2_000_000
DEEP_TOPICS = ("/odom", "/clock", "/imu/data", "/command/motor_speed", "/tf")


def start_reader(out: Path, *args: str) -> subprocess.Popen[bytes]:
    return subprocess.Popen([sys.executable, READER, "--out", str(out), *args], env=dict(os.environ))


def wait_ready(*outs: Path) -> None:
    deadline = time.monotonic() + GUARD
    while not all(Path(f"{out}.ready").exists() for out in outs):
        assert time.monotonic() < deadline, "a reader never became ready"
        time.sleep(0.05)


@pytest.fixture
def cpu_hog(procs: list[subprocess.Popen[bytes]]) -> Iterator[subprocess.Popen[bytes]]:
    """One CPU-bound process beside the readers and the flight, for the whole test."""
    hog = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    procs.append(hog)
    yield hog


def fly_to_the_end(out: Path) -> FlyRun:
    """The paper's test in the default layout; it must end with 0. Whatever is left of it is killed."""
    flight = FlyRun(out, ("--no-plot",)).start()
    try:
        assert flight.wait(GUARD) == 0, flight.stderr
    finally:
        flight.kill_all()
    return flight


def flown_stamps(bag: Path, topic: str) -> list[int]:
    """The header stamps of ``topic`` in the flight's bag, in the order recorded."""
    (path,) = bag.glob("*.mcap")
    with path.open("rb") as f:
        return [
            stamp_of(deserialize_message(message.data, TYPES[topic]))
            for _, channel, message in make_reader(f).iter_messages(topics=[topic], log_time_order=False)
        ]


def pid_words(pid: int) -> str:
    return f"pid {pid}" if pid_is_16_bits() else f"pid = {pid % 65536} mod 65536"


@pytest.mark.parametrize("run", [1, 2, 3])
def test_readers_started_before_fly_get_every_message_from_step_0(
    tmp_path: Path, run: int, procs: list[subprocess.Popen[bytes]], cpu_hog: subprocess.Popen[bytes]
) -> None:
    slow, deep = tmp_path / "slow.json", tmp_path / "deep.json"
    for out, args in (
        (slow, ("--qos", "keep_all", "--sleep", "0.002", "--name", "slow_reader", "/odom")),
        (deep, ("--qos", "transient_local", "--name", "deep_reader", *DEEP_TOPICS)),
    ):
        procs.append(start_reader(out, *args))
    wait_ready(slow, deep)
    flight = fly_to_the_end(tmp_path / "flight")
    for reader in procs[-2:]:
        reader.wait(timeout=GUARD)  # each ends when nothing came for 3 s
    summary = flight.summary()
    assert summary["status"] == "ok"
    published = summary["published"]
    got = {"slow": json.loads(slow.read_text()), "deep": json.loads(deep.read_text())}
    bag = tmp_path / "flight" / "bag"
    for name, topics in got.items():
        for topic, stamps in topics.items():
            # The bag (fly's own recorder, in its process) holds every message, re-sends included.
            expected = flown_stamps(bag, topic)
            if topic in published:
                assert len(expected) == published[topic]
            assert stamps[0] == 0, f"{name} {topic}: first stamp {stamps[0] / 1e9:.3f} s, not step 0"
            assert stamps == expected, f"{name} {topic}: {len(stamps)} of {len(expected)} messages, or out of order"
            assert set(stamps) == set(range(0, 6_000_000_001, STEP_NS)), f"{name} {topic}: a step is missing"


def test_a_reader_killed_mid_flight_is_named_and_the_flight_finishes(
    tmp_path: Path, procs: list[subprocess.Popen[bytes]]
) -> None:
    doomed, deep = tmp_path / "doomed.json", tmp_path / "deep.json"
    reader = start_reader(doomed, "--qos", "keep_all", "--die-after", "500", "--name", "doomed_reader", "/odom")
    procs.append(reader)
    procs.append(start_reader(deep, "--qos", "transient_local", "--name", "deep_reader", "/odom", "/clock"))
    wait_ready(doomed, deep)
    flight = fly_to_the_end(tmp_path / "flight")
    assert reader.wait(timeout=GUARD) == -signal.SIGKILL
    summary = flight.summary()
    assert summary["status"] == "ok"
    assert summary["duration"] == 6.0 and summary["published"]["/odom"] >= 3001
    warning = [line for line in flight.stderr.splitlines() if "did not acknowledge" in line]
    assert warning, flight.stderr
    assert f"/doomed_reader ({pid_words(reader.pid)}, gone)" in warning[0], warning
    assert "deep_reader" not in warning[0]
    assert "no longer waited for on /odom" in warning[0]
    # The reader that stayed got the whole run of the topic nobody stalled.
    procs[-1].wait(timeout=GUARD)
    clock = json.loads(deep.read_text())["/clock"]
    assert clock == flown_stamps(tmp_path / "flight" / "bag", "/clock")
