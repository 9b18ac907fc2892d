"""Tools in other processes see a flight of the default layout (every node in fly's process, the
intra-process path) as they saw one of one process per node: echo, hz and a recorder started mid-flight."""

from __future__ import annotations

import itertools
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from bagsupport import read_mcap
from flyprocs import FlyRun

pytestmark = pytest.mark.integration

QUADSIM = str(Path(sys.executable).with_name("quadsim"))
GUARD = 300.0  # s: hang guard of each tool
STEP_NS = 2_000_000


def tool(*args: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [QUADSIM, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=dict(os.environ)
    )


def test_echo_hz_and_a_recorder_started_mid_flight_see_the_topics(tmp_path: Path) -> None:
    run = FlyRun(tmp_path / "flight", ("--duration", "600", "--no-plot", "--no-record")).start()
    tools: list[subprocess.Popen[str]] = []
    try:
        echo = tool("topic", "echo", "/odom", "--once", "--field", "header.stamp.sec", "--timeout", "60")
        tools.append(echo)
        _, err = echo.communicate(timeout=GUARD)
        assert echo.returncode == 0, err
        assert run.proc.poll() is None, run.proc.communicate()  # still flying

        hz = tool("topic", "hz", "/clock", "--count", "200", "--timeout", "60")
        tools.append(hz)
        hz_out, hz_err = hz.communicate(timeout=GUARD)
        assert hz.returncode == 0, hz_err
        assert "average rate" in hz_out

        record = tool("bag", "record", "-o", str(tmp_path / "outside"), "/odom", "/command/motor_speed")
        tools.append(record)
        time.sleep(6.0)  # a second or two to start and match, then a few thousand steps on any machine
        assert run.proc.poll() is None, run.proc.communicate()
        record.send_signal(signal.SIGINT)
        _, record_err = record.communicate(timeout=GUARD)
        assert record.returncode == 0, record_err
    finally:
        for p in tools:
            p.kill()
        run.proc.send_signal(signal.SIGINT)
        run.wait(GUARD)
        run.kill_all()
    assert run.summary()["layout"] == "composed"
    stamps = _stamps(tmp_path / "outside", "/odom")
    assert len(stamps) > 50
    assert stamps[0] > 0  # joined mid-flight
    # Lockstep over the path to the outside: from the first step it saw (what the publisher kept
    # since the echo above first listened), not one lost or repeated.
    assert [b - a for a, b in itertools.pairwise(stamps)] == [STEP_NS] * (len(stamps) - 1)
    commands = _stamps(tmp_path / "outside", "/command/motor_speed")
    assert len(commands) > 50


def _stamps(bag: Path, topic: str) -> list[int]:
    data = read_mcap(next(bag.glob("*.mcap")), decode=[topic])
    return [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in data.decoded.get(topic, [])]
