"""Long campaigns stay flat (issue 21 item 4): 100 flights in one process, as a campaign worker flies them.

Each flight is campaign.flights.fly_point (a domain of its own, composed, lockstep, a bag),
0.1 s of the paper's test, no plots; the process is sampled after each (quad_tools.bench.soak).
From flight 10 on (the first flights load libraries once) no flight may add a thread or a file
descriptor, and the resident memory may not rise more than RSS_SLACK_MB above flight 10's.
Measured before the fix: each flight left its PyBullet world open, 35 MB a flight (3.5 GB over
100 flights; threads and descriptors were flat already). After it: +4.3 MB from flight 10 to
100 (0.05 MB a flight, in rclpy and Fast DDS: about 7 kB per node a context makes).

About three minutes on two cores: each flight also waits for discovery to settle (0.8 s) and
for its last messages (1 s of quiet), as every flight does.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from quad_tools.bench.soak import soak

pytestmark = pytest.mark.integration

FLIGHTS = 100
BASELINE = 10  # the flight the others are compared with
# Well under one leaked world (35 MB), and above what is left (measured: +4.3 MB from flight 10
# to 100, the worker handing its freed memory back after each flight): 0.2 MB a flight fails.
RSS_SLACK_MB = 16.0


def test_a_hundred_flights_in_one_process_keep_threads_fds_and_memory_flat(tmp_path: Path) -> None:
    result = soak(FLIGHTS, tmp_path / "flights", log=tmp_path / "flights.log")
    assert result.statuses == ["ok"] * FLIGHTS, (tmp_path / "flights.log").read_text()[-3000:]
    base = result.at(BASELINE)
    table = "\n".join(f"{i}: {s}" for i, s in enumerate(result.samples, start=1))
    for flight in range(BASELINE + 1, FLIGHTS + 1):
        s = result.at(flight)
        assert s.threads == base.threads, f"flight {flight} holds {s.threads - base.threads} more threads\n{table}"
        assert s.fds == base.fds, f"flight {flight} holds {s.fds - base.fds} more descriptors\n{table}"
        assert s.rss_mb - base.rss_mb <= RSS_SLACK_MB, f"flight {flight}: RSS {s.rss_mb:.1f} MB\n{table}"
    assert not list((tmp_path / "flights").iterdir())  # each flight's directory went with it
