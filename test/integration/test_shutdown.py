"""A node's shutdown is not held by a reader whose process is gone (issue 21 item 3).

A reader killed with SIGKILL leaves no goodbye in discovery: its writers keep it matched
until its DDS lease runs out (5 s, config/dds/fastdds.xml), and a writer's wait for
acknowledgements waited for it that long. Measured before the fix: a node whose reader was
killed 0.3 s before its SIGINT flushed for 4.7 s (the simulator's 10 s bound); test_swarm
once failed on a node's shutdown that took more than 3 s.

Each step of a node's way out is logged in one line (runtime.shut_down); these tests read it.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from quad_msgs_bridge.readers import pid_is_16_bits

pytestmark = pytest.mark.integration

SUPPORT = Path(__file__).parents[1] / "support"
READER = str(SUPPORT / "outside_reader.py")
TICKER = str(SUPPORT / "ticker_node.py")
GUARD = 120.0  # s: hang guard of each process, never reached by a run that works
SHUTDOWN = re.compile(r"shutdown: flush (?P<flush>[\d.]+) s, executor [\d.]+ s, destroy [\d.]+ s, rclpy.shutdown")


def env() -> dict[str, str]:
    return {**os.environ, "PYTHONUNBUFFERED": "1", "RCUTILS_COLORIZED_OUTPUT": "0"}


def start_reader(out: Path, procs: list[subprocess.Popen[bytes]], *args: str) -> subprocess.Popen[bytes]:
    reader = subprocess.Popen([sys.executable, READER, "--out", str(out), "--qos", "transient_local", *args, "/clock"])
    procs.append(reader)
    deadline = time.monotonic() + GUARD
    while not Path(f"{out}.ready").exists():
        assert reader.poll() is None and time.monotonic() < deadline, "the reader never became ready"
        time.sleep(0.05)
    return reader


def start_ticker(log: Path, procs: list[subprocess.Popen[bytes]]) -> subprocess.Popen[bytes]:
    with log.open("wb") as f:
        ticker = subprocess.Popen([sys.executable, TICKER], stdout=f, stderr=subprocess.STDOUT, env=env())
    procs.append(ticker)
    deadline = time.monotonic() + GUARD
    while "ticking" not in log.read_text():
        assert ticker.poll() is None and time.monotonic() < deadline, log.read_text()
        time.sleep(0.05)
    return ticker


def stop(ticker: subprocess.Popen[bytes], log: Path) -> re.Match[str]:
    ticker.send_signal(signal.SIGINT)
    assert ticker.wait(GUARD) == 0, log.read_text()
    found = SHUTDOWN.search(log.read_text())
    assert found, log.read_text()
    return found


@pytest.mark.skipif(not pid_is_16_bits(), reason="a Fast DDS GUID holds 16 bits of the pid: here pids are longer")
def test_a_node_does_not_wait_for_a_reader_whose_process_is_gone(
    tmp_path: Path, procs: list[subprocess.Popen[bytes]]
) -> None:
    ticker = start_ticker(tmp_path / "ticker.log", procs)
    # It dies at its 20th message, as a crash would: SIGKILL, its reader left to its lease.
    reader = start_reader(tmp_path / "reader.json", procs, "--die-after", "20")
    assert reader.wait(GUARD) == -signal.SIGKILL
    time.sleep(0.3)  # ticks it never acknowledges; its lease (5 s) has far from run out
    line = stop(ticker, tmp_path / "ticker.log").group(0)
    text = (tmp_path / "ticker.log").read_text()
    assert f"flush: stopped waiting for /clock: a reader's process is gone (pid {reader.pid})" in text, text
    assert "not acknowledged within" not in text, text
    assert line.startswith("shutdown: flush")


def test_a_node_with_a_live_reader_flushes_to_it_and_says_nothing_more(
    tmp_path: Path, procs: list[subprocess.Popen[bytes]]
) -> None:
    start_reader(tmp_path / "reader.json", procs)
    ticker = start_ticker(tmp_path / "ticker.log", procs)
    time.sleep(0.3)
    stop(ticker, tmp_path / "ticker.log")
    text = (tmp_path / "ticker.log").read_text()
    assert "flush:" not in text.split("shutdown: ", 1)[1], text  # nothing given up, nothing unacknowledged
